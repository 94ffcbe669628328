#include "server/study.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <thread>

#include "engine/io/atomic_file.hpp"
#include "engine/study/study.hpp"

extern char** environ;

namespace graspd::server {
namespace {

namespace fs = std::filesystem;
namespace st = graspd::engine::study;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

// The one piece of process-wide state: set by SIGINT/SIGTERM, read by the run loop.
volatile std::sig_atomic_t g_interrupted = 0;
extern "C" void on_interrupt(int) { g_interrupted = 1; }

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string self_exe() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("cannot find this executable (/proc/self/exe)");
  return p.string();
}

std::string last_line(const std::string& text) {
  std::string last, line;
  std::istringstream in(text);
  while (std::getline(in, line))
    if (line.find_first_not_of(" \t\r") != std::string::npos) last = line;
  return last.size() > 400 ? last.substr(0, 400) : last;
}

std::string duration_text(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  char buf[32];
  const auto t = static_cast<long long>(std::llround(s));
  if (t >= 3600) std::snprintf(buf, sizeof buf, "%lldh%02lldm", t / 3600, (t / 60) % 60);
  else if (t >= 60) std::snprintf(buf, sizeof buf, "%lldm%02llds", t / 60, t % 60);
  else std::snprintf(buf, sizeof buf, "%llds", t);
  return buf;
}

/// The progress line on stderr: redrawn in place on a terminal, a line every 10 s otherwise.
class Progress {
 public:
  Progress(std::size_t total, std::size_t done_before) : total_(total), before_(done_before), tty_(::isatty(2)) {}
  void update(std::size_t done_now, std::size_t failures, std::size_t running, bool force = false) {
    const auto now = Clock::now();
    const double since_draw = std::chrono::duration<double>(now - last_draw_).count();
    if (!force && since_draw < (tty_ ? 0.5 : 10.0)) return;
    last_draw_ = now;
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    const double rate = elapsed > 0 ? static_cast<double>(done_now) / elapsed : 0.0;
    const std::size_t done = before_ + done_now, left = total_ - std::min(total_, done);
    const double share = total_ ? static_cast<double>(done) / static_cast<double>(total_) : 1.0;
    std::string bar(24, '.');
    for (std::size_t i = 0; i < static_cast<std::size_t>(share * 24); ++i) bar[i] = '#';
    char line[256];
    std::snprintf(line, sizeof line, "[%s] %zu/%zu (%.1f%%) %.3g runs/s, ETA %s, %zu failed, %zu running", bar.c_str(),
                  done, total_, share * 100, rate, rate > 0 ? duration_text(static_cast<double>(left) / rate).c_str() : "?",
                  failures, running);
    std::fprintf(stderr, tty_ ? "\r%s\033[K" : "%s\n", line);
    std::fflush(stderr);
  }
  void finish() {
    if (tty_) std::fputc('\n', stderr);
  }
  double elapsed_s() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

 private:
  std::size_t total_, before_;
  bool tty_;
  Clock::time_point start_ = Clock::now(), last_draw_{};
};

struct Child {
  st::RunSpec spec;
  pid_t pid = -1;
  Clock::time_point started;
  bool timed_out = false;
};

struct RunPaths {
  fs::path result, summary, csv, trace, log;
};
RunPaths paths_of(const fs::path& runs_dir, const std::string& id) {
  return {runs_dir / (id + ".json"), runs_dir / (id + ".summary.json"), runs_dir / (id + ".full.csv"),
          runs_dir / (id + ".trace.csv"), runs_dir / (id + ".log")};
}

/// Starts `graspd run` for `spec`, its output into the run's log. Throws when spawning fails.
pid_t spawn_run(const std::string& exe, const st::RunSpec& spec, const RunPaths& p) {
  std::vector<std::string> args = st::run_arguments(spec, p.summary.string(), p.csv.string());
  args.insert(args.begin(), exe);
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 1, p.log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  // The child leaves our process group: a Ctrl-C reaches only this process, which stops the
  // children itself and does not record them as crashed.
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attr, 0);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, exe.c_str(), &fa, &attr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  posix_spawnattr_destroy(&attr);
  if (rc != 0) throw std::runtime_error("cannot start " + exe + ": " + std::strerror(rc));
  return pid;
}

/// The result of a child that has exited with wait status `status`.
st::RunResult finish_run(const Child& c, int status, const RunPaths& p, const st::Study& study) {
  st::RunResult r;
  r.spec = c.spec;
  r.wall_s = std::chrono::duration<double>(Clock::now() - c.started).count();
  const std::string log = read_text(p.log);
  if (c.timed_out) {
    r.status = "timeout";
    r.error = "killed after the timeout of " + json(study.timeout_s).dump() + " s";
  } else if (WIFSIGNALED(status)) {
    r.status = "crash";
    r.exit_code = 128 + WTERMSIG(status);
    r.error = std::string("killed by signal ") + std::to_string(WTERMSIG(status)) + " (" + strsignal(WTERMSIG(status)) + ")";
  } else if (WEXITSTATUS(status) != 0) {
    r.status = "error";
    r.exit_code = WEXITSTATUS(status);
    r.error = last_line(log);
  } else {
    try {
      const json summary = json::parse(read_text(p.summary));
      r.success = summary.value("success", false);
      r.figures = st::flatten_summary(summary);
      if (c.spec.keep_trace) {
        std::ifstream csv(p.csv);
        const std::vector<std::string> cols = {"eps_grasp", "eps_contact", "eps_contact_true", "est_error_m", "in_hand_drift_m", "phase"};
        engine::write_file_atomic(p.trace, st::decimate_trace(csv, cols, study.traces.decimate_s));
      }
    } catch (const std::exception& e) {
      r.status = "error";
      r.error = std::string("the run's summary: ") + e.what();
    }
  }
  return r;
}

