// The 1 kHz loop allocates nothing after warm-up: count every operator new over 1000 ticks.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "engine/scenario/scenario.hpp"
#include "support/test_support.hpp"

namespace {
std::atomic<long> g_allocations{0};
std::atomic<bool> g_counting{false};
}  // namespace

void* operator new(std::size_t size) {
  if (void* p = std::malloc(size ? size : 1)) return p;  // counted in malloc
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

// Eigen and ODE allocate with malloc, not operator new: count malloc itself (glibc).
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void __libc_free(void*);
void* malloc(std::size_t size) noexcept {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) noexcept {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(count, size);
}
void* realloc(void* p, std::size_t size) noexcept {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, size);
}
void free(void* p) noexcept { __libc_free(p); }
}

namespace graspd::engine {
namespace {

long allocations_over(const Model& model, SessionData& session, int ticks) {
  g_allocations = 0;
  g_counting = true;
  for (int i = 0; i < ticks; ++i) step_session(model, session);
  g_counting = false;
  return g_allocations.load();
}

TEST(Allocation, TheCounterSeesHeapAndEigenAllocations) {
  g_allocations = 0;
  g_counting = true;
  auto* v = new std::vector<int>(100);
  Eigen::MatrixXd a = Eigen::MatrixXd::Random(5, 5);
  Eigen::MatrixXd b = a * a;  // a dynamic temporary
  g_counting = false;
  delete v;
  EXPECT_GE(g_allocations.load(), 4) << b(0, 0);
}

TEST(Allocation, HeadlessTicksAllocateNothingAfterWarmUp) {
  auto model = load_model(test::default_config());
  for (const char* object : {"sphere", "box", "ellipsoid"}) {
    const SessionSetup setup = make_setup(*model, "fig12", model->defaults, model->object_index(object), 1, 6.0);
    auto session = make_session(*model, setup);
    for (int i = 0; i < 100; ++i) step_session(*model, *session);  // warm-up
    EXPECT_EQ(allocations_over(*model, *session, 1000), 0) << object;
    // Through the object jump at 2 s as well.
    for (int i = 0; i < 700; ++i) step_session(*model, *session);
    EXPECT_EQ(allocations_over(*model, *session, 1000), 0) << object << " around the jump";
  }
}

}  // namespace
}  // namespace graspd::engine

namespace graspd::engine {
namespace {

TEST(Allocation, PhysicalTicksAllocateNothingAfterWarmUp) {
  auto model = load_model(test::default_config());
  const SessionSetup setup = make_setup(*model, "lift", model->defaults, model->object_index("sphere"), 1, 6.0, true);
  auto session = make_session(*model, setup);
  for (int i = 0; i < 200; ++i) step_session(*model, *session);  // warm-up
  EXPECT_EQ(allocations_over(*model, *session, 1000), 0) << "approach and closing";
  EXPECT_EQ(allocations_over(*model, *session, 1000), 0) << "holding and lifting";
}

}  // namespace
}  // namespace graspd::engine
