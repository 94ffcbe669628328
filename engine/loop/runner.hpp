// A session's loop, paced at 1 kHz on absolute deadlines by a worker of a LoopPool (a fixed pool
// of loop threads, each stepping its sessions in turn inside the period), or by a worker of its
// own. Each tick: drain the command mailbox, apply the commands, step the session (unless
// paused; honouring single steps and slow motion), publish a snapshot into the latest-value
// buffer and hand the new recording rows and events to the server through bounded
// single-producer queues. Never blocks, never allocates after warm-up (a reset to a new scenario
// excepted).
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <memory>
#include <thread>
#include <vector>

#include "engine/loop/commands.hpp"
#include "engine/loop/latest.hpp"
#include "engine/loop/mailbox.hpp"
#include "engine/loop/snapshot.hpp"

namespace graspd::engine {

/// Lateness histogram of the loop: 1 us bins up to 10 ms, and the maximum. Written by the loop
/// thread, read by any thread (relaxed atomics: a reader may see a tick half-counted).
class LatenessHistogram {
 public:
  static constexpr std::size_t kBins = 10000;
  void add(double lateness_s);
  double quantile(double q) const;  ///< seconds
  double max_s() const { return static_cast<double>(max_ns_.load(std::memory_order_relaxed)) * 1e-9; }
  std::int64_t count() const { return count_.load(std::memory_order_relaxed); }

 private:
  std::array<std::atomic<std::uint32_t>, kBins + 1> bins_{};
  std::atomic<std::int64_t> count_{0};
  std::atomic<std::int64_t> max_ns_{0};
};

/// One paced task's accounting: written by the worker that steps it (whichever that is: it
/// travels with the task when the task moves to another worker), read by any thread.
struct TickAccount {
  LatenessHistogram lateness;  ///< tick start - the period's deadline
  std::atomic<std::int64_t> ticks{0};            ///< periods stepped
  std::atomic<std::int64_t> missed{0};           ///< periods started more than one period late, and lost ones
  std::atomic<std::int64_t> consecutive{0}, max_consecutive{0};
  std::atomic<std::int64_t> lost{0};             ///< periods given up after a stall (in missed, not in ticks)
  std::atomic<std::int64_t> cpu_ns{0};           ///< the worker thread's CPU time spent in this task's ticks
  std::atomic<std::int64_t> wall_ns{0};          ///< wall time the task has been paced (periods x period)
  std::atomic<std::int64_t> migrations{0};       ///< moves to another worker
  std::atomic<int> worker{-1};                   ///< the worker stepping it, -1: none
  /// Counts one period that started `late_s` after its deadline (missed when > one period).
  void count_tick(double late_s, double period_s);
  /// The task's share of one core: CPU time over paced wall time (0 before any).
  double cpu_share() const;
};

/// Something a loop worker steps once per period (a session's tick).
class PacedTask {
 public:
  virtual ~PacedTask() = default;
  /// One loop period; called by the worker stepping the task (one thread at a time).
  virtual void tick() = 0;
  TickAccount account;

 private:
  friend class LoopPool;
  std::atomic<bool> detach_requested_{false};
  std::atomic<bool> attached_{false};
  double expected_cost_s_ = 0;  ///< until measured: admission and placement
};

struct PoolOptions {
  std::size_t workers = 0;      ///< 0: one per hardware thread
  double period_s = 0.001;
  bool realtime = false;        ///< workers try SCHED_FIFO (priority 80) and mlockall; a failure is one warning
  double max_busy_share = 0.75; ///< a worker takes a new task while its busy share plus the task's stays at most this
  bool migrate = true;          ///< move a task off a worker that runs late onto one with room
  double window_s = 0.25;       ///< busy share and lateness are judged per window of this length
  std::size_t max_tasks_per_worker = 256;
};

/// Figures of one worker, over its last completed window.
struct WorkerFigures {
  std::size_t tasks = 0;
  double busy_share = 0;           ///< the worker thread's CPU time / wall time (share of one core)
  double expected_share = 0;       ///< busy_share plus the expected cost of tasks not yet measured
  std::int64_t periods = 0;        ///< periods run since start
  std::int64_t late_windows = 0;   ///< windows in which some task's tick started over one period late
  std::int64_t migrations_out = 0;
};

/// A fixed pool of paced loop workers (threads), each stepping its tasks in turn inside every
/// period on absolute deadlines; per-task lateness and missed ticks as a thread per task would
/// count them. New tasks go to the worker with the lowest measured busy share; a worker that runs
/// late hands a task to one with room when that evens the load. Nothing here blocks a worker: the
/// inbox of new tasks is taken with try_lock, and its vectors are reserved up front.
class LoopPool {
 public:
  explicit LoopPool(PoolOptions options = {});
  ~LoopPool();
  LoopPool(const LoopPool&) = delete;
  LoopPool& operator=(const LoopPool&) = delete;

  std::size_t worker_count() const;
  const PoolOptions& options() const { return options_; }
  /// The worker a new task costing `cost_s` per tick would go to (the least busy), or -1 when
  /// even that one would exceed max_busy_share (an empty worker always takes one).
  int place(double cost_s) const;
  /// Starts stepping `task` (not attached elsewhere) on `worker`, or place()'s choice when
  /// worker < 0; returns the worker, or -1 (refused: nothing attached). Any thread but a worker.
  int attach(PacedTask& task, double cost_s, int worker = -1);
  /// Stops stepping `task`; returns once no worker touches it. Any thread but a worker.
  void detach(PacedTask& task);
  std::vector<WorkerFigures> figures() const;
  std::int64_t migrations() const { return migrations_.load(std::memory_order_relaxed); }

