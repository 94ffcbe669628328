// The session's commands that reach the physical world: a live world parameter and a move.
#include "engine/loop/session.hpp"

#include <gtest/gtest.h>

#include "engine/loop/commands.hpp"
#include "engine/scenario/scenario.hpp"
#include "support/test_support.hpp"

namespace graspd::engine {
namespace {

std::unique_ptr<SessionData> physical_hold(const Model& model) {
  // The lift scenario's world, with the hand parked: the approach takes its time.
  return make_session(model, make_setup(model, "lift", model.defaults, model.object_index("box"), 1, 1.0, true));
}

TEST(Session, MoveObjectMovesAPhysicalObjectAndItStaysMoved) {
  auto model = load_model(test::default_config());
  auto d = physical_hold(*model);
  for (int i = 0; i < 10; ++i) step_session(*model, *d);
  Pose moved = d->world_T_object_true;
  moved.translation_m += Vec3(0.0, 0.06, 0.0);
  move_object(*model, *d, moved);
  for (int i = 0; i < 50; ++i) step_session(*model, *d);
  EXPECT_LT((d->world_T_object_true.translation_m - moved.translation_m).norm(), 2e-3)
      << "the ODE body moved too (before, the world's pose overwrote the move the next tick)";
}

TEST(Session, ALiveWorldParameterReachesTheSimulation) {
  auto model = load_model(test::default_config());
  for (const double gravity : {9.81, 0.0}) {
    auto d = physical_hold(*model);
    step_session(*model, *d);
    Pose lifted = d->world_T_object_true;
    lifted.translation_m.z() += 0.10;
    move_object(*model, *d, lifted);
    set_param(d->params, "world.gravity_m_s2", gravity);
    apply_live_params(*model, *d);
    for (int i = 0; i < 200; ++i) step_session(*model, *d);
    const double fell_m = lifted.translation_m.z() - d->world_T_object_true.translation_m.z();
    if (gravity > 0) EXPECT_GT(fell_m, 0.05) << "with gravity the box falls back to the table";
    else EXPECT_LT(fell_m, 1e-3) << "gravity 0 reached ODE at once: the box floats";
  }
}

}  // namespace
}  // namespace graspd::engine
