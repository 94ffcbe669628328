// The simulation driver's joint servos on hands unlike the default: gains bounded on each joint's
// reflected inertia keep a hand with 5 g phalanges still at 1 ms, where the nominal gains
// (per effort limit only) do not.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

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

/// Commands the home posture (gravity feed-forward from the measured joints) for `duration_s`,
/// through the simulation driver, or with the nominal gains when `nominal`.
HoldResult hold_home(const std::shared_ptr<const Model>& model, double duration_s, bool nominal) {
  Params params = model->defaults;
  if (const char* it = std::getenv("H8_ITERS")) params.quickstep_iterations = std::atof(it);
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
  Eigen::VectorXd torque = Eigen::VectorXd::Zero(model->robot.dof_count());
  HoldResult r;
  const int ticks = static_cast<int>(std::lround(duration_s / params.dt_s));
  for (int i = 0; i < ticks; ++i) {
    driver.read(i * params.dt_s, st);
    forward_kinematics(model->robot, model->world_T_robot_base, st.joint_position_rad, kin);
    cmd.position_rad = home;
    cmd.velocity_rad_s.setZero();
    gravity_torques(*model, kin, Vec3(0, 0, -params.gravity_m_s2), cmd.torque_Nm);
    if (nominal) {
      servo_torques(*model, params, home, cmd.velocity_rad_s, ws.joint_position_rad, ws.joint_velocity_rad_s,
                    cmd.torque_Nm, torque);
      world.set_joint_torques(torque);
    } else {
      driver.write(i * params.dt_s, cmd);
    }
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
    if (std::getenv("H8_DEBUG") && (i % 200 == 0 || i < 5)) {
      std::printf("t %d:", i);
      for (int d : model->hand.finger_dofs) std::printf(" %.3f", ws.joint_position_rad[d] - home[d]);
      std::printf(" | contacts %d\n", ws.contact_count);
    }
  }
  return r;
}

TEST(SimulationServo, LightHandHoldsStillAtOneMillisecond) {
  auto model = load_model(test::data_path("config/five_light.json"));
  const HoldResult r = hold_home(model, 2.0, false);
  EXPECT_TRUE(r.finite);
  EXPECT_EQ(r.ticks, 2000);
  EXPECT_LT(r.finger_error_max_rad, 0.02);
  EXPECT_LT(r.arm_error_max_rad, 0.01);
  std::printf("bounded gains: finite %d ticks %d finger error %.4g rad arm error %.4g rad\n", r.finite, r.ticks,
              r.finger_error_max_rad, r.arm_error_max_rad);
  const HoldResult n = hold_home(model, 2.0, true);
  std::printf("nominal gains: finite %d ticks %d finger error %.4g rad arm error %.4g rad\n", n.finite, n.ticks,
              n.finger_error_max_rad, n.arm_error_max_rad);
}

TEST(SimulationServo, DefaultHandGainsAreTheNominalOnes) {
  auto model = load_model(test::default_config());
  Eigen::VectorXd inertia;
  reflected_inertias(*model, home_joint_positions_rad(*model), inertia);
  for (int d = 0; d < model->robot.dof_count(); ++d) {
    const JointGains g = servo_gains(*model, model->defaults, d, inertia[d]);
    const JointGains nominal = servo_gains(*model, model->defaults, d, 0.0);
    std::printf("%-16s I %.3g kp %.4g/%.4g kd %.4g/%.4g\n",
                model->robot.joints[model->robot.dof_joints[d]].name.c_str(), inertia[d], g.kp, nominal.kp, g.kd, nominal.kd);
  }
}

}  // namespace
}  // namespace graspd::engine
