// A grasp session: the per-session Data (all state, scratch, timers, events, recording) and the
// fixed stage pipeline of one tick. The Model is shared and never changes.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "engine/controller/grasp_controller.hpp"
#include "engine/grasp/feasibility.hpp"
#include "engine/grasp/planner.hpp"
#include "engine/grasp/virtual_object.hpp"
#include "engine/loop/recording.hpp"
#include "engine/safety/safety.hpp"
#include "engine/sensors/sensors.hpp"

namespace graspd::engine {

enum class EventType {
  ApproachStarted,  ///< the virtual object starts from the hand
  ApproachMerged,   ///< the virtual object has merged into the real one
  ObjectJump,       ///< the real object moved by values[0..2] (m)
  BeliefShift,      ///< a new estimate shifted the believed pose by values[0..2] (m)
  NumericalFault,   ///< a non-finite or exploding value; the session was reset; values[0]: what went
                    ///< non-finite (bits: 1 the world, 2 the hand's command, 4 eps_grasp, 8 eps_contact, 16 the object)
  Reset,
  DragStarted,      ///< values: target (m)
  DragEnded,        ///< values: last applied force (N)
  Impulse,          ///< values: impulse (N s) and the point (m) where it acted
  ForceStarted,     ///< values: force (N) and point (m)
  ObjectMoved,      ///< kinematic move; values: new position (m)
  ParamsChanged,
  Paused,
  Resumed,
  LimitHit,         ///< a safety limit started to clamp a command; values: dof, requested value, limit, LimitKind
  Touch,            ///< a pad started touching; values[0]: pad index
  Release,          ///< a pad stopped touching; values[0]: pad index
  LiftStarted,
  PushApplied,      ///< scenario push; values: impulse (N s)
  SafetyState,      ///< the safety layer changed state; values: SafetyState, SafetyFault (codes)
  WatchdogTrip,     ///< values: SafetyFault code, bad cycles in a row, age of the latest state (s)
  EStop,            ///< the emergency stop; the robot holds, the safety layer is in FAULT
  ObjectLost,       ///< the object is off the table and out of the hand; values[0]: ObjectLoss code
  GraspRefused,     ///< the hand cannot grasp this object (SessionData::feasibility says why); values: object width,
                    ///< hand span max, span min, object height (m), weight, hold capacity (N)
};
const char* event_name(EventType type);

struct Event {
  double t_s = 0.0;
  EventType type = EventType::Reset;
  std::array<double, 6> values{};  ///< displacement (m) or wrench (N, N m), by type
};

/// A change the scenario makes at a given time.
struct ScriptedAction {
  double t_s = 0.0;
  EventType type = EventType::ObjectJump;  ///< ObjectJump or BeliefShift
  Vec3 vector_m = Vec3::Zero();
};

struct SessionSetup;
/// Builds a setup (the scenario part's make_setup): how a Reset to another scenario or with new
/// parameters remakes the setup without the loop depending on the scenario part.
using SetupFactory = SessionSetup (*)(const Model& model, const std::string& scenario, const Params& params, int object,
                                      std::uint64_t seed, double duration_s, bool physics);

/// How a session starts; built by a scenario.
struct SessionSetup {
  SetupFactory remake = nullptr;  ///< the factory that made this setup (set by make_setup)
  std::string scenario;
  Params params;
  int object = 0;  ///< index into Model::objects
  Pose world_T_palm;
  Eigen::VectorXd theta_rad;
  Pose world_T_object;
  bool virtual_approach = true;
  std::vector<ScriptedAction> script;  ///< sorted by time
  double duration_s = 6.0;
  std::uint64_t seed = 1;
  bool physics = false;       ///< the ODE world, sensors and estimator; else the hand follows the plan exactly
  GraspHooks hooks;           ///< physics: what the scenario adds once the hand holds the object (lift, track)
};

/// Stage order of one tick.
enum Stage { kStageScript, kStageSense, kStageEstimate, kStagePlan, kStageCommand, kStageStep, kStagePublish, kStageCount };
const char* stage_name(int stage);

struct StageTimes {
  std::array<double, kStageCount> last_s{};
  std::array<double, kStageCount> total_s{};
};

/// The drag spring on the object: grabbed at a point, pulled towards a moving target.
struct DragState {
  bool active = false;
  Vec3 grab_point_object_m = Vec3::Zero();  ///< where the object was grabbed, object frame
  Vec3 target_world_m = Vec3::Zero();
  Vec3 applied_force_N = Vec3::Zero();      ///< what the spring applied in the last tick
};

/// A force (and torque) on the object for a while, or an impulse at the next tick.
struct Disturbance {
  bool impulse = false;
  Vec3 vector = Vec3::Zero();           ///< N for a force, N s for an impulse
  Vec3 point_world_m = Vec3::Zero();    ///< where it acts
  double until_s = 0.0;                 ///< forces: applied while t < until_s
};
inline constexpr std::size_t kMaxDisturbances = 16;

/// Run control requested through commands (the paced runner honours it).
struct RunControl {
  bool paused = false;
  std::int64_t steps_requested = 0;  ///< ticks to run while paused
  double time_scale = 1.0;           ///< < 1: slow motion (the runner ticks the session less often)
};

struct PhysicsData;  // the ODE world and the sensor models (session.cpp)

struct SessionData {
  SessionData();
  ~SessionData();
  SessionData(const SessionData&) = delete;
  SessionData& operator=(const SessionData&) = delete;

  SessionSetup setup;     ///< to reset to
  Params params;
  std::uint64_t params_version = 0;  ///< +1 on each change of `params` by a command (set_params, reset)
  double t_s = 0.0;
  std::int64_t tick = 0;

