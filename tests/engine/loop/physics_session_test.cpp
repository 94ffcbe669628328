// Physical sessions: the ODE world, the sensors and the estimator in the loop.
#include <gtest/gtest.h>

#include "engine/scenario/scenario.hpp"
#include "support/test_support.hpp"

namespace graspd::engine {
namespace {

int count(const SessionData& d, EventType type) {
  int n = 0;
  for (const Event& e : d.events) n += e.type == type ? 1 : 0;
  return n;
}

// The physical pipeline runs through approach, touch and grasp to the lift. (Whether the object
// then stays in the hand is not yet reliable: the in-hand forces overshoot; issue 3 is open.)
TEST(PhysicsSession, ApproachesTouchesAndStartsTheLift) {
  auto model = load_model(test::default_config());
  const SessionSetup setup = make_setup(*model, "lift", model->defaults, model->object_index("sphere"), 1, 3.0, true);
  auto d = make_session(*model, setup);
  run_to_end(*model, *d);
  EXPECT_GT(count(*d, EventType::ApproachMerged), 0);
  EXPECT_GT(count(*d, EventType::Touch), 0);
  EXPECT_EQ(count(*d, EventType::LiftStarted), 1);
  EXPECT_GT(d->vision_frames, 1000) << "the 1 kHz camera feeds the estimate";
  EXPECT_TRUE(d->world_T_object_true.all_finite());
}

TEST(PhysicsSession, ABlownUpSolverResetsWithAnEvent) {
  auto model = load_model(test::default_config());
  SessionSetup setup = make_setup(*model, "lift", model->defaults, model->object_index("sphere"), 1, 1.0, true);
  setup.script.insert(setup.script.begin(), {0.2, EventType::PushApplied, Vec3(1e9, 0, 0)});  // far beyond anything physical
  auto d = make_session(*model, setup);
  run_to_end(*model, *d);
  EXPECT_GE(count(*d, EventType::NumericalFault), 1);
  EXPECT_GE(count(*d, EventType::Reset), 1);
  // The session went on after the reset, with finite state.
  EXPECT_NEAR(d->t_s, 1.0, 1e-9);
  EXPECT_TRUE(d->world_T_object_true.all_finite());
  EXPECT_TRUE(d->hand.world_T_palm.all_finite());
}

TEST(PhysicsSession, SameSeedSameRecording) {
  auto model = load_model(test::default_config());
  const SessionSetup setup = make_setup(*model, "lift", model->defaults, model->object_index("box"), 7, 0.8, true);
  std::string csv[2];
  for (auto& c : csv) {
    auto d = make_session(*model, setup);
    run_to_end(*model, *d);
    std::ostringstream out;
    d->recording.write_csv(out);
    c = out.str();
  }
  EXPECT_EQ(csv[0], csv[1]);
}

}  // namespace
}  // namespace graspd::engine
