// The 1 kHz loop allocates nothing after warm-up: count operator new and malloc over 1000 ticks.
#include <gtest/gtest.h>

#include <vector>

#include "engine/scenario/scenario.hpp"
#include "support/allocation_counter.hpp"
#include "support/test_support.hpp"

namespace graspd::engine {
namespace {

long allocations_over(const Model& model, SessionData& session, int ticks) {
  const test::Counts c = test::count_allocations([&] {
    for (int i = 0; i < ticks; ++i) step_session(model, session);
  });
  return c.news + c.mallocs;
}

TEST(Allocation, TheCounterSeesHeapAndEigenAllocations) {
  Eigen::MatrixXd a = Eigen::MatrixXd::Random(5, 5), b;
  const test::Counts c = test::count_allocations([&] {
    auto* v = new std::vector<int>(100);
    b = a * a;  // a dynamic temporary
    delete v;
  });
  EXPECT_GE(c.news + c.mallocs, 4) << b(0, 0);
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
  EXPECT_EQ(allocations_over(*model, *session, 2000), 0) << "carrying, through the push at 3.5 s";
  EXPECT_EQ(session->grasp.phase, GraspPhase::Carrying) << "the window covered the whole lift";
}

}  // namespace
}  // namespace graspd::engine
