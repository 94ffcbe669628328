// The simulation driver's joint servos on hands unlike the default: gains bounded on each joint's
// reflected inertia and each group's coupled modes (the default hand's stay the nominal ones); a hand
// with 5-15 g phalanges held still at home for 2 s at 1 ms.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "engine/control/control.hpp"
#include "engine/driver/simulation.hpp"
#include "support/test_support.hpp"

namespace graspd::engine {
namespace {

struct HoldResult {
  bool finite = true;
  double finger_error_max_rad = 0.0;  ///< over the run, every finger dof
  double arm_error_max_rad = 0.0;
  int ticks = 0;
};

/// Commands the home posture (gravity feed-forward from the measured joints) for `duration_s`
/// through the simulation driver.
HoldResult hold_home(const std::shared_ptr<const Model>& model, double duration_s, const Params& params) {
  World world(model, model->object_index(model->default_object), params);
  WorldState ws;
  resize_world_state(*model, ws);
  std::mt19937_64 rng(3);
  const Eigen::VectorXd home = home_joint_positions_rad(*model);
  world.reset(home, model->world_T_object_start);
  SimulationDriver driver(*model, world, ws, rng, params);
  const DriverInfo info = driver_info_for(*model, params.dt_s);
  EXPECT_EQ(driver.init(info, "{}"), DriverResult::Ok);
  EXPECT_EQ(driver.activate(), DriverResult::Ok);
  DriverState st;
  DriverCommand cmd;
  resize_driver_state(info, st);
  resize_driver_command(info, cmd);
  KinematicsData kin;
  resize_kinematics(model->robot, kin);
  HoldResult r;
  const int ticks = static_cast<int>(std::lround(duration_s / params.dt_s));
  for (int i = 0; i < ticks; ++i) {
    driver.read(i * params.dt_s, st);
    forward_kinematics(model->robot, model->world_T_robot_base, st.joint_position_rad, kin);
    cmd.position_rad = home;
    cmd.velocity_rad_s.setZero();
    gravity_torques(*model, kin, Vec3(0, 0, -params.gravity_m_s2), cmd.torque_Nm);
    driver.write(i * params.dt_s, cmd);
    world.step(params.dt_s);
    if (!world.finite()) {
      r.finite = false;
      break;
    }
    world.read(ws);
    for (int d = 0; d < model->robot.dof_count(); ++d) {
      const double e = std::abs(ws.joint_position_rad[d] - home[d]);
      double& slot = model->hand.finger_index_of_dof(d) >= 0 ? r.finger_error_max_rad : r.arm_error_max_rad;
      slot = std::max(slot, e);
    }
    r.ticks = i + 1;
  }
  return r;
}

TEST(SimulationServo, LightHandStaysFiniteAndTheArmHolds) {
  auto model = load_model(test::data_path("config/five_light.json"));
  const HoldResult r = hold_home(model, 2.0, model->defaults);
  EXPECT_TRUE(r.finite);
  EXPECT_EQ(r.ticks, 2000);
  EXPECT_LT(r.arm_error_max_rad, 0.015);
  std::printf("five_light, bounded gains: finger error max %.4g rad, arm error max %.4g rad\n", r.finger_error_max_rad,
              r.arm_error_max_rad);
}

// Issue 15: with each joint's gains bounded on its own reflected inertia the five_light fingers
// deflected 1.28 rad over 2 s (measured 2026-12-22; 1.29 with kp / 4, 1.31 with 100 QuickStep
// iterations, 0.0014 with kd = 0): the explicit damping of a finger's three joints, each at
// kd dt / I = 1, drives the finger's one coupled mode past the explicit step's limit (2), and
// the oscillation saturates at the effort limits. The gains are now bounded on each group's
// coupled modes too (servo_bounds).
TEST(SimulationServo, LightHandFingersHoldStillAtOneMillisecond) {
  auto model = load_model(test::data_path("config/five_light.json"));
  const HoldResult r = hold_home(model, 2.0, model->defaults);
  EXPECT_TRUE(r.finite);
  EXPECT_LT(r.finger_error_max_rad, 0.02);
  std::printf("five_light held 2 s: finger error max %.4g rad\n", r.finger_error_max_rad);
}

// The scales are in (0, 1]; a finger has some below 1 only where its per-joint bounded gains'
// coupled modes exceed the bounds (five_light's and quad3's light fingers).
void expect_group_scales(const Model& model, const ServoBounds& b, bool fingers_scaled) {
  for (const FingerModel& f : model.hand.fingers) {
    double lowest = 1.0;
    for (int d : f.dofs) {
      EXPECT_GT(b.kp_scale[d], 0.0) << f.name;
      EXPECT_GT(b.kd_scale[d], 0.0) << f.name;
      EXPECT_LE(b.kp_scale[d], 1.0) << f.name;
      EXPECT_LE(b.kd_scale[d], 1.0) << f.name;
      lowest = std::min({lowest, b.kp_scale[d], b.kd_scale[d]});
    }
    if (fingers_scaled) EXPECT_LT(lowest, 1.0) << f.name;
    else EXPECT_EQ(lowest, 1.0) << f.name;
  }
}

TEST(SimulationServo, OnlyGroupsPastTheCoupledBoundAreScaled) {
  for (const char* config : {"config/five_light.json", "config/quad3.json"}) {
    auto model = load_model(test::data_path(config));
    ServoBounds b;
    servo_bounds(*model, model->defaults, home_joint_positions_rad(*model), b);
    expect_group_scales(*model, b, true);
  }
  auto pinch2 = load_model(test::data_path("config/pinch2.json"));
  ServoBounds b;
  servo_bounds(*pinch2, pinch2->defaults, home_joint_positions_rad(*pinch2), b);
  expect_group_scales(*pinch2, b, false);
}

// The default hand's and pinch2's finger gains are the nominal ones: their per-joint bounds do not
// bind and neither do their fingers' coupled modes (a bound on each finger's coupling regardless
// of its gains lowered their distal kp 1.6 -> 1.2 N m/rad, and pinch2's lift went 13 -> 9 of 32,
// seeds 1-4). Their arms' stiffness stays nominal, their damping within 70% of it (the arms'
// coupled damping factor is 0.78-0.79, over kServoCoupledDampingDtMax: wrist_pitch 0.6 -> 0.45).
TEST(SimulationServo, DefaultHandAndPinch2KeepTheirNominalFingerGains) {
  for (const std::string& config : {test::default_config(), test::data_path("config/pinch2.json")}) {
    auto model = load_model(config);
    ServoBounds b;
    servo_bounds(*model, model->defaults, home_joint_positions_rad(*model), b);
    ASSERT_EQ(b.inertia.size(), model->robot.dof_count());
    for (int d = 0; d < model->robot.dof_count(); ++d) {
      EXPECT_GT(b.inertia[d], 0.0);
      const JointGains g = servo_gains(*model, model->defaults, d, b.inertia[d], b.kp_scale[d], b.kd_scale[d]);
      const JointGains nominal = servo_gains(*model, model->defaults, d, 0.0);
      const std::string& name = model->robot.joints[model->robot.dof_joints[d]].name;
      EXPECT_EQ(g.kp, nominal.kp) << config << " " << name;
      if (model->hand.finger_index_of_dof(d) >= 0) EXPECT_EQ(g.kd, nominal.kd) << config << " " << name;
      else EXPECT_GE(g.kd, 0.7 * nominal.kd) << config << " " << name;
    }
  }
}

TEST(SimulationServo, LightLinksGetBoundedGains) {
  auto model = load_model(test::data_path("config/five_light.json"));
  ServoBounds b;
  servo_bounds(*model, model->defaults, home_joint_positions_rad(*model), b);
  const double dt = model->defaults.dt_s;
  int bounded = 0;
  for (int d : model->hand.finger_dofs) {
    const JointGains g = servo_gains(*model, model->defaults, d, b.inertia[d], b.kp_scale[d], b.kd_scale[d]);
    EXPECT_LE(std::sqrt(g.kp / b.inertia[d]) * dt, kServoOmegaDtMax * (1 + 1e-12));
    EXPECT_LE(g.kd * dt / b.inertia[d], kServoDampingDtMax * (1 + 1e-12));
    bounded += g.kp < servo_gains(*model, model->defaults, d, 0.0).kp ? 1 : 0;
  }
  EXPECT_GT(bounded, 0) << "the 5 g phalanges' nominal gains exceed the bound";
}

}  // namespace
}  // namespace graspd::engine
