// A session's loop: one thread paced at 1 kHz on absolute deadlines. Each tick: drain the command
// mailbox, apply the commands, step the session (unless paused; honouring single steps and slow
// motion), publish a snapshot into the latest-value buffer and hand the new recording rows and
// events to the server through bounded single-producer queues. Never blocks, never allocates
// after warm-up (a reset to a new scenario excepted).
#pragma once

#include <array>
#include <atomic>
#include <memory>
#include <thread>

#include "engine/loop/commands.hpp"
#include "engine/loop/latest.hpp"
#include "engine/loop/mailbox.hpp"
#include "engine/loop/snapshot.hpp"

namespace graspd::engine {

struct RunnerOptions {
  double period_s = 0.001;
  std::size_t mailbox_capacity = 256;
  std::size_t row_queue_rows = 8192;    ///< 8 s of rows at 1 kHz before the server must drain
  std::size_t event_queue_size = 4096;
  bool realtime = false;                ///< try SCHED_FIFO and mlockall (a failure is a warning)
  double phase_s = 0.0;                 ///< first deadline one period plus this after start (staggers sessions)
};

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

class SessionRunner {
 public:
  SessionRunner(std::shared_ptr<const Model> model, std::unique_ptr<SessionData> data, RunnerOptions options = {});
  ~SessionRunner();
  SessionRunner(const SessionRunner&) = delete;
  SessionRunner& operator=(const SessionRunner&) = delete;

  /// Starts the paced loop thread. Any thread.
  void start();
  /// Stops and joins the loop thread. Any thread but the loop's.
  void stop();
  bool running() const { return running_.load(); }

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
  /// CPU time the loop thread has used (CLOCK_THREAD_CPUTIME_ID, read by the loop every 16
  /// periods and when it stops) and the wall time it has run, both in s: their ratio is the
  /// share of one core the session takes.
  double loop_cpu_s() const { return static_cast<double>(cpu_ns_.load(std::memory_order_relaxed)) * 1e-9; }
  double loop_wall_s() const { return static_cast<double>(wall_ns_.load(std::memory_order_relaxed)) * 1e-9; }
  /// Periods given up after a stall (more than 10 periods behind): counted in missed_ticks, not in
  /// ticks, so the share of missed periods is missed / (ticks + lost).
  std::int64_t lost_periods() const { return lost_.load(std::memory_order_relaxed); }

  /// The session data; only while stopped (tests).
  SessionData& data_for_tests() { return *data_; }

 private:
  void loop();
  void tick();  // one loop period
  void publish_outputs();

  std::shared_ptr<const Model> model_;
  std::unique_ptr<SessionData> data_;
  RunnerOptions options_;
  std::vector<std::string> columns_;
  BoundedQueue<Command> mailbox_;
  Latest<Snapshot> snapshots_;
  RowQueue rows_;
  SpscQueue<Event> events_;
  std::size_t recorded_rows_seen_ = 0;
  double scale_accumulator_ = 0.0;
  LoopTiming cached_timing_;  // loop thread only

  std::thread thread_;
  std::atomic<bool> running_{false}, stop_requested_{false};
  LatenessHistogram lateness_;
  std::atomic<std::int64_t> loop_ticks_{0}, missed_{0}, consecutive_{0}, max_consecutive_{0};
  std::atomic<std::int64_t> rows_dropped_{0}, events_dropped_{0};
  std::atomic<std::int64_t> step_count_{0}, step_ns_{0};
  std::atomic<std::int64_t> cpu_ns_{0}, wall_ns_{0}, lost_{0};
  std::atomic<std::int64_t> snapshot_wall_ns_{0};
};

}  // namespace graspd::engine
