#include "server/bench_rt.hpp"

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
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

PacedRunResult run_paced_sessions(const std::shared_ptr<const Model>& model, const PacedRunOptions& o) {
  PacedRunResult result;
  result.options = o;
  std::vector<std::unique_ptr<SessionRunner>> runners;
  for (std::size_t i = 0; i < o.sessions; ++i) {
    // The server's session: an hour long, a 64-row recording (the server keeps its own window).
    const SessionSetup setup = make_setup(*model, o.scenario, model->defaults, scenario_object(*model), i + 1, 3600.0,
                                          o.physics);
    RunnerOptions ro;
    ro.realtime = o.realtime;
    if (o.stagger) ro.phase_s = ro.period_s * static_cast<double>(i) / static_cast<double>(o.sessions);
    runners.push_back(std::make_unique<SessionRunner>(model, make_session(*model, setup, 64), ro));
    if (o.paused) {
      runners.back()->post(cmd::Pause{});
    }
  }
  std::vector<std::vector<double>> rows(runners.size());
  for (std::size_t i = 0; i < runners.size(); ++i) rows[i].resize(runners[i]->columns().size());

  const double cpu0 = process_cpu_s();
  const auto t0 = Clock::now();
  for (auto& r : runners) r->start();
  const auto end = t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.duration_s));
  Event e;
  while (Clock::now() < end) {
    // What the server's publisher does with every session (it ticks at 240 Hz).
    for (std::size_t i = 0; i < runners.size(); ++i) {
      while (runners[i]->rows().try_pop(rows[i].data())) {
      }
      while (runners[i]->events().try_pop(e)) {
      }
      runners[i]->snapshots().update();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(4));
  }
  for (auto& r : runners) r->stop();
  result.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  result.process_cpu_cores = (process_cpu_s() - cpu0) / result.wall_s;

  result.holds = !runners.empty();
  for (const auto& r : runners) {
    const LoopTiming t = r->timing();
    PacedSessionFigures f;
    f.ticks = t.ticks;
    f.missed_ticks = t.missed_ticks;
    f.max_consecutive_missed = t.max_consecutive_missed;
    const std::int64_t periods = t.ticks + r->lost_periods();  // lost periods count as missed ones
    f.missed_share = periods > 0 ? static_cast<double>(t.missed_ticks) / static_cast<double>(periods) : 1.0;
    f.lateness_p50_us = t.lateness_p50_s * 1e6;
    f.lateness_p99_us = t.lateness_p99_s * 1e6;
    f.lateness_max_us = t.lateness_max_s * 1e6;
    f.cpu_share = r->loop_wall_s() > 0 ? r->loop_cpu_s() / r->loop_wall_s() : 0.0;
    f.tick_cost_mean_us = t.tick_cost_mean_s * 1e6;
    f.holds = t.ticks > 0 && f.missed_share < kHoldMaxMissedShare && f.max_consecutive_missed <= kHoldMaxMissedRun;
    result.holds = result.holds && f.holds;
    result.sessions.push_back(f);
  }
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

json to_json(const PacedRunResult& r) {
  json sessions = json::array();
  for (const auto& f : r.sessions)
    sessions.push_back({{"ticks", f.ticks},
                        {"missed_ticks", f.missed_ticks},
                        {"missed_share", f.missed_share},
                        {"max_consecutive_missed", f.max_consecutive_missed},
                        {"lateness_p50_us", f.lateness_p50_us},
                        {"lateness_p99_us", f.lateness_p99_us},
                        {"lateness_max_us", f.lateness_max_us},
                        {"cpu_share", f.cpu_share},
                        {"tick_cost_mean_us", f.tick_cost_mean_us},
                        {"holds", f.holds}});
  return {{"sessions", r.options.sessions}, {"duration_s", r.options.duration_s},
          {"scenario", r.options.scenario},  {"physics", r.options.physics ? "ode" : "none"},
          {"realtime", r.options.realtime},  {"paused", r.options.paused}, {"wall_s", r.wall_s},
          {"process_cpu_cores", r.process_cpu_cores}, {"holds", r.holds},
          {"per_session", sessions}};
}

json to_json(const CapacityResult& r) {
  json trials = json::array();
  for (const auto& t : r.trials) trials.push_back(to_json(t));
  return {{"max_sessions", r.max_sessions},
          {"attempts_per_size", r.attempts},
          {"criterion", {{"max_missed_share", kHoldMaxMissedShare}, {"max_consecutive_missed", kHoldMaxMissedRun}}},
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

void print_run(const PacedRunResult& r) {
  std::printf("%zu session(s), %s%s%s, %.1f s: %s (process %.2f cores)\n", r.options.sessions, r.options.scenario.c_str(),
              r.options.physics ? " (physics ode)" : "", r.options.paused ? ", paused" : "", r.wall_s, r.holds ? "holds" : "does NOT hold",
              r.process_cpu_cores);
  std::printf("  %-3s %8s %8s %8s %6s %10s %10s %10s %6s %9s\n", "#", "ticks", "missed", "share%", "run", "late p50",
              "late p99", "late max", "cpu%", "tick us");
  for (std::size_t i = 0; i < r.sessions.size(); ++i) {
    const auto& f = r.sessions[i];
    std::printf("  %-3zu %8lld %8lld %8.3f %6lld %8.1fus %8.1fus %8.1fus %6.1f %9.1f%s\n", i + 1,
                static_cast<long long>(f.ticks), static_cast<long long>(f.missed_ticks), f.missed_share * 100,
                static_cast<long long>(f.max_consecutive_missed), f.lateness_p50_us, f.lateness_p99_us,
                f.lateness_max_us, f.cpu_share * 100, f.tick_cost_mean_us, f.holds ? "" : "  <- misses");
  }
  std::fflush(stdout);
}

}  // namespace

int bench_rt(const std::shared_ptr<const Model>& model, const BenchRtCommand& c) {
  const double cost = measure_tick_cost_s(*model, c.run.scenario, c.run.physics, 500, 1000);
  std::printf("bench-rt: free-running %s step %.1f us (thread CPU time); criterion: < %.1f%% missed ticks and runs of at most %lld\n",
              c.run.scenario.c_str(), cost * 1e6, kHoldMaxMissedShare * 100, static_cast<long long>(kHoldMaxMissedRun));
  json out;
  if (c.find_max) {
    const CapacityResult cap = find_capacity(model, c.run, c.max_limit, c.attempts, print_run);
    std::printf("bench-rt: this machine holds %zu paced %s session(s) (searched 1..%zu, %g s per run, a size holds "
                "when one of %zu run(s) does)\n",
                cap.max_sessions, c.run.scenario.c_str(), c.max_limit, c.run.duration_s, cap.attempts);
    out = to_json(cap);
  } else {
    const PacedRunResult r = run_paced_sessions(model, c.run);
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
