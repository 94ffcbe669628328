#include "engine/driver/simulation.hpp"

#include "engine/control/control.hpp"
#include "engine/sensors/encoders.hpp"
#include "engine/sensors/tactile.hpp"

namespace graspd::engine {

DriverInfo driver_info_for(const Model& model, double period_s) {
  DriverInfo info;
  for (int dof = 0; dof < model.robot.dof_count(); ++dof)
    info.joint_names.push_back(model.robot.joints[static_cast<std::size_t>(model.robot.dof_joints[static_cast<std::size_t>(dof)])].name);
  for (const PadModel& pad : model.hand.pads) info.pad_names.push_back(pad.name);
  info.period_s = period_s;
  return info;
}

SimulationDriver::SimulationDriver(const Model& model, World& world, WorldState& world_state, std::mt19937_64& rng,
                                   const Params& params)
    : model_(model), world_(world), world_state_(world_state), rng_(rng), params_(params) {}

DriverResult SimulationDriver::init(const DriverInfo& info, const std::string&) {
  if (static_cast<int>(info.joint_names.size()) != model_.robot.dof_count() ||
      static_cast<int>(info.pad_names.size()) != model_.pad_count()) {
    error_ = "the simulation drives " + std::to_string(model_.robot.dof_count()) + " joints and " +
             std::to_string(model_.pad_count()) + " pads";
    return DriverResult::Error;
  }
  const auto n = model_.robot.dof_count();
  measured_q_rad_.setZero(n);
  torque_Nm_.setZero(n);
  target_q_rad_.setZero(n);
  servo_bounds(model_, params_, home_joint_positions_rad(model_), servo_bounds_);
  return DriverResult::Ok;
}
DriverResult SimulationDriver::configure() { return DriverResult::Ok; }
DriverResult SimulationDriver::activate() {
  active_ = true;
  return DriverResult::Ok;
}
DriverResult SimulationDriver::deactivate() {
  active_ = false;
  return DriverResult::Ok;
}
DriverResult SimulationDriver::cleanup() { return deactivate(); }
DriverResult SimulationDriver::on_error() { return DriverResult::Ok; }

DriverResult SimulationDriver::read(double now_s, DriverState& s) {
  world_.read(world_state_);
  sense_encoders(params_, rng_, world_state_.joint_position_rad, s.joint_position_rad);
  sense_tactile(params_, rng_, world_state_.pads, s.pads);
  s.joint_velocity_rad_s = world_state_.joint_velocity_rad_s;
  s.joint_torque_Nm = world_state_.joint_torque_Nm;
  measured_q_rad_ = s.joint_position_rad;
  s.sequence = ++sequence_;
  s.stamp_s = now_s;
  s.received_s = now_s;
  s.vision_valid = false;  // the session's camera model runs on the world's truth
  ++stats_.states_received;
  return DriverResult::Ok;
}

DriverResult SimulationDriver::write(double, const DriverCommand& c) {
  ++stats_.commands_sent;
  // PD + feed-forward for position/velocity joints (a velocity joint has no position error);
  // torque joints take their torque.
  target_q_rad_ = c.position_rad;
  for (std::size_t i = 0; i < c.mode.size(); ++i)
    if (c.mode[i] == CommandMode::Velocity) target_q_rad_[static_cast<Eigen::Index>(i)] = measured_q_rad_[static_cast<Eigen::Index>(i)];
  servo_torques(model_, params_, servo_bounds_, target_q_rad_, c.velocity_rad_s, measured_q_rad_, world_state_.joint_velocity_rad_s,
                c.torque_Nm, torque_Nm_);
  for (std::size_t i = 0; i < c.mode.size(); ++i) {
    const auto dof = static_cast<Eigen::Index>(i);
    if (c.mode[i] == CommandMode::Torque) torque_Nm_[dof] = c.torque_Nm[dof];
  }
  world_.set_joint_torques(torque_Nm_);
  return DriverResult::Ok;
}

}  // namespace graspd::engine
