#include "engine/driver/simulation.hpp"

#include <gtest/gtest.h>

#include "support/test_support.hpp"

namespace graspd::engine {
namespace {

TEST(SimulationDriver, ReadsTheWorldThroughTheSensorsAndServosTheTargets) {
  auto model = load_model(test::default_config());
  Params params = model->defaults;
  World world(model, model->object_index(model->default_object), params);
  WorldState ws;
  resize_world_state(*model, ws);
  std::mt19937_64 rng(7);
  const Eigen::VectorXd home = home_joint_positions_rad(*model);
  world.reset(home, model->world_T_object_start);

  SimulationDriver driver(*model, world, ws, rng, params);
  const DriverInfo info = driver_info_for(*model, params.dt_s);
  ASSERT_EQ(static_cast<int>(info.joint_names.size()), model->robot.dof_count());
  ASSERT_EQ(driver.init(info, "{}"), DriverResult::Ok);
  EXPECT_TRUE(driver.simulated());
  DriverState st;
  DriverCommand cmd;
  resize_driver_state(info, st);
  resize_driver_command(info, cmd);
  ASSERT_EQ(driver.configure(), DriverResult::Ok);
  ASSERT_EQ(driver.read(0.0, st), DriverResult::Ok);
  EXPECT_EQ(st.sequence, 1u);
  EXPECT_LT((st.joint_position_rad - home).cwiseAbs().maxCoeff(), 1e-3);  // encoder noise only
  EXPECT_EQ(st.pads.size(), static_cast<std::size_t>(model->pad_count()));

  // A position target 0.1 rad away on the first arm joint pulls it there (the servo in write).
  const int dof = model->hand.arm_dofs[0];
  cmd.position_rad = home;
  cmd.position_rad[dof] += 0.1;
  ASSERT_EQ(driver.activate(), DriverResult::Ok);
  for (int i = 0; i < 1000; ++i) {
    ASSERT_EQ(driver.write(i * 1e-3, cmd), DriverResult::Ok);
    world.step(params.dt_s);
    ASSERT_EQ(driver.read((i + 1) * 1e-3, st), DriverResult::Ok);
  }
  EXPECT_NEAR(st.joint_position_rad[dof], home[dof] + 0.1, 0.02);
  EXPECT_GT(std::abs(driver.applied_torque_Nm()[dof]), 0.0);
  EXPECT_EQ(driver.statistics().commands_sent, 1000);

  // Torque mode on that joint: the torque as given (within the effort limit).
  std::fill(cmd.mode.begin(), cmd.mode.end(), CommandMode::Torque);
  cmd.torque_Nm.setZero();
  cmd.torque_Nm[dof] = 3.0;
  ASSERT_EQ(driver.write(1.0, cmd), DriverResult::Ok);
  EXPECT_DOUBLE_EQ(driver.applied_torque_Nm()[dof], 3.0);
}

TEST(SimulationDriver, InitRejectsADifferentRobot) {
  auto model = load_model(test::default_config());
  Params params = model->defaults;
  World world(model, 0, params);
  WorldState ws;
  resize_world_state(*model, ws);
  std::mt19937_64 rng(1);
  SimulationDriver driver(*model, world, ws, rng, params);
  DriverInfo info = driver_info_for(*model, params.dt_s);
  info.joint_names.pop_back();
  EXPECT_EQ(driver.init(info, "{}"), DriverResult::Error);
  EXPECT_NE(driver.last_error().find("joints"), std::string::npos);
}

}  // namespace
}  // namespace graspd::engine
