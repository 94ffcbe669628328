#include "server/bench_rt.hpp"

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <iostream>
#include <thread>

#include "engine/loop/runner.hpp"
#include "engine/scenario/scenario.hpp"

namespace graspd::server {

using namespace graspd::engine;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

double process_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

int scenario_object(const Model& model) {
  const int sphere = model.object_index("sphere");
  return sphere >= 0 ? sphere : std::max(0, model.object_index(model.default_object));
}

}  // namespace

namespace {

std::unique_ptr<SessionRunner> paced_session(const std::shared_ptr<const Model>& model, const PacedRunOptions& o,
                                             std::size_t seed, const std::shared_ptr<LoopPool>& pool, bool paused) {
  // The server's session: an hour long, a 64-row recording (the server keeps its own window).
  const SessionSetup setup = make_setup(*model, o.scenario, model->defaults, scenario_object(*model), seed, 3600.0,
                                        o.physics);
  RunnerOptions ro;
  ro.realtime = o.realtime;
  ro.pool = pool;
  ro.expected_cost_s = paused ? 0.0 : o.tick_cost_s;
  auto runner = std::make_unique<SessionRunner>(model, make_session(*model, setup, 64), ro);
  if (paused) {
    runner->post(cmd::Pause{});
  }
  return runner;
}

PacedSessionFigures figures_of(const SessionRunner& r) {
  const LoopTiming t = r.timing();
  PacedSessionFigures f;
  f.ticks = t.ticks;
  f.missed_ticks = t.missed_ticks;
  f.max_consecutive_missed = t.max_consecutive_missed;
  const std::int64_t periods = t.ticks + r.lost_periods();  // lost periods count as missed ones
  f.missed_share = periods > 0 ? static_cast<double>(t.missed_ticks) / static_cast<double>(periods) : 1.0;
  f.lateness_p50_us = t.lateness_p50_s * 1e6;
  f.lateness_p99_us = t.lateness_p99_s * 1e6;
  f.lateness_max_us = t.lateness_max_s * 1e6;
  f.cpu_share = r.loop_wall_s() > 0 ? r.loop_cpu_s() / r.loop_wall_s() : 0.0;
  f.tick_cost_mean_us = t.tick_cost_mean_s * 1e6;
  f.migrations = r.account.migrations.load();
  f.worker = r.worker();
  return f;
}

/// What the server's publisher does with every session (it ticks at 240 Hz), every 4 ms until `end`.
void drain_until(std::vector<std::unique_ptr<SessionRunner>>& runners, Clock::time_point end) {
  std::vector<std::vector<double>> rows(runners.size());
  for (std::size_t i = 0; i < runners.size(); ++i) rows[i].resize(runners[i]->columns().size());
  Event e;
  while (Clock::now() < end) {
    for (std::size_t i = 0; i < runners.size(); ++i) {
      while (runners[i]->rows().try_pop(rows[i].data())) {
      }
      while (runners[i]->events().try_pop(e)) {
      }
      runners[i]->snapshots().update();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(4));
  }
}

}  // namespace

bool judge_against_floor(std::vector<PacedSessionFigures>& sessions, double floor_missed_share) {
  bool all = !sessions.empty();
  for (auto& f : sessions) {
    f.holds = f.ticks > 0 && f.missed_share <= floor_missed_share + kHoldMaxExtraMissedShare &&
              f.max_consecutive_missed <= kHoldMaxMissedRun;
    all = all && f.holds;
  }
  return all;
}

PacedRunResult run_paced_sessions(const std::shared_ptr<const Model>& model, const PacedRunOptions& o) {
  PacedRunResult result;
  result.options = o;
  std::shared_ptr<LoopPool> pool;
  if (!o.own_threads) {
    PoolOptions po;
    po.workers = o.workers;
    po.realtime = o.realtime;
    po.max_busy_share = std::numeric_limits<double>::infinity();  // bench-rt places every session it is asked for
    pool = std::make_shared<LoopPool>(po);
  }
  std::vector<std::unique_ptr<SessionRunner>> runners;  // the stepping sessions, then the floor's
  for (std::size_t i = 0; i < o.sessions; ++i) runners.push_back(paced_session(model, o, i + 1, pool, o.paused));
  for (std::size_t i = 0; i < o.floor_sessions; ++i)
    runners.push_back(paced_session(model, o, o.sessions + i + 1, nullptr, true));

  const double cpu0 = process_cpu_s();
  const auto t0 = Clock::now();
  for (auto& r : runners) r->start();
  drain_until(runners, t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.duration_s)));
  if (pool)
    for (const WorkerFigures& w : pool->figures()) result.worker_busy_share.push_back(w.busy_share);
  std::vector<int> worker_of;  // before they stop (a stopped session is on no worker)
  for (auto& r : runners) worker_of.push_back(r->worker());
  for (auto& r : runners) r->stop();
  result.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  result.process_cpu_cores = (process_cpu_s() - cpu0) / result.wall_s;
  result.migrations = pool ? pool->migrations() : 0;

  std::int64_t floor_missed = 0, floor_periods = 0;
  for (std::size_t i = 0; i < runners.size(); ++i) {
    PacedSessionFigures f = figures_of(*runners[i]);
    f.worker = worker_of[i];
    if (i < o.sessions) {
      result.sessions.push_back(f);
      continue;
    }
    result.floor.push_back(f);
    floor_missed += f.missed_ticks;
    floor_periods += f.ticks + runners[i]->lost_periods();
    result.floor_max_consecutive_missed = std::max(result.floor_max_consecutive_missed, f.max_consecutive_missed);
  }
  result.floor_missed_share =
      floor_periods > 0 ? static_cast<double>(floor_missed) / static_cast<double>(floor_periods) : 0.0;
  result.holds = judge_against_floor(result.sessions, result.floor_missed_share);
  return result;
}

