// The real-time report (`graspd bench-rt`): N paced 1 kHz sessions side by side on the runner
// the server uses, their missed ticks, lateness and CPU share, and the largest N this machine
// holds. Also the free-running per-tick cost that `graspd serve` measures at startup for its
// admission control.
#pragma once

#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "engine/model/model.hpp"

namespace graspd::server {

/// A session holds real time when it misses under this share of its ticks ...
inline constexpr double kHoldMaxMissedShare = 0.002;
/// ... and never misses more than this many ticks in a row.
inline constexpr std::int64_t kHoldMaxMissedRun = 5;

struct PacedRunOptions {
  std::size_t sessions = 1;
  double duration_s = 10.0;
  std::string scenario = "lift";
  bool physics = true;
  bool realtime = false;  ///< SCHED_FIFO and mlockall for the loops (as serve --realtime)
  bool stagger = true;    ///< spread the sessions' deadlines over the period
  bool paused = false;    ///< the sessions stay paused: the paced loops and their publication only (the host's floor)
};

struct PacedSessionFigures {
  std::int64_t ticks = 0, missed_ticks = 0, max_consecutive_missed = 0;
  double missed_share = 0;
  double lateness_p50_us = 0, lateness_p99_us = 0, lateness_max_us = 0;
  double cpu_share = 0;           ///< the loop thread's CPU time / wall time (share of one core)
  double tick_cost_mean_us = 0;   ///< mean wall time of one session step
  bool holds = false;             ///< under kHoldMaxMissedShare and runs of at most kHoldMaxMissedRun
};

struct PacedRunResult {
  PacedRunOptions options;
  std::vector<PacedSessionFigures> sessions;
  double wall_s = 0;
  double process_cpu_cores = 0;  ///< the whole process's CPU time / wall time (cores busy)
  bool holds = false;            ///< every session holds
};

/// Runs `options.sessions` paced sessions for `options.duration_s` of wall time; the calling
/// thread drains their rows, events and snapshots every 4 ms as the server's publisher does.
PacedRunResult run_paced_sessions(const std::shared_ptr<const engine::Model>& model, const PacedRunOptions& options);

struct CapacityResult {
  std::size_t max_sessions = 0;  ///< the largest N that held (0: not even one)
  std::size_t attempts = 1;      ///< runs a size may take before it counts as failed
  std::vector<PacedRunResult> trials;  ///< every run, in order (a size may appear up to `attempts` times)
};

/// The largest N in [1, limit] that holds: N doubles until a size fails, then bisects. A size
/// holds when one of up to `attempts` runs of it holds (a shared machine's stalls are not the
/// loop's: a single stall of the host fails one run whatever N is). `run(n)` runs n sessions.
CapacityResult search_capacity(std::size_t limit, std::size_t attempts,
                               const std::function<PacedRunResult(std::size_t)>& run);

/// search_capacity over run_paced_sessions; every run takes options.duration_s; `progress`
/// sees each run as it ends.
CapacityResult find_capacity(const std::shared_ptr<const engine::Model>& model, PacedRunOptions options,
                             std::size_t limit, std::size_t attempts = 1,
                             const std::function<void(const PacedRunResult&)>& progress = {});

nlohmann::json to_json(const PacedRunResult& r);
nlohmann::json to_json(const CapacityResult& r);

/// Mean CPU time (s, the thread's) of one free-running step of `scenario` (the object `sphere` or the
/// default), after `warmup` steps, over `ticks` steps; the steps are run in the caller's thread.
double measure_tick_cost_s(const engine::Model& model, const std::string& scenario, bool physics, int warmup,
                           int ticks);

/// The `graspd bench-rt` command: prints the report (and writes JSON to `json_path`, "-" for
/// stdout). Returns the exit code: 0 when the run (or the capacity search) completed.
struct BenchRtCommand {
  PacedRunOptions run;
  bool find_max = false;
  std::size_t max_limit = 64;
  std::size_t attempts = 1;  ///< --find-max: runs per size before it counts as failed
  std::string json_path;
};
int bench_rt(const std::shared_ptr<const engine::Model>& model, const BenchRtCommand& command);

}  // namespace graspd::server
