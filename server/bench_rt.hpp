// The real-time report (`graspd bench-rt`): N paced 1 kHz sessions side by side on the loop pool
// the server uses, beside paused loops on threads of their own (the host's floor: what a loop
// that does nothing misses here, in the same run), their missed ticks, lateness and CPU share,
// and the largest N this machine holds, judged against that floor. Also the free-running
// per-tick cost that `graspd serve` measures at startup for its admission control.
#pragma once

#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "engine/model/model.hpp"

namespace graspd::server {

/// A session holds real time when it misses at most this share of its ticks more than the
/// host's floor measured in the same run (0.1 percentage points) ...
inline constexpr double kHoldMaxExtraMissedShare = 0.001;
/// ... and never misses more than this many ticks in a row.
inline constexpr std::int64_t kHoldMaxMissedRun = 5;

struct PacedRunOptions {
  std::size_t sessions = 1;
  double duration_s = 10.0;
  std::string scenario = "lift";
  bool physics = true;
  bool realtime = true;   ///< SCHED_FIFO and mlockall for the loops (as serve, unless --no-realtime)
  bool paused = false;    ///< the stepping sessions stay paused too: the paced loops and their publication only
  std::size_t floor_sessions = 2;  ///< paused sessions, each on a thread of its own: the host's floor
  std::size_t workers = 0;         ///< the stepping sessions' pool: 0 one worker per core
  bool own_threads = false;        ///< a thread per stepping session instead of the pool (the old runner)
  double tick_cost_s = 0;          ///< a session's step cost announced to the pool (placement before it is measured)
};

struct PacedSessionFigures {
  std::int64_t ticks = 0, missed_ticks = 0, max_consecutive_missed = 0;
  double missed_share = 0;
  double lateness_p50_us = 0, lateness_p99_us = 0, lateness_max_us = 0;
  double cpu_share = 0;           ///< the worker's CPU time in this session's ticks / wall time (share of one core)
  double tick_cost_mean_us = 0;   ///< mean wall time of one session step
  std::int64_t migrations = 0;    ///< moves to another worker
  int worker = -1;                ///< the worker it ended on
  bool holds = false;             ///< within kHoldMaxExtraMissedShare of the floor and runs of at most kHoldMaxMissedRun
};

struct PacedRunResult {
  PacedRunOptions options;
  std::vector<PacedSessionFigures> sessions;  ///< the stepping ones
  std::vector<PacedSessionFigures> floor;     ///< the paused loops on threads of their own
  double floor_missed_share = 0;              ///< all floor loops' missed periods / their periods
  std::int64_t floor_max_consecutive_missed = 0;
  std::vector<double> worker_busy_share;      ///< the pool's workers, over their last window
  std::int64_t migrations = 0;
  double wall_s = 0;
  double process_cpu_cores = 0;  ///< the whole process's CPU time / wall time (cores busy)
  bool holds = false;            ///< every stepping session holds
};

/// Judges the stepping sessions against the floor: sets each one's `holds` (missed share at
/// most floor + kHoldMaxExtraMissedShare, no run over kHoldMaxMissedRun) and returns whether
/// all hold (false for none).
bool judge_against_floor(std::vector<PacedSessionFigures>& sessions, double floor_missed_share);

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