  HandConfiguration hand;
  Pose world_T_object_true;
  Pose world_T_object_belief;   ///< the estimate the planner acts on
  Pose grasp_target;            ///< what the planner grasps (virtual copy or belief)
  Vec3 belief_offset_m = Vec3::Zero();
  VirtualObject virtual_object;
  PlannerData planner;
  ContactState truth_contacts;  ///< the pads against the true object pose
  double eps_contact_true = 0.0;
  PlanStepInfo last_step;
  std::size_t next_action = 0;

  DragState drag;
  std::array<Disturbance, kMaxDisturbances> disturbances{};
  std::size_t disturbance_count = 0;
  Vec3 disturbance_force_N = Vec3::Zero();  ///< total disturbance force applied in the last tick
  RunControl control;
  Vec3 object_velocity_m_s = Vec3::Zero();  ///< physics none: the object as a damped point mass

  // Physical sessions only (setup.physics): the world and sensors, and what they report.
  std::unique_ptr<PhysicsData> physics;
  std::vector<TactileReading> tactile;           ///< one per pad, this tick
  Eigen::VectorXd joint_position_measured_rad;   ///< encoders, every robot dof
  Eigen::VectorXd joint_torque_Nm;               ///< commanded (clamped) torques, every robot dof
  GraspControllerData grasp;                     ///< the grasp controller: phase, closing schedule, hold, grip forces
  Pose palm_T_object_lifted;                     ///< the grasp right after the lift
  bool touched_table_after_lift = false;
  bool object_lost = false;                      ///< latched: object_lost() said so once (an ObjectLost event)
  int fault_cause = 0;                           ///< the last numerical fault's bits (see EventType::NumericalFault)
  GraspFeasibility feasibility;                  ///< of the setup's object and hand (physical sessions)
  bool grasp_refused = false;                    ///< infeasible and grip.refuse_infeasible: the hand stays at home
  double in_hand_drift_m = 0.0;                  ///< carrying: how far the object moved in the hand since the lift (truth)
  bool object_on_table = false;
  std::int64_t vision_frames = 0;    ///< camera frames fused into the estimate
  std::int64_t vision_rejected = 0;  ///< frames rejected as outliers while the object was held
  double palm_tracking_error_m = 0.0;            ///< commanded vs measured palm

  // The driver between the loop and the joints (physical sessions) and the safety layer on it:
  // the simulation's (PhysicsData) unless a robot's driver was given to make_session.
  std::shared_ptr<Driver> hardware_driver;  ///< a robot (a plugin's driver); null: the simulation
  SafetyConfig safety_config;   ///< of the robot's driver (the simulation's is fixed)
  DriverState driver_state;     ///< this tick's read
  DriverCommand driver_command; ///< the planner's command, before the safety layer
  SafetyData safety;
  std::int64_t missed_deadlines_in_row = 0;  ///< set by the runner before each tick
  bool hardware() const { return hardware_driver != nullptr; }

  std::vector<Event> events;    ///< capacity reserved; `events_dropped` counts overflow
  std::size_t events_dropped = 0;
  Recording recording;
  StageTimes timing;
  HandConfiguration hand_reported;  ///< the hand the planner evaluated this tick, before its step (recorded)
  std::vector<PadChange> pad_changes;  ///< scratch: the pads that touched or let go this tick (m_c)
};

/// A session ready to run: state from `setup`, every buffer allocated. `recording_rows` rows
/// of telemetry are kept (default: the whole run).
std::unique_ptr<SessionData> make_session(const Model& model, const SessionSetup& setup,
                                          std::size_t recording_rows = 0);

/// A session on a robot: `driver` has been through init (load_driver_plugin); make_session
/// configures it (communication up, state readable: blocks until then or fails) and requests
/// activation, which happens at the first fresh state. Needs setup.physics. Throws
/// std::runtime_error naming the driver and the problem.
std::unique_ptr<SessionData> make_session(const Model& model, const SessionSetup& setup, std::size_t recording_rows,
                                          std::shared_ptr<Driver> driver, const SafetyConfig& safety_config);

/// The driver of a physical session (the simulation's or the robot's); null without physics.
Driver* session_driver(SessionData& data);

/// The safety layer's notices as events (the loop does it every tick; commands after e-stop and recover).
void publish_safety_notices(SessionData& data);

/// Back to the setup's initial state (keeps buffers and the recording; logs a Reset event).
void reset_session(const Model& model, SessionData& data);

/// One tick of the fixed pipeline: script, sense, estimate, plan, command, step, publish.
/// Never throws on numerical trouble: a fault is logged and the session reset. True when the
/// recording's newest row is the session's state after the tick (false after a fault's reset).
bool step_session(const Model& model, SessionData& data);

/// A live parameter change (SetParams): the parts that keep their own copy take it at once
/// (the ODE world's gravity, friction, contact and solver settings).
void apply_live_params(const Model& model, SessionData& data);

/// Moves the object to `world_T_object` at rest: the true pose, and in a physical session the
/// ODE body (its velocity zeroed), so the move holds on the next tick.
void move_object(const Model& model, SessionData& data, const Pose& world_T_object);

/// The robot's link poses to show: physical sessions the whole simulated (or measured) robot, arm
/// included; kinematic ones the planned hand (the arm is not simulated there).
const KinematicsData& displayed_kinematics(const SessionData& data);

/// Appends an event (no allocation while within the reserved capacity).
void log_event(SessionData& data, EventType type, const Vec3& v = Vec3::Zero(), const Vec3& w = Vec3::Zero());

}  // namespace graspd::engine