void remove_scratch(const RunPaths& p, bool keep_log) {
  std::error_code ec;
  fs::remove(p.summary, ec);
  fs::remove(p.csv, ec);
  if (!keep_log) fs::remove(p.log, ec);
}

std::vector<st::RunResult> read_results(const fs::path& runs_dir) {
  std::vector<st::RunResult> out;
  if (!fs::is_directory(runs_dir)) return out;
  for (const auto& e : fs::directory_iterator(runs_dir)) {
    const std::string name = e.path().filename().string();
    if (name.size() != 22 || name[0] != 'r' || e.path().extension() != ".json") continue;
    try {
      out.push_back(st::result_from_json(json::parse(read_text(e.path()))));
    } catch (const std::exception& ex) {
      std::cerr << "graspd study: skipping " << e.path().string() << ": " << ex.what() << '\n';
    }
  }
  return out;
}

/// results.csv, summary.json, summary.csv in `dir` from `results`.
void write_tables(const fs::path& dir, const std::vector<st::RunResult>& results) {
  std::ostringstream table;
  st::write_results_csv(results, table);
  engine::write_file_atomic(dir / "results.csv", table.str());
  const json summary = st::summarise(results);
  engine::write_file_atomic(dir / "summary.json", summary.dump(1) + "\n");
  std::ostringstream csv;
  st::write_summary_csv(summary, csv);
  engine::write_file_atomic(dir / "summary.csv", csv.str());
}

/// Copies the study file into the results folder (once; a different study there is an error).
void keep_study_file(const fs::path& file, const fs::path& dir, const st::Study& study) {
  const fs::path copy = dir / ("study" + file.extension().string());
  const fs::path parsed = dir / "study.json";
  if (fs::exists(parsed)) {
    const nlohmann::ordered_json before = nlohmann::ordered_json::parse(read_text(parsed));
    if (before != study.source)
      throw std::runtime_error(dir.string() + " holds the results of another study (its study.json differs): use another --out");
    return;
  }
  engine::write_file_atomic(copy, read_text(file));
  engine::write_file_atomic(parsed, study.source.dump(2) + "\n");
}

struct Loop {
  const st::Study& study;
  fs::path runs_dir;
  std::string exe;
  int jobs;
  std::size_t done = 0, failures = 0;
  std::map<pid_t, Child> children;
};

/// Reaps exited children (recording them) and kills those past the timeout.
void reap(Loop& L, Progress& progress) {
  for (;;) {
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, WNOHANG);
    if (pid <= 0) break;
    auto it = L.children.find(pid);
    if (it == L.children.end()) continue;
    const RunPaths p = paths_of(L.runs_dir, it->second.spec.id);
    if (g_interrupted && !it->second.timed_out) {  // stopped by us: not a result
      remove_scratch(p, false);
      L.children.erase(it);
      continue;
    }
    const st::RunResult r = finish_run(it->second, status, p, L.study);
    engine::write_file_atomic(p.result, st::result_to_json(r).dump(1) + "\n");
    remove_scratch(p, r.status != "ok");
    L.done += 1;
    L.failures += r.status == "ok" ? 0 : 1;
    L.children.erase(it);
    progress.update(L.done, L.failures, L.children.size());
  }
  const auto now = Clock::now();
  for (auto& [pid, c] : L.children)
    if (!c.timed_out && std::chrono::duration<double>(now - c.started).count() > L.study.timeout_s) {
      c.timed_out = true;
      ::kill(pid, SIGKILL);
    }
}

void stop_children(Loop& L) {
  for (auto& [pid, c] : L.children) ::kill(pid, SIGTERM);
  for (auto& [pid, c] : L.children) {
    int status = 0;
    ::waitpid(pid, &status, 0);
    remove_scratch(paths_of(L.runs_dir, c.spec.id), false);
  }
  L.children.clear();
}

}  // namespace

