#include "engine/loop/runner.hpp"

#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <mutex>
#include <stdexcept>

namespace graspd::engine {
namespace {

using Clock = std::chrono::steady_clock;

constexpr int kMaxCommandsPerTick = 64;  // bounds the time a burst of commands can take
// The pool's fixed choices (not grasp tuning; PoolOptions holds what a deployment sets):
constexpr int kRealtimePriority = 80;                    // SCHED_FIFO priority of a realtime worker (1-99)
constexpr int kMigrationCooldownWindows = 4;             // windows a worker keeps its tasks after handing one off
constexpr int kStallPeriods = 10;                        // this far behind, lost periods are skipped, not caught up
constexpr std::chrono::microseconds kDetachPoll{200};    // how often detach looks whether the worker let go
constexpr std::int64_t kTimingRefreshPeriods = 128;      // the lateness quantiles are recomputed this often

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
  sp.sched_priority = kRealtimePriority;
  if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
    static std::once_flag warned;  // one warning per process, not one per loop thread
    const int error = errno;
    std::call_once(warned, [error] {
      std::fprintf(stderr, "warning: SCHED_FIFO not granted (%s); the loops run with ordinary scheduling\n",
                   std::strerror(error));
    });
  }
  // Once per process (MCL_FUTURE covers what comes later): mlockall holds the address space while
  // it faults every page in, which stalled the loops already running for more than 10 ms when
  // each new session's loop called it (bench-rt --realtime, 8 sessions).
  static std::once_flag locked;
  std::call_once(locked, [] {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0)
      std::fprintf(stderr, "warning: mlockall failed (%s); memory may be paged\n", std::strerror(errno));
  });
}

