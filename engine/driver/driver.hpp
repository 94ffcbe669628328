// The hardware driver interface: what the 1 kHz loop reads from a robot and writes to it, with
// the life cycle of ros2_control's hardware components (init with the configuration, configure:
// communication up and state readable, activate: commands live, read/write every tick,
// deactivate, cleanup, and an error path). The ODE world is one implementation (simulation.hpp);
// plugins (shared libraries, plugin.hpp) are others. Every buffer is sized at init by
// resize_driver_state / resize_driver_command, so read and write allocate nothing afterwards.
//
// Plugins are C++ classes built against this header with the same compiler and standard
// library; kDriverInterfaceVersion changes with any change of these types or of Driver's
// virtual functions, and the loader refuses a plugin built for another version.
#pragma once

#include <Eigen/Core>
#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "engine/sensors/tactile.hpp"
#include "engine/sensors/vision.hpp"

namespace graspd::engine {

inline constexpr std::uint32_t kDriverInterfaceVersion = 2;

/// What a driver is told at init: the robot it drives (dof order = RobotModel::dof_joints).
struct DriverInfo {
  std::vector<std::string> joint_names;  ///< one per dof
  std::vector<std::string> pad_names;    ///< one per tactile pad (HandModel::pads order)
  double period_s = 0.001;               ///< the loop period
};

/// What a joint's target means to the robot. In Position and Velocity mode `torque_Nm` is a
/// feed-forward (gravity compensation) the controller may add.
enum class CommandMode : std::uint8_t { Position = 0, Velocity = 1, Torque = 2 };
inline const char* command_mode_name(CommandMode mode) {
  switch (mode) {
    case CommandMode::Position: return "position";
    case CommandMode::Velocity: return "velocity";
    case CommandMode::Torque: return "torque";
  }
  return "unknown";
}

/// The measured state, filled by Driver::read.
struct DriverState {
  std::uint64_t sequence = 0;  ///< increases with every new measurement (0: none yet)
  double stamp_s = 0.0;        ///< when it was measured, robot clock (s)
  double received_s = -1.0;    ///< when it reached the host, host steady clock (s); -1: no measurement yet
  Eigen::VectorXd joint_position_rad;    ///< every dof (m for prismatic joints)
  Eigen::VectorXd joint_velocity_rad_s;
  Eigen::VectorXd joint_torque_Nm;       ///< measured (or applied) joint torque
  std::vector<TactileReading> pads;      ///< one per pad
  bool vision_valid = false;             ///< `vision` holds a measurement that arrived with this state
  VisionMeasurement vision;
};

/// Joint targets, written by Driver::write.
struct DriverCommand {
  std::uint64_t sequence = 0;  ///< increases with every write
  double stamp_s = 0.0;        ///< host steady clock when written (s)
  std::vector<CommandMode> mode;         ///< one per dof
  Eigen::VectorXd position_rad;
  Eigen::VectorXd velocity_rad_s;
  Eigen::VectorXd torque_Nm;
};

inline void resize_driver_state(const DriverInfo& info, DriverState& state) {
  const auto n = static_cast<Eigen::Index>(info.joint_names.size());
  state.joint_position_rad.setZero(n);
  state.joint_velocity_rad_s.setZero(n);
  state.joint_torque_Nm.setZero(n);
  state.pads.assign(info.pad_names.size(), TactileReading{});
}
inline void resize_driver_command(const DriverInfo& info, DriverCommand& command) {
  const auto n = static_cast<Eigen::Index>(info.joint_names.size());
  command.mode.assign(info.joint_names.size(), CommandMode::Position);
  command.position_rad.setZero(n);
  command.velocity_rad_s.setZero(n);
  command.torque_Nm.setZero(n);
}

enum class DriverResult : std::uint8_t { Ok = 0, Error = 1 };

/// Counters and round-trip figures a driver keeps (all zero when it has none).
struct DriverStatistics {
  std::int64_t commands_sent = 0;
  std::int64_t states_received = 0;
  std::int64_t states_lost = 0;        ///< sequence numbers that never arrived
  std::int64_t states_out_of_order = 0;  ///< arrived after a newer one (dropped)
  std::int64_t malformed = 0;          ///< packets that failed the checks (dropped)
  std::int64_t rtt_samples = 0;
  double rtt_p50_s = 0.0, rtt_p99_s = 0.0, rtt_max_s = 0.0;  ///< command sent -> echoing state arrived
  double command_to_read_p50_s = 0.0, command_to_read_p99_s = 0.0;  ///< command sent -> its echo read by the loop
};

/// A robot. Called from one thread at a time: the life-cycle functions from the session's
/// owner, read and write from the loop thread. read and write never block and never allocate.
/// A failing call returns Error and leaves a message for last_error().
class Driver {
 public:
  virtual ~Driver() = default;
  /// `config_json` is the driver's configuration (the --driver-config file), "{}" if none.
  virtual DriverResult init(const DriverInfo& info, const std::string& config_json) = 0;
  virtual DriverResult configure() = 0;   ///< communication up; read() works from now on
  virtual DriverResult activate() = 0;    ///< commands are live from the next write()
  virtual DriverResult deactivate() = 0;  ///< the robot holds; writes are ignored
  virtual DriverResult cleanup() = 0;     ///< communication down (back to after init)
  /// The error path: called after a failure or a safety trip; the driver makes the robot safe
  /// (brakes, hold) as far as it can. Returns Ok when it could.
  virtual DriverResult on_error() = 0;
  /// The latest measurement into `state` (unchanged `sequence` when nothing new arrived).
  /// `now_s`: host steady clock. Error: the link is broken (not: no new packet).
  virtual DriverResult read(double now_s, DriverState& state) = 0;
  virtual DriverResult write(double now_s, const DriverCommand& command) = 0;
  /// The message of the last failure ("" when none).
  virtual std::string last_error() const = 0;
  /// True for the built-in simulation (the loop may pause, step and scale its time).
  virtual bool simulated() const { return false; }
  virtual DriverStatistics statistics() const { return {}; }
};

/// Host steady clock in seconds (the clock of DriverState::received_s and DriverCommand::stamp_s).
inline double driver_clock_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace graspd::engine
