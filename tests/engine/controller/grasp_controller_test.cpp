// The grasp controller on its own: the phase machine and its hooks, the touch debounce, the
// closing schedule, the held motion, the lead limits and the grip-force loop's projection.
#include "engine/controller/grasp_controller.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "engine/grasp/virtual_object.hpp"
#include "engine/model/model.hpp"
#include "support/test_support.hpp"

namespace graspd::engine {
namespace {

std::vector<TactileReading> readings(int pads, bool touching, double force_N = 1.0) {
  std::vector<TactileReading> r(static_cast<std::size_t>(pads));
  for (TactileReading& x : r) {
    x.touching = touching;
    x.force_N = touching ? force_N : 0.0;
  }
  return r;
}

struct Fixture : ::testing::Test {
  std::shared_ptr<const Model> model = load_model(test::default_config());
  Params params = model->defaults;
  GraspControllerData c;
  std::vector<PadChange> changes;
  void SetUp() override {
    resize_grasp_controller(*model, c);
    reset_grasp_controller(params, c);
    changes.resize(static_cast<std::size_t>(model->pad_count()));
  }
  int touch(double t_s, bool touching) {
    int n = 0;
    const auto r = readings(model->pad_count(), touching);
    update_touch_state(params, t_s, r, c, changes, n);
    return n;
  }
};

TEST_F(Fixture, PhasesRunApproachClosingHeldLiftingCarryingWithTheHeldMotionHook) {
  GraspHooks hooks;
  hooks.hold_before_s = 0.3;
  hooks.held_motion.displacement_m = Vec3(0, 0, 0.1);
  hooks.held_motion.duration_s = 1.0;
  const Vec3 object(0.5, 0, 0.1);
  EXPECT_EQ(update_grasp_phase(hooks, 0.1, true, object, c), PhaseTransition::None);
  EXPECT_EQ(update_grasp_phase(hooks, 0.2, false, object, c), PhaseTransition::Closing);
  EXPECT_EQ(c.phase, GraspPhase::Closing);
  touch(0.5, true);
  EXPECT_EQ(update_grasp_phase(hooks, 0.7, false, object, c), PhaseTransition::None) << "touching 0.2 s < 0.3 s";
  touch(0.8, true);
  EXPECT_EQ(update_grasp_phase(hooks, 0.8, false, object, c), PhaseTransition::Held);
  EXPECT_TRUE(in_hand(c));
  EXPECT_FALSE(carried(c));
  EXPECT_EQ(update_grasp_phase(hooks, 0.801, false, object, c), PhaseTransition::MotionStarted);
  EXPECT_DOUBLE_EQ(c.motion_start_s, 0.801);
  EXPECT_TRUE(carried(c));
  EXPECT_EQ(update_grasp_phase(hooks, 1.5, false, object, c), PhaseTransition::None);
  EXPECT_EQ(update_grasp_phase(hooks, 1.802, false, object, c), PhaseTransition::Carrying);
  EXPECT_EQ(c.phase, GraspPhase::Carrying);
}

TEST_F(Fixture, WithoutAHeldMotionTheHandStaysHeldAndADragPathIsCentredBesideTheObject) {
  GraspHooks hooks;
  hooks.drag_path.radius_m = 0.05;
  hooks.drag_path.speed_m_s = 0.1;
  const Vec3 object(0.5, 0.1, 0.1);
  update_grasp_phase(hooks, 0.0, false, object, c);
  touch(0.0, true);
  ASSERT_EQ(update_grasp_phase(hooks, 0.4, false, object, c), PhaseTransition::Held);
  EXPECT_EQ(update_grasp_phase(hooks, 2.0, false, object, c), PhaseTransition::None);
  EXPECT_EQ(c.phase, GraspPhase::Held);
  // The circle passes through the object at the start and turns at speed / radius.
  EXPECT_LT((drag_path_target(hooks.drag_path, c, 0.4) - object).norm(), 1e-12);
  const double quarter_s = 0.5 * M_PI * 0.05 / 0.1;
  EXPECT_LT((drag_path_target(hooks.drag_path, c, 0.4 + quarter_s) - Vec3(0.45, 0.15, 0.1)).norm(), 1e-9);
}

TEST_F(Fixture, AShortReleaseDoesNotRestartTheHoldCountALongOneDoes) {
  params.grip_touch_debounce_s = 0.03;
  touch(1.0, true);
  EXPECT_DOUBLE_EQ(c.touching_since_s, 1.0);
  touch(1.01, false);
  touch(1.03, false);
  touch(1.04, true);
  EXPECT_DOUBLE_EQ(c.touching_since_s, 1.0) << "a 30 ms flicker keeps the count";
  touch(1.05, false);
  touch(1.09, false);
  EXPECT_LT(c.touching_since_s, 0.0) << "40 ms off restarts it";
}

TEST_F(Fixture, TouchChangesAreReportedOncePerPad) {
  int touching = 0;
  auto r = readings(model->pad_count(), false);
  r[1].touching = true;
  EXPECT_EQ(update_touch_state(params, 0.0, r, c, changes, touching), 1);
  EXPECT_EQ(changes[0].pad, 1);
  EXPECT_TRUE(changes[0].touching);
  EXPECT_EQ(touching, 1);
  EXPECT_EQ(update_touch_state(params, 0.001, r, c, changes, touching), 0) << "no change, no report";
}

TEST_F(Fixture, ClosingTargetsFallAtTheClosingSpeedToTheSearchDepthTouchingPadsAimAtTheSurface) {
  const int pads = model->pad_count();
  Eigen::VectorXd distance = Eigen::VectorXd::Constant(pads, 0.002), target(pads);
  auto r = readings(pads, false);
  closing_distance_targets(params, r, distance, c, target);
  EXPECT_DOUBLE_EQ(target[0], params.approach_clearance_m) << "approach: the clearance";
  c.phase = GraspPhase::Closing;
  closing_distance_targets(params, r, distance, c, target);
  EXPECT_NEAR(target[0], params.approach_clearance_m - params.grip_closing_speed_m_s * params.dt_s, 1e-15);
  for (int i = 0; i < 10000; ++i) closing_distance_targets(params, r, distance, c, target);
  EXPECT_DOUBLE_EQ(target[0], -params.grip_search_depth_m);
  r[0].touching = true;
  closing_distance_targets(params, r, distance, c, target);
  EXPECT_EQ(target[0], 0.0) << "closing: a touching pad aims at the surface";
  c.phase = GraspPhase::Held;
  closing_distance_targets(params, r, distance, c, target);
  EXPECT_EQ(target[0], 0.002) << "held: it keeps its distance";
  EXPECT_DOUBLE_EQ(target[1], -params.grip_search_depth_m);
}

TEST(HeldMotion, FollowsMinimumJerkAndItsStepsAddUpToTheDisplacement) {
  HeldMotion lift;
  lift.displacement_m = Vec3(0, 0, 0.1);
  lift.duration_s = 1.0;
  EXPECT_EQ(held_motion_at(lift, 2.0, 2.0).z(), 0.0);
  EXPECT_NEAR(held_motion_at(lift, 2.0, 2.5).z(), 0.05, 1e-12);
  EXPECT_EQ(held_motion_at(lift, 2.0, 9.0).z(), 0.1) << "clamped at the end";
  Vec3 sum = Vec3::Zero();
  for (int i = 0; i < 1000; ++i) sum += held_motion_step(lift, 2.0, 2.0 + i * 0.001, 0.001);
  EXPECT_NEAR(sum.z(), 0.1, 1e-9);
  EXPECT_EQ(sum.x(), 0.0);
}

TEST_F(Fixture, TheCommandLeadsTheMeasuredPalmByTheLimitOfItsPhase) {
  const int n = model->finger_dof_count();
  Pose measured;
  measured.translation_m = Vec3(0.4, 0, 0.3);
  Pose command = measured;
  command.translation_m += Vec3(0.05, 0, 0);
  Eigen::VectorXd theta_measured = Eigen::VectorXd::Zero(n), planned = Eigen::VectorXd::Constant(n, 0.01),
                  command_theta = Eigen::VectorXd::Constant(n, 1.0);
  limit_command_lead(params, false, measured, theta_measured, planned, command, command_theta);
  EXPECT_NEAR((command.translation_m - measured.translation_m).norm(), params.grip_closing_palm_lead_m, 1e-12);
  EXPECT_NEAR(command_theta[0], planned[0] + params.grip_finger_lead_rad, 1e-12) << "fingers clamped around the plan";
  command.translation_m = measured.translation_m + Vec3(0.05, 0, 0);
  limit_command_lead(params, true, measured, theta_measured, planned, command, command_theta);
  EXPECT_NEAR((command.translation_m - measured.translation_m).norm(), params.grip_palm_lead_m, 1e-12);
}

TEST_F(Fixture, InTheHandThePalmHoldsItsPoseAndFollowsALeakyShareOfASteadyDrift) {
  GraspHooks hooks;
  c.phase = GraspPhase::Held;
  params.grip_yield_gain_per_s = 0.0;
  Pose measured;
  measured.translation_m = Vec3(0.4, 0, 0.3);
  Pose command = measured;
  const Vec3 object_at_hold = measured.translation_m + Vec3(0, 0, -0.1);
  in_hand_palm_command(params, hooks, 0.0, object_at_hold, measured, c, command);
  EXPECT_LT((command.translation_m - measured.translation_m).norm(), 1e-15) << "no drift, no motion";
  // The object slips 1 cm in the hand and stays there; with an arm that tracks the command the
  // palm goes 1 / (1 + leak) of the way.
  const Vec3 palm_at_hold = measured.translation_m;
  for (int i = 0; i < 5000; ++i) {
    in_hand_palm_command(params, hooks, i * 0.001, object_at_hold + Vec3(0.01, 0, 0), measured, c, command);
    measured = command;
  }
  EXPECT_NEAR(command.translation_m.x() - palm_at_hold.x(), 0.01 / (1.0 + params.grip_follow_leak), 1e-6);
}

/// The hand at its home posture, for the grip loop's tests.
struct GripFixture : Fixture {
  KinematicsData kin;
  Eigen::VectorXd q;
  void SetUp() override {
    Fixture::SetUp();
    resize_kinematics(model->robot, kin);
    q = Eigen::VectorXd::Zero(model->robot.dof_count());
    for (std::size_t i = 0; i < model->hand.finger_dofs.size(); ++i) q[model->hand.finger_dofs[i]] = model->hand.home_finger_rad[i];
    forward_kinematics(model->robot, model->world_T_robot_base, q, kin);
    c.phase = GraspPhase::Held;
  }
  /// The servo error (q_servo - q) along the last pad's J^T n, over |J^T n|.
  double error_along_last_pad(const Eigen::VectorXd& q_servo) const {
    const int k = model->pad_count() - 1;
    Eigen::MatrixXd J(3, model->finger_dof_count());
    pad_jacobian(*model, kin, k, J, 0);
    const Eigen::VectorXd axis = J.transpose() * pad_normal_world(*model, kin, k);
    double along = 0.0;
    for (int i = 0; i < model->finger_dof_count(); ++i) {
      const int dof = model->hand.finger_dofs[static_cast<std::size_t>(i)];
      along += axis[i] * (q_servo[dof] - q[dof]);
    }
    return along / axis.norm();
  }
  /// One tick of the grip loop from a servo target 0.01 rad past q on every finger joint.
  double tick_error_along(bool touching) {
    const auto r = readings(model->pad_count(), touching, 0.0);
    Eigen::VectorXd q_servo = q, qd = Eigen::VectorXd::Zero(q.size()), ff = Eigen::VectorXd::Zero(q.size());
    for (int dof : model->hand.finger_dofs) q_servo[dof] += 0.01;
    grip_force_control(*model, params, r, kin, q, c, q_servo, qd, ff);
    return error_along_last_pad(q_servo);
  }
};

TEST_F(GripFixture, TheGripLoopPressesTouchingPadsTowardsTheSetPointAndProjectsOutTheServoError) {
  params.grip_force_blend_s = 0.0;  // the hand-over at once
  const auto r = readings(model->pad_count(), true, 0.0);  // touching, feeling no force yet
  Eigen::VectorXd q_servo = q, qd = Eigen::VectorXd::Zero(q.size()), ff = Eigen::VectorXd::Zero(q.size());
  for (std::size_t i = 0; i < model->hand.finger_dofs.size(); ++i) q_servo[model->hand.finger_dofs[i]] += 0.01;
  grip_force_control(*model, params, r, kin, q, c, q_servo, qd, ff);
  EXPECT_GT(c.grip_force_command_N.minCoeff(), 0.0) << "the force ramps in";
  EXPECT_LE(c.grip_force_command_N.maxCoeff(), params.grip_force_N * params.dt_s / params.grip_ramp_s + 1e-12)
      << "at most one ramp step per tick";
  EXPECT_GT(ff.norm(), 0.0) << "J^T n f on the fingers";
  // Along each pad's J^T n the servo error is gone.
  EXPECT_NEAR(error_along_last_pad(q_servo), 0.0, 1e-12) << "the last pad projected";
}

TEST_F(GripFixture, TheForceLoopTakesAPadsDirectionOverTheBlendTimeAndAFlickeringTouchKeepsPressing) {
  params.grip_force_blend_s = 0.02;
  params.grip_touch_debounce_s = 0.03;
  const double untouched = tick_error_along(false);
  ASSERT_GT(std::abs(untouched), 1e-4) << "the test needs a servo error along the pad's direction";
  c.grip_force_command_N.setZero();
  c.force_blend.setZero();
  // The touch flickers on and off from tick to tick: the share of the error the force loop takes
  // grows by dt / blend time each tick (no jump of the servo command), and never falls back.
  double previous = untouched;
  for (int tick = 0; tick < 20; ++tick) {
    const double along = tick_error_along(tick % 2 == 0);
    const double expected = untouched * (1.0 - std::min(1.0, (tick + 1) * params.dt_s / params.grip_force_blend_s));
    EXPECT_NEAR(along, expected, 1e-9 * std::abs(untouched)) << "tick " << tick;
    EXPECT_LE(std::abs(along), std::abs(previous) + 1e-15) << "tick " << tick;
    previous = along;
  }
  EXPECT_NEAR(previous, 0.0, 1e-12) << "after the blend time the force loop has the whole direction";
  EXPECT_GT(c.grip_force_command_N.minCoeff(), 0.0) << "the flickering pads pressed all along";
  // Let go for longer than the debounce: the pad stops pressing, its force falls, and the servo
  // takes the direction back, again over the blend time.
  int pressing_ticks = 0;
  double along = tick_error_along(false);
  for (; std::abs(along) < 1e-12 && pressing_ticks < 1000; ++pressing_ticks) along = tick_error_along(false);
  EXPECT_NEAR((pressing_ticks + 1) * params.dt_s, params.grip_touch_debounce_s, 1.5 * params.dt_s)
      << "a pad presses on for the debounce time after its last touch";
  EXPECT_NEAR(along, untouched * params.dt_s / params.grip_force_blend_s, 1e-9 * std::abs(untouched));
  const double force_N = c.grip_force_command_N.maxCoeff();
  EXPECT_NEAR(tick_error_along(false), 2 * untouched * params.dt_s / params.grip_force_blend_s, 1e-9 * std::abs(untouched));
  EXPECT_LT(c.grip_force_command_N.maxCoeff(), force_N) << "the force ramps out";
}

}  // namespace
}  // namespace graspd::engine