std::chrono::nanoseconds to_ns(double s) {
  return std::chrono::nanoseconds(static_cast<std::int64_t>(std::llround(s * 1e9)));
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

void TickAccount::count_tick(double late_s, double period_s) {
  lateness.add(late_s);
  ticks.fetch_add(1, std::memory_order_relaxed);
  if (late_s > period_s) {
    missed.fetch_add(1, std::memory_order_relaxed);
    const auto run = consecutive.fetch_add(1, std::memory_order_relaxed) + 1;
    if (run > max_consecutive.load(std::memory_order_relaxed)) max_consecutive.store(run, std::memory_order_relaxed);
  } else {
    consecutive.store(0, std::memory_order_relaxed);
  }
}

double TickAccount::cpu_share() const {
  const auto wall = wall_ns.load(std::memory_order_relaxed);
  return wall > 0 ? static_cast<double>(cpu_ns.load(std::memory_order_relaxed)) / static_cast<double>(wall) : 0.0;
}

// ---------------------------------------------------------------------------------------------
// LoopPool

struct LoopPool::Worker {
  std::size_t index = 0;
  std::thread thread;
  std::mutex inbox_mu;                 // guards inbox: attach() and other workers push, the worker try_locks
  std::vector<PacedTask*> inbox;       // reserved: no allocation when a task arrives
  std::atomic<std::size_t> inbox_size{0};
  std::vector<PacedTask*> tasks;       // the worker thread only; reserved
  std::atomic<std::size_t> task_count{0};
  /// Tasks whose first full window is not yet measured: their expected cost is in pending_cost_ns
  /// (worker thread only; reserved).
  std::vector<PacedTask*> fresh;
  std::vector<std::int64_t> fresh_window;  // the window each fresh task arrived in
  std::atomic<std::int64_t> pending_cost_ns{0};  // sum of the fresh tasks' costs (ns per tick)
  std::atomic<std::int64_t> busy_ppm{0};         // CPU time / wall time over the last window, x 1e6
  std::atomic<std::int64_t> periods{0}, late_windows{0}, migrations_out{0};
  std::int64_t window = 0;                       // windows completed
  bool late_in_window = false;
  int cooldown_windows = 0;
};

LoopPool::LoopPool(PoolOptions options) : options_(options) {
  if (!(options_.period_s > 0)) throw std::invalid_argument("LoopPool: the period must be positive");
  if (options_.workers == 0) options_.workers = std::max(1u, std::thread::hardware_concurrency());
  for (std::size_t i = 0; i < options_.workers; ++i) {
    auto w = std::make_unique<Worker>();
    w->index = i;
    w->inbox.reserve(options_.max_tasks_per_worker);
    w->tasks.reserve(options_.max_tasks_per_worker);
    w->fresh.reserve(options_.max_tasks_per_worker);
    w->fresh_window.reserve(options_.max_tasks_per_worker);
    workers_.push_back(std::move(w));
  }
  for (std::size_t i = 0; i < workers_.size(); ++i) workers_[i]->thread = std::thread([this, i] { run_worker(i); });
}

LoopPool::~LoopPool() {
  stop_ = true;
  for (auto& w : workers_)
    if (w->thread.joinable()) w->thread.join();
  // Every worker has ended: let go of what any of them still held (a task moved at the very end).
  for (auto& w : workers_) {
    for (PacedTask* t : w->tasks) t->account.worker = -1, t->attached_ = false;
    for (PacedTask* t : w->inbox) t->account.worker = -1, t->attached_ = false;
  }
}

std::size_t LoopPool::worker_count() const { return workers_.size(); }

double LoopPool::expected_share(const Worker& w) const {
  return static_cast<double>(w.busy_ppm.load(std::memory_order_relaxed)) * 1e-6 +
         static_cast<double>(w.pending_cost_ns.load(std::memory_order_relaxed)) * 1e-9 / options_.period_s;
}

int LoopPool::place(double cost_s) const {
  int best = -1;
  double best_share = std::numeric_limits<double>::infinity();
  std::size_t best_n = 0;
  for (const auto& w : workers_) {
    const std::size_t n = w->task_count.load(std::memory_order_relaxed) + w->inbox_size.load(std::memory_order_relaxed);
    if (n >= options_.max_tasks_per_worker) continue;
    const double share = n == 0 ? 0.0 : expected_share(*w);
    // The least busy; between equals (tasks announced without a cost, before any window) the one with fewer tasks.
    if (share < best_share || (share == best_share && n < best_n))
      best_share = share, best_n = n, best = static_cast<int>(w->index);
  }
  if (best < 0) return -1;
  const bool empty = workers_[static_cast<std::size_t>(best)]->task_count.load() +
                         workers_[static_cast<std::size_t>(best)]->inbox_size.load() == 0;
  if (!empty && best_share + std::max(0.0, cost_s) / options_.period_s > options_.max_busy_share) return -1;
  return best;
}

int LoopPool::attach(PacedTask& task, double cost_s, int worker) {
  if (task.attached_.load()) throw std::logic_error("LoopPool::attach: the task is already attached");
  if (worker >= static_cast<int>(workers_.size())) throw std::invalid_argument("LoopPool::attach: no such worker");
  const int w_index = worker >= 0 ? worker : place(cost_s);
  if (w_index < 0) return -1;
  Worker& w = *workers_[static_cast<std::size_t>(w_index)];
  std::lock_guard lock(w.inbox_mu);
  if (w.inbox.size() + w.task_count.load() >= options_.max_tasks_per_worker) return -1;
  task.detach_requested_ = false;
  task.expected_cost_s_ = std::max(0.0, cost_s);
  task.account.worker = w_index;
  task.attached_ = true;
  w.pending_cost_ns.fetch_add(static_cast<std::int64_t>(task.expected_cost_s_ * 1e9));
  w.inbox.push_back(&task);
  w.inbox_size.store(w.inbox.size());
  return w_index;
}

void LoopPool::detach(PacedTask& task) {
  task.detach_requested_ = true;
  while (task.attached_.load(std::memory_order_acquire)) std::this_thread::sleep_for(kDetachPoll);
  task.detach_requested_ = false;
}

std::vector<WorkerFigures> LoopPool::figures() const {
  std::vector<WorkerFigures> out;
  for (const auto& w : workers_) {
    WorkerFigures f;
    f.tasks = w->task_count.load() + w->inbox_size.load();
    f.busy_share = static_cast<double>(w->busy_ppm.load()) * 1e-6;
    f.expected_share = expected_share(*w);
    f.periods = w->periods.load();
    f.late_windows = w->late_windows.load();
    f.migrations_out = w->migrations_out.load();
    out.push_back(f);
  }
  return out;
}

namespace {

/// Takes the tasks waiting in a worker's inbox (never waits for the lock: next period then).
template <class Worker>
void take_inbox(Worker& w) {
  if (w.inbox_size.load(std::memory_order_acquire) == 0) return;
  std::unique_lock lock(w.inbox_mu, std::try_to_lock);
  if (!lock.owns_lock()) return;
  for (auto* t : w.inbox) {
    w.tasks.push_back(t);
    w.fresh.push_back(t);
    w.fresh_window.push_back(w.window);
  }
  w.inbox.clear();
  w.inbox_size.store(0, std::memory_order_release);
  w.task_count.store(w.tasks.size(), std::memory_order_relaxed);
}

}  // namespace

void LoopPool::step_period(Worker& w, std::chrono::steady_clock::time_point deadline) {
  take_inbox(w);
  const double period_s = options_.period_s;
  const auto period_ns = static_cast<std::int64_t>(std::llround(period_s * 1e9));
  std::int64_t cpu = thread_cpu_ns();
  for (std::size_t i = 0; i < w.tasks.size();) {
    PacedTask* t = w.tasks[i];
    if (t->detach_requested_.load(std::memory_order_relaxed)) {
      w.tasks.erase(w.tasks.begin() + static_cast<std::ptrdiff_t>(i));
      w.task_count.store(w.tasks.size(), std::memory_order_relaxed);
      for (std::size_t k = 0; k < w.fresh.size(); ++k)
        if (w.fresh[k] == t) {
          w.pending_cost_ns.fetch_sub(static_cast<std::int64_t>(t->expected_cost_s_ * 1e9));
          w.fresh.erase(w.fresh.begin() + static_cast<std::ptrdiff_t>(k));
          w.fresh_window.erase(w.fresh_window.begin() + static_cast<std::ptrdiff_t>(k));
          break;
        }
      t->account.worker.store(-1, std::memory_order_relaxed);
      t->attached_.store(false, std::memory_order_release);
      continue;
    }
    const double late_s = std::chrono::duration<double>(Clock::now() - deadline).count();
    t->account.count_tick(late_s, period_s);
    if (late_s > period_s) w.late_in_window = true;
    t->tick();
    const std::int64_t after = thread_cpu_ns();
    t->account.cpu_ns.fetch_add(after - cpu, std::memory_order_relaxed);
    t->account.wall_ns.fetch_add(period_ns, std::memory_order_relaxed);
    cpu = after;
    ++i;
  }
}

void LoopPool::end_window(Worker& w, std::int64_t cpu_ns, std::int64_t wall_ns) {
  w.busy_ppm.store(wall_ns > 0 ? cpu_ns * 1000000 / wall_ns : 0, std::memory_order_relaxed);
  // Tasks that have now been measured over a full window leave the expected cost.
  for (std::size_t k = 0; k < w.fresh.size();) {
    if (w.fresh_window[k] < w.window) {
      w.pending_cost_ns.fetch_sub(static_cast<std::int64_t>(w.fresh[k]->expected_cost_s_ * 1e9));
      w.fresh.erase(w.fresh.begin() + static_cast<std::ptrdiff_t>(k));
      w.fresh_window.erase(w.fresh_window.begin() + static_cast<std::ptrdiff_t>(k));
    } else {
      ++k;
    }
  }
  ++w.window;
  if (w.late_in_window) w.late_windows.fetch_add(1, std::memory_order_relaxed);
  if (w.cooldown_windows > 0) --w.cooldown_windows;
  else if (w.late_in_window && options_.migrate) maybe_migrate(w);
  w.late_in_window = false;
}

void LoopPool::maybe_migrate(Worker& from) {
  if (from.tasks.size() < 2 || stop_.load()) return;
  // The last task in the period starts latest: it moves, when another worker then carries
  // less than this one would keep (the load evens out; no moving back and forth).
  PacedTask* t = from.tasks.back();
  const double share = std::max(t->account.cpu_share(), t->expected_cost_s_ / options_.period_s);
  const double from_share = static_cast<double>(from.busy_ppm.load()) * 1e-6;
  Worker* target = nullptr;
  double target_share = std::numeric_limits<double>::infinity();
  for (auto& w : workers_) {
    if (w.get() == &from) continue;
    const double s = expected_share(*w);
    if (s < target_share) target_share = s, target = w.get();
  }
  if (!target || target_share + share >= from_share) return;
  std::unique_lock lock(target->inbox_mu, std::try_to_lock);
  if (!lock.owns_lock() || target->inbox.size() + target->task_count.load() >= options_.max_tasks_per_worker) return;
  from.tasks.pop_back();
  from.task_count.store(from.tasks.size(), std::memory_order_relaxed);
  for (std::size_t k = 0; k < from.fresh.size(); ++k)
    if (from.fresh[k] == t) {
      from.pending_cost_ns.fetch_sub(static_cast<std::int64_t>(t->expected_cost_s_ * 1e9));
      from.fresh.erase(from.fresh.begin() + static_cast<std::ptrdiff_t>(k));
      from.fresh_window.erase(from.fresh_window.begin() + static_cast<std::ptrdiff_t>(k));
      break;
    }
  // The target counts it at its measured share until its own window has measured it.
  t->expected_cost_s_ = share * options_.period_s;
  target->pending_cost_ns.fetch_add(static_cast<std::int64_t>(t->expected_cost_s_ * 1e9));
  t->account.worker.store(static_cast<int>(target->index), std::memory_order_relaxed);
  t->account.migrations.fetch_add(1, std::memory_order_relaxed);
  target->inbox.push_back(t);
  target->inbox_size.store(target->inbox.size(), std::memory_order_release);
  from.migrations_out.fetch_add(1, std::memory_order_relaxed);
  migrations_.fetch_add(1, std::memory_order_relaxed);
  from.cooldown_windows = kMigrationCooldownWindows;
}

void LoopPool::run_worker(std::size_t index) {
  Worker& w = *workers_[index];
  if (options_.realtime) try_realtime();
  const auto period = std::chrono::duration_cast<Clock::duration>(to_ns(options_.period_s));
  // Workers' deadlines spread over the period.
  const auto phase = std::chrono::duration_cast<Clock::duration>(
      to_ns(options_.period_s * static_cast<double>(index) / static_cast<double>(workers_.size())));
  const auto window = std::chrono::duration_cast<Clock::duration>(to_ns(options_.window_s));
  auto deadline = Clock::now() + period + phase;
  auto window_wall = Clock::now();
  std::int64_t window_cpu = thread_cpu_ns();
  while (!stop_.load(std::memory_order_relaxed)) {
    std::this_thread::sleep_until(deadline);
    step_period(w, deadline);
    w.periods.fetch_add(1, std::memory_order_relaxed);
    deadline += period;
    // Far behind (a stall): give up the lost periods, counted as missed, instead of a burst.
    const auto behind = Clock::now() - deadline;
    if (behind > kStallPeriods * period) {
      const auto lost = behind / period;
      for (PacedTask* t : w.tasks) {
        t->account.missed.fetch_add(lost, std::memory_order_relaxed);
        t->account.lost.fetch_add(lost, std::memory_order_relaxed);
        t->account.wall_ns.fetch_add(lost * std::chrono::duration_cast<std::chrono::nanoseconds>(period).count(),
                                     std::memory_order_relaxed);
      }
      deadline += lost * period;
      w.late_in_window = true;
    }
    // Windows of wall time: a stalled worker still closes its windows on time.
    if (const auto now = Clock::now(); now - window_wall >= window) {
      const std::int64_t cpu = thread_cpu_ns();
      end_window(w, cpu - window_cpu, std::chrono::duration_cast<std::chrono::nanoseconds>(now - window_wall).count());
      window_wall = now, window_cpu = cpu;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// SessionRunner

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
  if (running_.load()) return;
  if (options_.pool) {
    pool_ = options_.pool;
  } else {
    PoolOptions own;
    own.workers = 1;
    own.period_s = options_.period_s;
    own.realtime = options_.realtime;
    own.max_busy_share = std::numeric_limits<double>::infinity();
    own.migrate = false;
    own.max_tasks_per_worker = 1;
    pool_ = std::make_shared<LoopPool>(own);
  }
  if (pool_->attach(*this, options_.expected_cost_s, options_.pool ? options_.worker : 0) < 0) {
    pool_.reset();
    throw std::runtime_error("no loop worker has room for another session");
  }
  running_ = true;
}

void SessionRunner::stop() {
  if (pool_) pool_->detach(*this);
  pool_.reset();  // a worker of its own ends here
  running_ = false;
}

void SessionRunner::run_ticks(std::int64_t n) {
  for (std::int64_t i = 0; i < n; ++i) {
    account.ticks.fetch_add(1, std::memory_order_relaxed);
    tick();
  }
}

void SessionRunner::tick() {
  SessionData& d = *data_;
  d.missed_deadlines_in_row = account.consecutive.load(std::memory_order_relaxed);  // the driver watchdog's input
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
  bool row_is_current = false;  // commands come before the step, so a step's row is the state
  if (step) {
    const auto t0 = Clock::now();
    row_is_current = step_session(*model_, d);
    step_ns_.fetch_add(std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0).count(),
                       std::memory_order_relaxed);
    step_count_.fetch_add(1, std::memory_order_relaxed);
  }
  publish_outputs(row_is_current);
}

void SessionRunner::publish_outputs(bool row_is_current) {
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
  fill_snapshot(*model_, d, s, row_is_current && rec.size() > 0 ? rec.row(rec.size() - 1) : std::span<const double>{});
  s.wall_ns = now_ns();
  // Quantiles scan the histogram: refresh them every kTimingRefreshPeriods periods only.
  const std::int64_t ticks = account.ticks.load(std::memory_order_relaxed);
  if (ticks % kTimingRefreshPeriods == 1 || cached_timing_.ticks == 0) cached_timing_ = timing();
  s.loop = cached_timing_;
  s.loop.ticks = ticks;
  s.loop.missed_ticks = account.missed.load(std::memory_order_relaxed);
  s.loop.consecutive_missed = account.consecutive.load(std::memory_order_relaxed);
  s.loop.max_consecutive_missed = account.max_consecutive.load(std::memory_order_relaxed);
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
  t.ticks = account.ticks.load(std::memory_order_relaxed);
  t.missed_ticks = account.missed.load(std::memory_order_relaxed);
  t.consecutive_missed = account.consecutive.load(std::memory_order_relaxed);
  t.max_consecutive_missed = account.max_consecutive.load(std::memory_order_relaxed);
  t.lateness_p50_s = account.lateness.quantile(0.5);
  t.lateness_p99_s = account.lateness.quantile(0.99);
  t.lateness_max_s = account.lateness.max_s();
  t.tick_cost_mean_s = tick_cost_mean_s();
  return t;
}

}  // namespace graspd::engine