 private:
  struct Worker;
  void run_worker(std::size_t w);
  void step_period(Worker& w, std::chrono::steady_clock::time_point deadline);
  void end_window(Worker& w, std::int64_t cpu_ns, std::int64_t wall_ns);
  void maybe_migrate(Worker& from);
  double expected_share(const Worker& w) const;

  PoolOptions options_;
  std::vector<std::unique_ptr<Worker>> workers_;
  std::atomic<bool> stop_{false};
  std::atomic<std::int64_t> migrations_{0};
};

struct RunnerOptions {
  double period_s = 0.001;
  std::size_t mailbox_capacity = 256;
  std::size_t row_queue_rows = 8192;    ///< 8 s of rows at 1 kHz before the server must drain
  std::size_t event_queue_size = 4096;
  bool realtime = false;                ///< own worker only: try SCHED_FIFO and mlockall (a failure is a warning)
  /// The pool that steps the session; null: a worker thread of its own (a pool of one).
  std::shared_ptr<LoopPool> pool;
  int worker = -1;                      ///< the pool's worker to start on; -1: the pool places it
  double expected_cost_s = 0;           ///< step cost until measured (placement in the pool)
};

class SessionRunner final : public PacedTask {
 public:
  SessionRunner(std::shared_ptr<const Model> model, std::unique_ptr<SessionData> data, RunnerOptions options = {});
  ~SessionRunner() override;
  SessionRunner(const SessionRunner&) = delete;
  SessionRunner& operator=(const SessionRunner&) = delete;

  /// Starts pacing: on options.pool (throws std::runtime_error when the pool refuses it), or on a
  /// worker of its own. Any thread.
  void start();
  /// Stops pacing (returns once no worker steps the session). Any thread but a worker.
  void stop();
  bool running() const { return running_.load(); }
  /// The pool worker stepping the session, -1 when stopped.
  int worker() const { return account.worker.load(std::memory_order_relaxed); }

  /// Free-running (no pacing) in the caller's thread, for tests and benchmarks; only while stopped.
  void run_ticks(std::int64_t n);

  /// Queues a command for the next tick; false when the mailbox is full ("busy"). Any thread.
  bool post(const Command& command) { return mailbox_.try_push(command); }

  /// The latest snapshot (one reader at a time: the caller serialises readers).
  Latest<Snapshot>& snapshots() { return snapshots_; }
  /// wall_ns (steady clock) of the newest published snapshot, 0 before the first; any thread.
  std::int64_t snapshot_wall_ns() const { return snapshot_wall_ns_.load(std::memory_order_acquire); }
  /// Recording rows and events for the server (one consumer at a time).
  RowQueue& rows() { return rows_; }
  SpscQueue<Event>& events() { return events_; }

  const Model& model() const { return *model_; }
  const std::shared_ptr<const Model>& model_ptr() const { return model_; }
  const std::vector<std::string>& columns() const { return columns_; }

  LoopTiming timing() const;
  std::int64_t rows_dropped() const { return rows_dropped_.load(std::memory_order_relaxed); }
  std::int64_t events_dropped() const { return events_dropped_.load(std::memory_order_relaxed); }
  /// Mean CPU wall time of one session step (s), for admission control.
  double tick_cost_mean_s() const;
  /// CPU time the worker has spent in this session's ticks (CLOCK_THREAD_CPUTIME_ID) and the wall
  /// time it has been paced, both in s: their ratio is the share of one core the session takes.
  double loop_cpu_s() const { return static_cast<double>(account.cpu_ns.load(std::memory_order_relaxed)) * 1e-9; }
  double loop_wall_s() const { return static_cast<double>(account.wall_ns.load(std::memory_order_relaxed)) * 1e-9; }
  /// Periods given up after a stall (more than 10 periods behind): counted in missed_ticks, not in
  /// ticks, so the share of missed periods is missed / (ticks + lost).
  std::int64_t lost_periods() const { return account.lost.load(std::memory_order_relaxed); }

  /// The session data; only while stopped (tests).
  SessionData& data_for_tests() { return *data_; }

  void tick() override;  // one loop period

 private:
  void publish_outputs(bool row_is_current);

  std::shared_ptr<const Model> model_;
  std::unique_ptr<SessionData> data_;
  RunnerOptions options_;
  std::shared_ptr<LoopPool> pool_;  // options_.pool, or a pool of one worker of its own while running
  std::vector<std::string> columns_;
  BoundedQueue<Command> mailbox_;
  Latest<Snapshot> snapshots_;
  RowQueue rows_;
  SpscQueue<Event> events_;
  std::size_t recorded_rows_seen_ = 0;
  double scale_accumulator_ = 0.0;
  LoopTiming cached_timing_;  // loop thread only

  std::atomic<bool> running_{false};
  std::atomic<std::int64_t> rows_dropped_{0}, events_dropped_{0};
  std::atomic<std::int64_t> step_count_{0}, step_ns_{0};
  std::atomic<std::int64_t> snapshot_wall_ns_{0};
};

}  // namespace graspd::engine
