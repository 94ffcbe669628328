// The simulation driver's joint servos on hands unlike the default: gains bounded on each joint's
// reflected inertia and each finger's coupling (the default hand's stay the nominal ones); a hand
// with 5-15 g phalanges held still at home for 2 s at 1 ms.
#include <gtest/gtest.h>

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
// the oscillation saturates at the effort limits. The gains are now bounded on servo_inertias
// (each finger's coupling beyond kServoCouplingMax divided out).
TEST(SimulationServo, LightHandFingersHoldStillAtOneMillisecond) {
  auto model = load_model(test::data_path("config/five_light.json"));
  const HoldResult r = hold_home(model, 2.0, model->defaults);
  EXPECT_TRUE(r.finite);
  EXPECT_LT(r.finger_error_max_rad, 0.02);
}

TEST(SimulationServo, ServoInertiasDivideOutEachFingersCoupling) {
  auto model = load_model(test::data_path("config/five_light.json"));
  const Eigen::VectorXd home = home_joint_positions_rad(*model);
  Eigen::VectorXd reflected, servo;
  reflected_inertias(*model, home, reflected);
  servo_inertias(*model, home, servo);
  ASSERT_EQ(servo.size(), reflected.size());
  for (const FingerModel& f : model->hand.fingers) {
    // One factor per finger: every joint of it divided by the same, between 1 and its joint count.
    const double coupling = reflected[f.dofs.front()] / servo[f.dofs.front()];
    EXPECT_GT(coupling, 1.0) << f.name;
    EXPECT_LE(coupling, static_cast<double>(f.dofs.size()) + 1e-9) << f.name;
    std::printf("%s: servo inertias divided by %.3f\n", f.name.c_str(), coupling);
    for (int d : f.dofs) EXPECT_NEAR(reflected[d] / servo[d], coupling, 1e-9 * coupling) << f.name;
  }
}

TEST(SimulationServo, DefaultHandGainsStayNearTheNominalOnes) {
  auto model = load_model(test::default_config());
  Eigen::VectorXd inertia;
  servo_inertias(*model, home_joint_positions_rad(*model), inertia);  // as the simulation driver bounds them
  ASSERT_EQ(inertia.size(), model->robot.dof_count());
  // The coupled bound lowers three of the default hand's gains a little (measured 2026-12-22:
  // the distal flexions' kp 1.6 -> 1.2 N m/rad, wrist_pitch's kd 0.6 -> 0.45 N m s/rad); the
  // rest stay nominal, and none falls below 70% of it.
  int bounded = 0;
  for (int d = 0; d < model->robot.dof_count(); ++d) {
    EXPECT_GT(inertia[d], 0.0);
    const JointGains g = servo_gains(*model, model->defaults, d, inertia[d], inertia[d]);
    const JointGains nominal = servo_gains(*model, model->defaults, d, 0.0);
    const std::string& name = model->robot.joints[model->robot.dof_joints[d]].name;
    EXPECT_GE(g.kp, 0.7 * nominal.kp) << name;
    EXPECT_GE(g.kd, 0.7 * nominal.kd) << name;
    bounded += g.kp < nominal.kp || g.kd < nominal.kd ? 1 : 0;
  }
  EXPECT_LE(bounded, 4);
}

TEST(SimulationServo, LightLinksGetBoundedGains) {
  auto model = load_model(test::data_path("config/five_light.json"));
  Eigen::VectorXd inertia;
  servo_inertias(*model, home_joint_positions_rad(*model), inertia);
  const Eigen::VectorXd& damping = inertia;
  const double dt = model->defaults.dt_s;
  int bounded = 0;
  for (int d : model->hand.finger_dofs) {
    const JointGains g = servo_gains(*model, model->defaults, d, inertia[d], damping[d]);
    EXPECT_LE(std::sqrt(g.kp / inertia[d]) * dt, kServoOmegaDtMax * (1 + 1e-12));
    EXPECT_LE(g.kd * dt / damping[d], kServoDampingDtMax * (1 + 1e-12));
    bounded += g.kp < servo_gains(*model, model->defaults, d, 0.0).kp ? 1 : 0;
  }
  EXPECT_GT(bounded, 0) << "the 5 g phalanges' nominal gains exceed the bound";
}

}  // namespace
}  // namespace graspd::engine
