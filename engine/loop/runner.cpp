#include "engine/loop/runner.hpp"

#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <mutex>

namespace graspd::engine {
namespace {

using Clock = std::chrono::steady_clock;

constexpr int kMaxCommandsPerTick = 64;  // bounds the time a burst of commands can take

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count();
}

/// CPU time of the calling thread (ns).
std::int64_t thread_cpu_ns() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

void try_realtime() {
  sched_param sp{};
  sp.sched_priority = 80;
  if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0)
    std::fprintf(stderr, "warning: SCHED_FIFO not granted (%s); running with ordinary scheduling\n",
                 std::strerror(errno));
  // Once per process (MCL_FUTURE covers what comes later): mlockall holds the address space while
  // it faults every page in, which stalled the loops already running for more than 10 ms when
  // each new session's loop called it (bench-rt --realtime, 8 sessions).
  static std::once_flag locked;
  std::call_once(locked, [] {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0)
      std::fprintf(stderr, "warning: mlockall failed (%s); memory may be paged\n", std::strerror(errno));
  });
}

}  // namespace

void LatenessHistogram::add(double lateness_s) {
  const double us = std::max(0.0, lateness_s * 1e6);
  const auto bin = us >= static_cast<double>(kBins) ? kBins : static_cast<std::size_t>(us);
  bins_[bin].fetch_add(1, std::memory_order_relaxed);
  count_.fetch_add(1, std::memory_order_relaxed);
  const auto ns = static_cast<std::int64_t>(std::max(0.0, lateness_s) * 1e9);
  if (ns > max_ns_.load(std::memory_order_relaxed)) max_ns_.store(ns, std::memory_order_relaxed);
}

double LatenessHistogram::quantile(double q) const {
  const std::int64_t n = count();
  if (n == 0) return 0.0;
  const auto target = static_cast<std::int64_t>(std::ceil(q * static_cast<double>(n)));
  std::int64_t seen = 0;
  for (std::size_t i = 0; i <= kBins; ++i) {
    seen += bins_[i].load(std::memory_order_relaxed);
    if (seen >= target) return i == kBins ? max_s() : (static_cast<double>(i) + 0.5) * 1e-6;
  }
  return max_s();
}

SessionRunner::SessionRunner(std::shared_ptr<const Model> model, std::unique_ptr<SessionData> data,
                             RunnerOptions options)
    : model_(std::move(model)),
      data_(std::move(data)),
      options_(options),
      columns_(data_->recording.columns()),
      mailbox_(options.mailbox_capacity),
      snapshots_(make_snapshot(*model_)),
      rows_(data_->recording.column_count(), options.row_queue_rows),
      events_(options.event_queue_size) {
  recorded_rows_seen_ = data_->recording.total_rows();
}

SessionRunner::~SessionRunner() { stop(); }

void SessionRunner::start() {
  if (running_.exchange(true)) return;
  stop_requested_ = false;
  thread_ = std::thread([this] { loop(); });
}

void SessionRunner::stop() {
  stop_requested_ = true;
  if (thread_.joinable()) thread_.join();
  running_ = false;
}

void SessionRunner::run_ticks(std::int64_t n) {
  for (std::int64_t i = 0; i < n; ++i) {
    loop_ticks_.fetch_add(1, std::memory_order_relaxed);
    tick();
  }
}

void SessionRunner::loop() {
  if (options_.realtime) try_realtime();
  const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options_.period_s));
  const auto started = Clock::now();
  const std::int64_t cpu_start = thread_cpu_ns();
  const std::int64_t cpu_before = cpu_ns_.load(), wall_before = wall_ns_.load();  // a restart adds to them
  auto book_cpu = [&] {
    cpu_ns_.store(cpu_before + thread_cpu_ns() - cpu_start, std::memory_order_relaxed);
    wall_ns_.store(wall_before + std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - started).count(),
                   std::memory_order_relaxed);
  };
  auto deadline = started + period +
                  std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options_.phase_s));
  while (!stop_requested_.load(std::memory_order_relaxed)) {
    std::this_thread::sleep_until(deadline);
    const auto woke = Clock::now();
    const auto late = woke - deadline;
    lateness_.add(std::chrono::duration<double>(late).count());
    loop_ticks_.fetch_add(1, std::memory_order_relaxed);
    if (late > period) {
      missed_.fetch_add(1, std::memory_order_relaxed);
      const auto run = consecutive_.fetch_add(1, std::memory_order_relaxed) + 1;
      if (run > max_consecutive_.load(std::memory_order_relaxed)) max_consecutive_.store(run, std::memory_order_relaxed);
    } else {
      consecutive_.store(0, std::memory_order_relaxed);
    }
    tick();
    if ((loop_ticks_.load(std::memory_order_relaxed) & 15) == 0) book_cpu();
    deadline += period;
    // Far behind (a stall): give up the lost periods, counted as missed, instead of a burst.
    const auto behind = Clock::now() - deadline;
    if (behind > 10 * period) {
      const auto lost = behind / period;
      missed_.fetch_add(lost, std::memory_order_relaxed);
      lost_.fetch_add(lost, std::memory_order_relaxed);
      deadline += lost * period;
    }
  }
  book_cpu();
}

