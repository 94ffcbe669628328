// The loop pool (engine/loop/runner.hpp): paced workers stepping their tasks in turn, with
// per-task accounting, admission by measured busy share and migration off a late worker. The
// tasks here spin for a given CPU time per tick (thread CPU time, so that a preempted spin still
// costs what it says); short runs.
#include <gtest/gtest.h>
#include <time.h>

#include <array>
#include <chrono>
#include <thread>

#include "engine/loop/runner.hpp"

namespace graspd::engine {
namespace {

using namespace std::chrono_literals;

std::int64_t thread_cpu_ns() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

/// Spins `cost_us` of CPU time per tick; every `spike_every`-th tick spins `spike_us` instead.
class SpinTask : public PacedTask {
 public:
  explicit SpinTask(double cost_us, int spike_every = 0, double spike_us = 0)
      : cost_ns_(static_cast<std::int64_t>(cost_us * 1e3)), spike_every_(spike_every),
        spike_ns_(static_cast<std::int64_t>(spike_us * 1e3)) {}
  void tick() override {
    ++ticks_;
    const std::int64_t ns = spike_every_ > 0 && ticks_ % spike_every_ == 0 ? spike_ns_ : cost_ns_;
    const std::int64_t end = thread_cpu_ns() + ns;
    while (thread_cpu_ns() < end) {
    }
  }
  std::int64_t ticks() const { return ticks_.load(); }