int study_run(const StudyRunOptions& o) {
  st::Study study = st::load_study_file(o.file);
  if (o.timeout_s > 0) study.timeout_s = o.timeout_s;
  if (o.jobs < 1 || o.jobs > 256) throw std::runtime_error("--jobs must be in [1, 256]");
  const fs::path dir = o.out_dir.empty() ? fs::path("study-results") / study.name : fs::path(o.out_dir);
  const fs::path runs_dir = dir / "runs";
  fs::create_directories(runs_dir);
  keep_study_file(o.file, dir, study);
  std::vector<st::RunSpec> runs = st::expand(study);
  if (!o.shard.empty()) runs = st::select_shard(runs, st::parse_shard(o.shard));
  // Resume: a run with a result file is done (a failure too, unless --retry-failed).
  std::vector<st::RunSpec> todo;
  for (const st::RunSpec& r : runs) {
    const fs::path result = paths_of(runs_dir, r.id).result;
    if (fs::exists(result) && (!o.retry_failed || json::parse(read_text(result)).value("status", "") == "ok")) continue;
    todo.push_back(r);
  }
  // Seed by seed: a study stopped early has the whole grid at its first seeds.
  std::stable_sort(todo.begin(), todo.end(), [&](const st::RunSpec& a, const st::RunSpec& b) {
    const auto pos = [&](std::uint64_t seed) { return std::find(study.seeds.begin(), study.seeds.end(), seed) - study.seeds.begin(); };
    return pos(a.seed) < pos(b.seed);
  });
  std::fprintf(stderr, "study %s: %zu runs%s, %zu done before, %zu to run, %d at once, results in %s\n", study.name.c_str(),
               runs.size(), o.shard.empty() ? "" : (" in shard " + o.shard).c_str(), runs.size() - todo.size(),
               todo.size(), o.jobs, dir.string().c_str());
  struct sigaction sa {};
  sa.sa_handler = on_interrupt;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  Loop L{study, runs_dir, o.graspd_binary.empty() ? self_exe() : o.graspd_binary, o.jobs, 0, 0, {}};
  Progress progress(runs.size(), runs.size() - todo.size());
  std::size_t next = 0;
  while (!g_interrupted && (next < todo.size() || !L.children.empty())) {
    while (!g_interrupted && next < todo.size() && static_cast<int>(L.children.size()) < o.jobs) {
      const st::RunSpec& spec = todo[next++];
      Child c{spec, spawn_run(L.exe, spec, paths_of(runs_dir, spec.id)), Clock::now(), false};
      L.children.emplace(c.pid, c);
    }
    reap(L, progress);
    progress.update(L.done, L.failures, L.children.size());
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (g_interrupted) stop_children(L);
  progress.update(L.done, L.failures, 0, true);
  progress.finish();
  const std::vector<st::RunResult> all = st::merge_results({read_results(runs_dir)});
  write_tables(dir, all);
  std::fprintf(stderr, "%zu runs in %.1f s (%.3g runs/s), %zu failed; results: %s\n", L.done, progress.elapsed_s(),
               progress.elapsed_s() > 0 ? static_cast<double>(L.done) / progress.elapsed_s() : 0.0, L.failures,
               (dir / "results.csv").string().c_str());
  if (g_interrupted) {
    std::fprintf(stderr, "interrupted: %zu of %zu runs left; run the same command again to finish them\n",
                 todo.size() - L.done, runs.size());
    return 130;
  }
  return L.failures > 0 ? 1 : 0;
}

int study_collect(const std::vector<std::string>& dirs, const std::string& out_dir) {
  if (dirs.empty()) throw std::runtime_error("graspd study collect: name at least one results folder");
  std::vector<std::vector<st::RunResult>> parts;
  std::string study_json;
  for (const std::string& d : dirs) {
    if (!fs::is_directory(fs::path(d) / "runs")) throw std::runtime_error(d + ": not a study results folder (no runs/)");
    const std::string this_study = read_text(fs::path(d) / "study.json");
    if (!study_json.empty() && json::parse(this_study) != json::parse(study_json))
      throw std::runtime_error(d + ": the results of another study (study.json differs from " + dirs.front() + "'s)");
    study_json = this_study;
    parts.push_back(read_results(fs::path(d) / "runs"));
  }
  const fs::path out = out_dir.empty() ? fs::path(dirs.front()) : fs::path(out_dir);
  fs::create_directories(out / "runs");
  const std::vector<st::RunResult> merged = st::merge_results(parts);
  for (const std::string& d : dirs) {  // the study file and the traces come along
    for (const char* name : {"study.json", "study.yaml", "study.yml"})
      if (fs::exists(fs::path(d) / name) && !fs::exists(out / name)) fs::copy_file(fs::path(d) / name, out / name);
    for (const auto& e : fs::directory_iterator(fs::path(d) / "runs"))
      if (e.path().filename().string().ends_with(".trace.csv") && !fs::exists(out / "runs" / e.path().filename()))
        fs::copy_file(e.path(), out / "runs" / e.path().filename());
  }
  if (fs::weakly_canonical(out) != fs::weakly_canonical(dirs.front()) || dirs.size() > 1)
    for (const st::RunResult& r : merged) engine::write_file_atomic(out / "runs" / (r.spec.id + ".json"), st::result_to_json(r).dump(1) + "\n");
  write_tables(out, merged);
  std::size_t failed = 0;
  for (const auto& r : merged) failed += r.status == "ok" ? 0 : 1;
  std::fprintf(stderr, "collected %zu runs (%zu failed) from %zu folder(s) into %s\n", merged.size(), failed, dirs.size(),
               (out / "results.csv").string().c_str());
  return 0;
}

}  // namespace graspd::server