void SessionRunner::tick() {
  SessionData& d = *data_;
  d.missed_deadlines_in_row = consecutive_.load(std::memory_order_relaxed);  // the driver watchdog's input
  Command c;
  for (int i = 0; i < kMaxCommandsPerTick && mailbox_.try_pop(c); ++i) apply_command(*model_, d, c);

  bool step = false;
  RunControl& ctl = d.control;
  if (ctl.paused) {
    scale_accumulator_ = 0.0;
    if (ctl.steps_requested > 0) {
      --ctl.steps_requested;
      step = true;
    }
  } else {
    scale_accumulator_ += ctl.time_scale;
    if (scale_accumulator_ >= 1.0 - 1e-9) {
      scale_accumulator_ -= 1.0;
      step = true;
    }
  }
  if (step) {
    const auto t0 = Clock::now();
    step_session(*model_, d);
    step_ns_.fetch_add(std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0).count(),
                       std::memory_order_relaxed);
    step_count_.fetch_add(1, std::memory_order_relaxed);
  }
  publish_outputs();
}

void SessionRunner::publish_outputs() {
  SessionData& d = *data_;
  // New recording rows (normally one per step).
  const Recording& rec = d.recording;
  const std::size_t fresh = std::min(rec.total_rows() - recorded_rows_seen_, rec.size());
  for (std::size_t i = rec.size() - fresh; i < rec.size(); ++i)
    if (!rows_.try_push(rec.row(i).data())) rows_dropped_.fetch_add(1, std::memory_order_relaxed);
  recorded_rows_seen_ = rec.total_rows();
  // New events; the vector keeps its capacity.
  for (const Event& e : d.events)
    if (!events_.try_push(e)) events_dropped_.fetch_add(1, std::memory_order_relaxed);
  d.events.clear();

  Snapshot& s = snapshots_.back();
  fill_snapshot(*model_, d, s);
  s.wall_ns = now_ns();
  // Quantiles scan the histogram: refresh them every 128 periods only.
  if (loop_ticks_.load(std::memory_order_relaxed) % 128 == 1 || cached_timing_.ticks == 0) cached_timing_ = timing();
  s.loop = cached_timing_;
  s.loop.ticks = loop_ticks_.load(std::memory_order_relaxed);
  s.loop.missed_ticks = missed_.load(std::memory_order_relaxed);
  s.loop.consecutive_missed = consecutive_.load(std::memory_order_relaxed);
  s.loop.max_consecutive_missed = max_consecutive_.load(std::memory_order_relaxed);
  const std::int64_t wall_ns = s.wall_ns;
  snapshots_.publish();
  snapshot_wall_ns_.store(wall_ns, std::memory_order_release);
}

double SessionRunner::tick_cost_mean_s() const {
  const auto n = step_count_.load(std::memory_order_relaxed);
  return n > 0 ? static_cast<double>(step_ns_.load(std::memory_order_relaxed)) * 1e-9 / static_cast<double>(n) : 0.0;
}

LoopTiming SessionRunner::timing() const {
  LoopTiming t;
  t.ticks = loop_ticks_.load(std::memory_order_relaxed);
  t.missed_ticks = missed_.load(std::memory_order_relaxed);
  t.consecutive_missed = consecutive_.load(std::memory_order_relaxed);
  t.max_consecutive_missed = max_consecutive_.load(std::memory_order_relaxed);
  t.lateness_p50_s = lateness_.quantile(0.5);
  t.lateness_p99_s = lateness_.quantile(0.99);
  t.lateness_max_s = lateness_.max_s();
  t.tick_cost_mean_s = tick_cost_mean_s();
  return t;
}

}  // namespace graspd::engine