 private:
  std::int64_t cost_ns_;
  int spike_every_;
  std::int64_t spike_ns_;
  std::atomic<std::int64_t> ticks_{0};
};

PoolOptions options(std::size_t workers, bool migrate = false) {
  PoolOptions o;
  o.workers = workers;
  o.migrate = migrate;
  o.window_s = 0.1;
  o.realtime = true;  // as serve: SCHED_FIFO when granted, so that a loaded host does not starve the spins
  return o;
}

TEST(LoopPool, StepsEveryTaskOncePerPeriodAndDetachLetsGo) {
  LoopPool pool(options(1));
  SpinTask a(10), b(10);
  ASSERT_EQ(pool.attach(a, 10e-6), 0);
  ASSERT_EQ(pool.attach(b, 10e-6), 0);
  std::this_thread::sleep_for(300ms);
  pool.detach(a);
  const std::int64_t a_ticks = a.ticks();
  std::this_thread::sleep_for(50ms);
  EXPECT_EQ(a.ticks(), a_ticks) << "a detached task is not stepped any more";
  EXPECT_EQ(a.account.worker.load(), -1);
  EXPECT_GT(b.ticks(), a_ticks) << "the other task goes on";
  pool.detach(b);
  // Both stepped in the same periods: about 300 of them (a loaded host may lose some).
  EXPECT_GT(a_ticks, 150);
  EXPECT_LT(a_ticks, 360);
  EXPECT_EQ(a.account.ticks.load(), a_ticks) << "the account counts the ticks the task saw";
  EXPECT_GT(a.account.cpu_share(), 0.005);
  EXPECT_LT(a.account.cpu_share(), 0.2) << "10 us of a 1 ms period";
}

TEST(LoopPool, CountsLateTicksPerTask) {
  // The first task spikes to 2.5 ms every 50th tick: the second, stepped after it in the same
  // period, starts more than a period late then, and the next period starts late for both.
  LoopPool pool(options(1));
  SpinTask spiky(5, 50, 2500), after(5);
  ASSERT_EQ(pool.attach(spiky, 5e-6), 0);
  ASSERT_EQ(pool.attach(after, 5e-6), 0);
  std::this_thread::sleep_for(600ms);
  pool.detach(spiky);
  pool.detach(after);
  const std::int64_t spikes = spiky.ticks() / 50;
  ASSERT_GE(spikes, 5);
  EXPECT_GE(after.account.missed.load(), spikes) << "each spike makes the task after it late";
  EXPECT_GE(after.account.max_consecutive.load(), 1);
  // Runs of late ticks end between two spikes (50 ticks apart); a shared host's own stalls can
  // lengthen one (5 was seen here once in six runs), so the bound is the spike period, not 3.
  EXPECT_LT(after.account.max_consecutive.load(), 50 + after.account.lost.load()) << "runs end after a spike";
  EXPECT_GT(after.account.lateness.max_s(), 1e-3);
  EXPECT_GE(after.account.lateness.quantile(0.99), after.account.lateness.quantile(0.5));
}

TEST(LoopPool, AdmitsByMeasuredBusyShare) {
  PoolOptions o = options(1);
  o.max_busy_share = 0.5;
  LoopPool pool(o);
  EXPECT_EQ(pool.place(900e-6), 0) << "an empty worker always takes a task";
  SpinTask a(200);
  ASSERT_EQ(pool.attach(a, 200e-6), 0);
  // Before the first window has measured it, the announced cost counts: 0.2 + 0.2 fits, 0.2 + 0.4 not.
  EXPECT_EQ(pool.place(200e-6), 0);
  EXPECT_EQ(pool.place(400e-6), -1);
  std::this_thread::sleep_for(400ms);  // measured over full windows now
  const auto f = pool.figures();
  ASSERT_EQ(f.size(), 1u);
  EXPECT_GT(f[0].busy_share, 0.1);
  EXPECT_LT(f[0].busy_share, 0.4);
  EXPECT_NEAR(f[0].expected_share, f[0].busy_share, 1e-9) << "no unmeasured task left";
  EXPECT_EQ(pool.place(400e-6), -1);
  SpinTask refused(1);
  EXPECT_EQ(pool.attach(refused, 400e-6), -1) << "refused: nothing attached";
  EXPECT_EQ(refused.account.worker.load(), -1);
  SpinTask b(200);
  EXPECT_EQ(pool.attach(b, 200e-6), 0);
  EXPECT_EQ(pool.place(200e-6), -1) << "the second one's announced cost counts at once";
  pool.detach(a);
  pool.detach(b);
}

TEST(LoopPool, PlacesOnTheLeastBusyWorker) {
  PoolOptions o = options(2);
  LoopPool pool(o);
  SpinTask a(300), b(50);
  const int wa = pool.attach(a, 300e-6);
  const int wb = pool.attach(b, 50e-6);
  EXPECT_NE(wa, wb) << "the second task goes to the empty worker";
  SpinTask c(50);
  EXPECT_EQ(pool.attach(c, 50e-6), wb) << "the third to the one with 50 us, not 300";
  pool.detach(a);
  pool.detach(b);
  pool.detach(c);
}

TEST(LoopPool, SpreadsTasksAnnouncedWithoutACost) {
  LoopPool pool(options(2));
  SpinTask a(5), b(5), c(5), d(5);
  std::array<int, 2> per_worker{};
  for (SpinTask* t : {&a, &b, &c, &d}) ++per_worker[static_cast<std::size_t>(pool.attach(*t, 0.0))];
  EXPECT_EQ(per_worker[0], 2) << "between equally busy workers the one with fewer tasks";
  EXPECT_EQ(per_worker[1], 2);
  for (SpinTask* t : {&a, &b, &c, &d}) pool.detach(*t);
}

TEST(LoopPool, MovesATaskOffALateWorker) {
  // Three tasks of 400 us on worker 0: 1.2 ms per 1 ms period, it runs late every window;
  // worker 1 is empty. A task moves over, and its accounting goes on where it was.
  LoopPool pool(options(2, true));
  SpinTask a(400), b(400), c(400);
  for (SpinTask* t : {&a, &b, &c}) ASSERT_EQ(pool.attach(*t, 400e-6, 0), 0);
  // The pool moves a task only when worker 0's measured CPU share exceeds what the move would put
  // on worker 1; on a host with more runnable threads than cores the worker gets less than the
  // 1.2 ms a period it asks for, and the move waits for a window in which it does (a container
  // test at load 6 saw none within 1.2 s).
  for (int i = 0; i < 100 && pool.migrations() == 0; ++i) std::this_thread::sleep_for(100ms);
  std::this_thread::sleep_for(300ms);
  const auto f = pool.figures();
  EXPECT_GE(pool.migrations(), 1);
  EXPECT_GE(f[1].tasks, 1u) << "worker 1 took a task";
  EXPECT_EQ(f[0].tasks + f[1].tasks, 3u);
  EXPECT_GE(f[0].late_windows, 1);
  std::int64_t moved = 0;
  for (SpinTask* t : {&a, &b, &c}) {
    moved += t->account.migrations.load();
    EXPECT_EQ(t->account.ticks.load(), t->ticks()) << "every tick counted once, across the move";
  }
  EXPECT_EQ(moved, pool.migrations());
  for (SpinTask* t : {&a, &b, &c}) pool.detach(*t);
}

}  // namespace
}  // namespace graspd::engine
