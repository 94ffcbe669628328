// The session runner (engine/loop/runner.hpp), in a binary of its own because it replaces the global
// operator new: no heap allocation in a tick after warm-up, commands reach the session, pacing
// counts missed ticks, the mailbox and queues hold.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <new>
#include <thread>

#include "engine/loop/runner.hpp"
#include "engine/scenario/scenario.hpp"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void* operator new(std::size_t size, std::align_val_t al) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  const auto a = static_cast<std::size_t>(al);
  if (void* p = std::aligned_alloc(a, (size + a - 1) / a * a)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size, std::align_val_t al) { return operator new(size, al); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace graspd::engine {
namespace {

std::shared_ptr<const Model> test_model() {
  static auto model = load_model(std::string(GRASPD_SOURCE_DIR) + "/tests/server/data/scene.json");
  return model;
}

std::unique_ptr<SessionRunner> make_runner(const std::string& scenario = "fig12") {
  auto model = test_model();
  const SessionSetup setup = make_setup(*model, scenario, model->defaults, model->object_index(model->default_object), 1, 60.0);
  return std::make_unique<SessionRunner>(model, make_session(*model, setup, 64));
}

void drain(SessionRunner& r, std::vector<double>& row) {
  while (r.rows().try_pop(row.data())) {
  }
  Event e;
  while (r.events().try_pop(e)) {
  }
}

TEST(Runner, NoAllocationPerTickAfterWarmUp) {
  auto runner = make_runner();
  cmd::DragStart drag;
  drag.point_world_m = {0.55, 0.0, 0.73};
  drag.target_world_m = Vec3Values{0.55, 0.02, 0.73};
  std::vector<double> row(runner->rows().width());
  runner->run_ticks(200);  // warm-up
  drain(*runner, row);
  g_allocations = 0;
  g_counting = true;
  for (int i = 0; i < 10; ++i) {
    ASSERT_TRUE(runner->post(drag));
    runner->run_ticks(100);
    drain(*runner, row);
    cmd::DragMove move;
    move.target_world_m = {0.55, 0.01 * i, 0.73};
    ASSERT_TRUE(runner->post(move));
  }
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0) << "heap allocations in 1000 ticks (commands, step, snapshot, queues)";
  EXPECT_EQ(runner->data_for_tests().tick, 1200);
}

TEST(Runner, CommandsReachTheSession) {
  auto runner = make_runner();
  ASSERT_TRUE(runner->post(cmd::Pause{}));
  runner->run_ticks(10);
  EXPECT_TRUE(runner->data_for_tests().control.paused);
  const auto tick = runner->data_for_tests().tick;
  ASSERT_TRUE(runner->post(cmd::Step{5}));
  runner->run_ticks(20);
  EXPECT_EQ(runner->data_for_tests().tick, tick + 5);
  ASSERT_TRUE(runner->post(cmd::TimeScale{0.25}));
  ASSERT_TRUE(runner->post(cmd::Resume{}));
  runner->run_ticks(400);
  EXPECT_NEAR(static_cast<double>(runner->data_for_tests().tick - tick - 5), 100.0, 1.0);
  ASSERT_TRUE(runner->snapshots().update());
  EXPECT_FALSE(runner->snapshots().front().paused);
  EXPECT_DOUBLE_EQ(runner->snapshots().front().time_scale, 0.25);
}

TEST(Runner, MailboxRefusesWhenFull) {
  auto runner = make_runner();
  const Command c = cmd::DragEnd{};
  std::size_t accepted = 0;
  while (runner->post(c)) ++accepted;
  EXPECT_EQ(accepted, 256u);
  runner->run_ticks(10);  // 64 commands per tick at most
  EXPECT_TRUE(runner->post(c));
}

TEST(Runner, PacedLoopRunsNearOneKilohertz) {
  auto runner = make_runner("hold");
  runner->start();
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  runner->stop();
  const LoopTiming t = runner->timing();
  // What the loop promises, not how fast this host is (bench-rt and the run reports measure that;
  // a busy 2-core host made 113 of 500 ticks late here): it never runs ahead of its 1 ms period,
  // and every tick later than one period is counted as missed.
  EXPECT_GT(t.ticks, 0);
  EXPECT_LE(t.ticks, 600) << "500 ms at 1 kHz";
  EXPECT_GE(t.lateness_max_s, t.lateness_p99_s);
  if (t.lateness_max_s > 1e-3) {
    EXPECT_GE(t.missed_ticks, 1) << "a tick " << t.lateness_max_s * 1e6 << " us late was not counted";
  }
  if (t.missed_ticks == 0) {
    EXPECT_LE(t.lateness_max_s, 1e-3);
  }
  EXPECT_LE(t.max_consecutive_missed, t.missed_ticks);
  std::printf("paced: %lld ticks, %lld missed, lateness p50 %.1f us p99 %.1f us max %.1f us, step %.1f us\n",
              static_cast<long long>(t.ticks), static_cast<long long>(t.missed_ticks), t.lateness_p50_s * 1e6,
              t.lateness_p99_s * 1e6, t.lateness_max_s * 1e6, t.tick_cost_mean_s * 1e6);
}

TEST(Latest, ReaderGetsTheNewestValue) {
  Latest<int> l(0);
  EXPECT_FALSE(l.update());
  l.back() = 1;
  l.publish();
  l.back() = 2;
  l.publish();
  ASSERT_TRUE(l.update());
  EXPECT_EQ(l.front(), 2);
  EXPECT_FALSE(l.update());
}

}  // namespace
}  // namespace graspd::engine