CapacityResult search_capacity(std::size_t limit, std::size_t attempts,
                               const std::function<PacedRunResult(std::size_t)>& run) {
  CapacityResult out;
  out.attempts = std::max<std::size_t>(attempts, 1);
  auto holds = [&](std::size_t n) {
    for (std::size_t a = 0; a < out.attempts; ++a) {
      out.trials.push_back(run(n));
      if (out.trials.back().holds) return true;
    }
    return false;
  };
  limit = std::max<std::size_t>(limit, 1);
  std::size_t good = 0, bad = limit + 1;
  for (std::size_t n = 1; n <= limit; n = std::min(limit, n * 2)) {
    if (holds(n)) good = n;
    else {
      bad = n;
      break;
    }
    if (n == limit) break;
  }
  while (bad - good > 1 && good < limit) {
    const std::size_t mid = good + (bad - good) / 2;
    if (holds(mid)) good = mid;
    else bad = mid;
  }
  out.max_sessions = good;
  return out;
}

CapacityResult find_capacity(const std::shared_ptr<const Model>& model, PacedRunOptions options, std::size_t limit,
                             std::size_t attempts, const std::function<void(const PacedRunResult&)>& progress) {
  return search_capacity(limit, attempts, [&](std::size_t n) {
    options.sessions = n;
    PacedRunResult r = run_paced_sessions(model, options);
    if (progress) progress(r);
    return r;
  });
}

json to_json(const PacedSessionFigures& f) {
  return {{"ticks", f.ticks},
          {"missed_ticks", f.missed_ticks},
          {"missed_share", f.missed_share},
          {"max_consecutive_missed", f.max_consecutive_missed},
          {"lateness_p50_us", f.lateness_p50_us},
          {"lateness_p99_us", f.lateness_p99_us},
          {"lateness_max_us", f.lateness_max_us},
          {"cpu_share", f.cpu_share},
          {"tick_cost_mean_us", f.tick_cost_mean_us},
          {"migrations", f.migrations},
          {"worker", f.worker},
          {"holds", f.holds}};
}

json to_json(const PacedRunResult& r) {
  json sessions = json::array(), floor = json::array();
  for (const auto& f : r.sessions) sessions.push_back(to_json(f));
  for (const auto& f : r.floor) floor.push_back(to_json(f));
  return {{"sessions", r.options.sessions}, {"duration_s", r.options.duration_s},
          {"scenario", r.options.scenario},  {"physics", r.options.physics ? "ode" : "none"},
          {"realtime", r.options.realtime},  {"paused", r.options.paused}, {"wall_s", r.wall_s},
          {"runner", r.options.own_threads ? "thread per session" : "pool"},
          {"workers", r.worker_busy_share.size()}, {"worker_busy_share", r.worker_busy_share},
          {"migrations", r.migrations},
          {"process_cpu_cores", r.process_cpu_cores}, {"holds", r.holds},
          {"floor", {{"sessions", r.options.floor_sessions}, {"missed_share", r.floor_missed_share},
                     {"max_consecutive_missed", r.floor_max_consecutive_missed}, {"per_session", floor}}},
          {"per_session", sessions}};
}

json to_json(const CapacityResult& r) {
  json trials = json::array();
  for (const auto& t : r.trials) trials.push_back(to_json(t));
  return {{"max_sessions", r.max_sessions},
          {"attempts_per_size", r.attempts},
          {"criterion", {{"max_missed_share_over_floor", kHoldMaxExtraMissedShare}, {"max_consecutive_missed", kHoldMaxMissedRun}}},
          {"trials", trials}};
}

