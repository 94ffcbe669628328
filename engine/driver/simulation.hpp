// The built-in simulation driver: the ODE world behind the same Driver interface as a robot.
// read() steps nothing: it reads the world (as the last step left it) through the encoder and
// tactile models; write() runs the joint servos a robot controller would (PD on the position
// and velocity targets plus the torque feed-forward, clamped to the URDF efforts) and sets the
// world's joint torques. The loop steps the world itself (only a simulation has a step).
#pragma once

#include <random>

#include "engine/control/control.hpp"
#include "engine/driver/driver.hpp"
#include "engine/model/model.hpp"
#include "engine/world/world.hpp"

namespace graspd::engine {

/// The DriverInfo of a model's robot: its dofs and pads.
DriverInfo driver_info_for(const Model& model, double period_s);

class SimulationDriver final : public Driver {
 public:
  /// Borrows the world, its state buffer, the session's random source and parameters (all
  /// outlive the driver). `world_state` is where read() puts the whole simulated state (the
  /// truth the session logs); the DriverState gets what sensors would tell.
  SimulationDriver(const Model& model, World& world, WorldState& world_state, std::mt19937_64& rng, const Params& params);

  DriverResult init(const DriverInfo& info, const std::string& config_json) override;
  DriverResult configure() override;
  DriverResult activate() override;
  DriverResult deactivate() override;
  DriverResult cleanup() override;
  DriverResult on_error() override;
  DriverResult read(double now_s, DriverState& state) override;
  DriverResult write(double now_s, const DriverCommand& command) override;
  std::string last_error() const override { return error_; }
  bool simulated() const override { return true; }
  DriverStatistics statistics() const override { return stats_; }

  /// The torques the last write() set (N m or N), after the servo and clamping.
  const Eigen::VectorXd& applied_torque_Nm() const { return torque_Nm_; }

 private:
  const Model& model_;
  World& world_;
  WorldState& world_state_;
  std::mt19937_64& rng_;
  const Params& params_;
  Eigen::VectorXd measured_q_rad_, torque_Nm_, target_q_rad_;
  ServoBounds servo_bounds_;  ///< at the home posture (servo_bounds): bounds the servo gains
  bool active_ = false;
  std::uint64_t sequence_ = 0;
  DriverStatistics stats_;
  std::string error_;
};

}  // namespace graspd::engine
