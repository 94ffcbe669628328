// The reset after a numerical fault starts the session cleanly at the fault's time: the approach's
// clock restarts there and the safety watchdog does not trip on the reset's stamps; chatter does
// not crowd out the events that matter; a lost object is an event and no success.
#include <gtest/gtest.h>

#include "engine/loop/session.hpp"
#include "engine/scenario/scenario.hpp"
#include "support/test_support.hpp"

namespace graspd::engine {
namespace {

int count_events(const SessionData& d, EventType type, double after_s = -1.0) {
  int n = 0;
  for (const Event& e : d.events) n += e.type == type && e.t_s > after_s ? 1 : 0;
  return n;
}

TEST(FaultReset, ApproachClockRestartsAndTheWatchdogStaysQuiet) {
  auto model = load_model(test::default_config());
  auto d = make_session(*model, make_setup(*model, "lift", model->defaults, model->object_index("sphere"), 1, 3.0, true));
  for (int i = 0; i < 1000; ++i) step_session(*model, *d);
  // An impulse no grasp survives: the object leaves at 20 km/s and the world is not finite.
  Disturbance kick;
  kick.impulse = true;
  kick.vector = Vec3(0, 0, 2000.0);
  kick.point_world_m = d->world_T_object_true.translation_m;
  d->disturbances[d->disturbance_count++] = kick;
  const double fault_t = d->t_s;
  for (int i = 0; i < 5 && count_events(*d, EventType::NumericalFault) == 0; ++i) step_session(*model, *d);
  ASSERT_EQ(count_events(*d, EventType::NumericalFault), 1);
  EXPECT_NEAR(d->virtual_object.start_time_s, fault_t, 0.01) << "the approach restarts at the reset";
  EXPECT_NEAR(d->t_s, fault_t, 0.01);  // time goes on
  for (int i = 0; i < 500; ++i) step_session(*model, *d);
  EXPECT_EQ(count_events(*d, EventType::WatchdogTrip), 0);
  EXPECT_EQ(d->safety.state, SafetyState::Active);
  EXPECT_EQ(count_events(*d, EventType::NumericalFault), 1);
}

TEST(FaultReset, ChatterLeavesRoomForScriptedEvents) {
  auto model = load_model(test::default_config());
  auto d = make_session(*model, make_setup(*model, "lift", model->defaults, model->object_index("sphere"), 1, 0.1, true));
  // Chatter fills what it may use and is then dropped, short of the buffer's capacity.
  for (std::size_t i = 0; i < d->events.capacity() && d->events_dropped == 0; ++i) log_event(*d, EventType::Touch);
  ASSERT_GT(d->events_dropped, 0u);
  EXPECT_LT(d->events.size(), d->events.capacity());
  const std::size_t before = d->events.size();
  log_event(*d, EventType::Release);
  EXPECT_EQ(d->events.size(), before);
  EXPECT_GT(d->events_dropped, 0u);
  log_event(*d, EventType::PushApplied);
  EXPECT_EQ(d->events.size(), before + 1) << "a push is not dropped for chatter";
}

TEST(FaultReset, AnObjectKnockedOffTheTableIsLostAndNoSuccess) {
  auto model = load_model(test::default_config());
  auto d = make_session(*model, make_setup(*model, "lift", model->defaults, model->object_index("sphere"), 1, 2.0, true));
  step_session(*model, *d);
  Pose off = d->world_T_object_true;
  off.translation_m.x() = model->table.centre_xy_m.x() + model->table.half_extents_m.x() + 0.2;  // beyond the edge
  move_object(*model, *d, off);
  run_to_end(*model, *d);
  EXPECT_EQ(count_events(*d, EventType::ObjectLost), 1);
  EXPECT_TRUE(d->object_lost);
  EXPECT_GT(d->world_T_object_true.translation_m.z(), model->floor_height_m - 1e-3) << "the floor caught it";
  const nlohmann::json s = run_summary(*model, *d);
  EXPECT_TRUE(s["object_lost"].get<bool>());
  EXPECT_FALSE(s["success"].get<bool>());
}

}  // namespace
}  // namespace graspd::engine