double measure_tick_cost_s(const Model& model, const std::string& scenario, bool physics, int warmup, int ticks) {
  const SessionSetup setup = make_setup(model, scenario, model.defaults, scenario_object(model), 1, 3600.0, physics);
  auto session = make_session(model, setup, 64);
  for (int i = 0; i < warmup; ++i) step_session(model, *session);
  // The thread's CPU time, not wall time: on a loaded machine the wall time also counts the
  // time other processes held the core, which is not what a step costs.
  auto thread_cpu_s = [] {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
  };
  const double t0 = thread_cpu_s();
  for (int i = 0; i < ticks; ++i) step_session(model, *session);
  return (thread_cpu_s() - t0) / std::max(1, ticks);
}

namespace {

void print_session(const char* label, std::size_t i, const PacedSessionFigures& f, bool judged) {
  std::printf("  %-2s%-3zu %8lld %8lld %8.3f %6lld %8.1fus %8.1fus %8.1fus %6.1f %9.1f %3d%s\n", label, i + 1,
              static_cast<long long>(f.ticks), static_cast<long long>(f.missed_ticks), f.missed_share * 100,
              static_cast<long long>(f.max_consecutive_missed), f.lateness_p50_us, f.lateness_p99_us, f.lateness_max_us,
              f.cpu_share * 100, f.tick_cost_mean_us, f.worker, judged && !f.holds ? "  <- misses" : "");
}

void print_run(const PacedRunResult& r) {
  std::printf("%zu session(s), %s%s%s, %.1f s, %s: %s (process %.2f cores)\n", r.options.sessions,
              r.options.scenario.c_str(), r.options.physics ? " (physics ode)" : "", r.options.paused ? ", paused" : "",
              r.wall_s, r.options.own_threads ? "a thread per session" : "pool", r.holds ? "holds" : "does NOT hold",
              r.process_cpu_cores);
  std::printf("  floor: %zu paused loop(s) on threads of their own miss %.3f%% (longest run %lld)",
              r.floor.size(), r.floor_missed_share * 100, static_cast<long long>(r.floor_max_consecutive_missed));
  if (!r.worker_busy_share.empty()) {
    std::printf("; %zu workers busy", r.worker_busy_share.size());
    for (double b : r.worker_busy_share) std::printf(" %.0f%%", b * 100);
    std::printf(", %lld migrations", static_cast<long long>(r.migrations));
  }
  std::printf("\n  %-5s %8s %8s %8s %6s %10s %10s %10s %6s %9s %3s\n", "#", "ticks", "missed", "share%", "run",
              "late p50", "late p99", "late max", "cpu%", "tick us", "wkr");
  for (std::size_t i = 0; i < r.sessions.size(); ++i) print_session("", i, r.sessions[i], true);
  for (std::size_t i = 0; i < r.floor.size(); ++i) print_session("f", i, r.floor[i], false);
  std::fflush(stdout);
}

}  // namespace

int bench_rt(const std::shared_ptr<const Model>& model, const BenchRtCommand& c) {
  const double cost = measure_tick_cost_s(*model, c.run.scenario, c.run.physics, 500, 1000);
  std::printf("bench-rt: free-running %s step %.1f us (thread CPU time); a size holds when every stepping session "
              "misses at most %.1f percentage points more than the floor and never more than %lld in a row\n",
              c.run.scenario.c_str(), cost * 1e6, kHoldMaxExtraMissedShare * 100, static_cast<long long>(kHoldMaxMissedRun));
  json out;
  BenchRtCommand cmd = c;
  cmd.run.tick_cost_s = cost;  // the pool places the sessions by it until it has measured them
  if (c.find_max) {
    const CapacityResult cap = find_capacity(model, cmd.run, c.max_limit, c.attempts, print_run);
    std::printf("bench-rt: this machine holds %zu paced %s session(s) (searched 1..%zu, %g s per run, a size holds "
                "when one of %zu run(s) does)\n",
                cap.max_sessions, c.run.scenario.c_str(), c.max_limit, c.run.duration_s, cap.attempts);
    out = to_json(cap);
  } else {
    const PacedRunResult r = run_paced_sessions(model, cmd.run);
    print_run(r);
    out = to_json(r);
  }
  out["free_running_tick_cpu_us"] = cost * 1e6;
  out["hardware_threads"] = std::thread::hardware_concurrency();
  if (!c.json_path.empty()) {
    if (c.json_path == "-") {
      std::cout << out.dump(2) << '\n';
    } else {
      std::ofstream f(c.json_path);
      if (!f) throw std::runtime_error(c.json_path + ": cannot write the JSON");
      f << out.dump(2) << '\n';
      std::printf("bench-rt: wrote %s\n", c.json_path.c_str());
    }
  }
  return 0;
}

}  // namespace graspd::server
