#include "engine/loop/session.hpp"

#include <algorithm>
#include <chrono>
#include <random>
#include <cmath>

#include "engine/control/control.hpp"
#include "engine/driver/simulation.hpp"
#include "engine/world/world.hpp"

namespace graspd::engine {
namespace {

using Clock = std::chrono::steady_clock;

constexpr std::size_t kEventCapacity = 4096;
// Physical sessions: how far the command may lead the measured state. While closing the palm
// lead is small: a palm blocked by the object (on a cylinder's top) with 2 cm of command ahead of
// it pressed the arm servo's force into the object and tipped cylinders over (measured).
constexpr double kPalmLead_m = 0.02, kPalmLead_rad = 0.2, kFingerLead_rad = 0.15;
constexpr double kClosingPalmLead_m = 0.003;
/// A pad letting go for at most this long does not restart the count of the hold (s).
constexpr double kTouchDebounce_s = 0.03;
/// How fast the palm follows the held object's own motion relative to it (1/s), and the leak of
/// that follow: a steady drift of the object in the hand is followed by 1 / (1 + leak) of it. With
/// a leak of 1 the palm went half way, and a dragged object left the fingers (track); with none,
/// the estimate's noise would integrate into a walk of the palm.
constexpr double kInHandFollowGain_per_s = 10.0, kInHandFollowLeak = 0.2;

bool all_finite(const HandConfiguration& q) { return q.world_T_palm.all_finite() && q.theta_rad.allFinite(); }

/// Runs one stage and books its duration.
template <class F>
void timed(SessionData& d, int stage, F&& f) {
  const auto start = Clock::now();
  f();
  const double s = std::chrono::duration<double>(Clock::now() - start).count();
  d.timing.last_s[stage] = s;
  d.timing.total_s[stage] += s;
}

Eigen::VectorXd robot_start_posture(const Model& model, const SessionSetup& s) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model.robot.dof_count());
  for (int dof = 0; dof < model.robot.dof_count(); ++dof) {
    const JointModel& j = model.robot.joints[model.robot.dof_joints[dof]];
    q[dof] = std::clamp(0.0, j.lower_rad, j.upper_rad);
  }
  for (size_t i = 0; i < model.hand.arm_dofs.size(); ++i) q[model.hand.arm_dofs[i]] = model.hand.home_arm_rad[i];
  for (size_t i = 0; i < model.hand.finger_dofs.size(); ++i) q[model.hand.finger_dofs[i]] = s.theta_rad[static_cast<Eigen::Index>(i)];
  return q;
}

}  // namespace

/// The physical side of a session: the ODE world, the sensor models and the arm's commands.
struct PhysicsData {
  std::unique_ptr<World> world;
  WorldState state;
  std::mt19937_64 rng;
  VisionState vision;
  VisionMeasurement frame;
  ObjectEstimate estimate;
  TactileScratch tactile_scratch;
  KinematicsData true_kin;      ///< the robot as simulated (for the camera's occlusion and the truth)
  KinematicsData measured_kin;  ///< the robot as the encoders tell
  ArmIkData ik;
  Eigen::VectorXd q_target;     ///< servo targets, every dof
  Eigen::VectorXd q_target_previous;
  Eigen::VectorXd qd_target;    ///< target velocities, every dof
  Eigen::VectorXd gravity_ff;
  Pose measured_palm_previous;
  Vec6 palm_motion = Vec6::Zero();  ///< measured palm displacement of the last tick (at the palm origin)
  HandConfiguration at_measured_palm;  ///< planner scratch: the measured palm and fingers
  Eigen::VectorXd theta_before;        ///< scratch: measured fingers before the planner's step
  Pose prior_world_T_object;    ///< what is believed before the first camera frame
  std::vector<bool> was_touching;
  double touching_since_s = -1.0;
  double released_since_s = -1.0;     ///< when a pad last let go while all were counted as touching
  double closing_distance_m = 0.0;    ///< contact distance the closing fingers aim at; falls at grip.closing_speed_m_s
  Eigen::MatrixXd pad_jacobian;       ///< scratch: 3 x m_theta, one pad, measured joints
  Eigen::VectorXd finger_torque_Nm;   ///< scratch: m_theta
  Eigen::VectorXd pad_axis;           ///< scratch: J^T n of one pad, m_theta
  Eigen::VectorXd q_servo;            ///< the servo's targets: q_target without the force-controlled directions
  // The palm while the hand holds the object: the command when it took the object, plus the lift
  // so far, plus the following of the object's own motion in the hand.
  bool hand_reference_set = false;
  bool squeezing = false;  ///< every pad has touched since the approach: squeeze at the set point
  Pose palm_at_hold;
  Vec3 object_from_palm_at_hold_m = Vec3::Zero();  ///< estimate minus measured palm, world frame
  Vec3 lift_offset_m = Vec3::Zero();  ///< lift commanded so far
  Vec3 follow_m = Vec3::Zero();
  Vec3 yield_m = Vec3::Zero();  ///< held before a lift: how far the palm command has yielded to the arm's deflection
  Vec3 track_centre_m = Vec3::Zero();
  std::unique_ptr<SimulationDriver> sim_driver;  ///< the world as a driver (unless on a robot)
};

SessionData::SessionData() = default;
SessionData::~SessionData() = default;

namespace {

/// The driver at a (re)start: the simulation starts (again) at the start posture, measured as
/// its first command; a robot is configured once (its state readable) and activated at its first
/// fresh state; the plan then starts from where the robot is.
void start_driver(const Model& model, SessionData& d) {
  PhysicsData& p = *d.physics;
  Driver& driver = *session_driver(d);
  if (!d.hardware()) {
    d.driver_state.joint_position_rad = p.q_target;
    d.driver_state.joint_velocity_rad_s.setZero();
    d.driver_state.received_s = d.t_s;
    d.driver_state.sequence = std::max<std::uint64_t>(d.driver_state.sequence, 1);
    d.safety.last_sequence = d.driver_state.sequence;
    if (d.safety.state == SafetyState::Unconfigured) safety_configure(driver, d.t_s, d.safety);
    if (d.safety.state == SafetyState::Inactive && d.safety.fault == SafetyFault::None && !d.safety.activation_requested)
      safety_activate(driver, d.t_s, d.t_s, d.driver_state, d.safety);
    else
      safety_rearm(driver, d.t_s, d.driver_state, d.safety);
    return;
  }
  if (d.safety.state == SafetyState::Unconfigured) {
    if (!safety_configure(driver, d.t_s, d.safety)) throw std::runtime_error("driver: configure failed: " + d.safety.last_error);
    d.safety.activation_requested = true;
    if (driver.read(driver_clock_s(), d.driver_state) != DriverResult::Ok)
      throw std::runtime_error("driver: the first read failed: " + driver.last_error());
  }
  if (d.driver_state.sequence > 0) {
    // The robot is where it is: the arm's targets start there.
    p.q_target = d.driver_state.joint_position_rad;
    p.q_target_previous = p.q_target;
    (void)model;
  }
}

void apply_physics_setup(const Model& model, SessionData& d) {
  const SessionSetup& s = d.setup;
  if (!d.physics) {
    d.physics = std::make_unique<PhysicsData>();
    PhysicsData& p = *d.physics;
    // A non-owning handle: whoever holds the session holds the model for longer.
    p.world = std::make_unique<World>(std::shared_ptr<const Model>(std::shared_ptr<const Model>{}, &model), s.object, s.params);
    resize_world_state(model, p.state);
    resize_kinematics(model.robot, p.true_kin);
    resize_kinematics(model.robot, p.measured_kin);
    resize_arm_ik(model, p.ik);
    init_tactile_scratch(model, p.tactile_scratch);
    p.at_measured_palm.theta_rad.setZero(model.finger_dof_count());
    p.theta_before.setZero(model.finger_dof_count());
    p.gravity_ff.setZero(model.robot.dof_count());
    p.was_touching.assign(static_cast<size_t>(model.pad_count()), false);
    p.pad_jacobian.setZero(3, model.finger_dof_count());
    p.finger_torque_Nm.setZero(model.finger_dof_count());
    p.pad_axis.setZero(model.finger_dof_count());
    p.q_servo.setZero(model.robot.dof_count());
    d.tactile.assign(static_cast<size_t>(model.pad_count()), TactileReading{});
    d.joint_position_measured_rad.setZero(model.robot.dof_count());
    d.joint_torque_Nm.setZero(model.robot.dof_count());
    d.grip_force_command_N.setZero(model.pad_count());
    d.planner.link_clearance = true;     // solid links
    d.planner.null_space_scaled = true;  // a robot's steps: no dash from a degenerate start
    p.sim_driver = std::make_unique<SimulationDriver>(model, *p.world, p.state, p.rng, d.params);
    const DriverInfo info = driver_info_for(model, s.params.dt_s);
    if (p.sim_driver->init(info, "{}") != DriverResult::Ok) throw std::runtime_error(p.sim_driver->last_error());
    resize_driver_state(info, d.driver_state);
    resize_driver_command(info, d.driver_command);
    SafetyConfig simulation;
    simulation.count_missed_deadlines = false;  // the simulated robot waits for a late loop
    init_safety(model, info, d.hardware() ? d.safety_config : simulation, s.params.dt_s, d.safety);
  }
  PhysicsData& p = *d.physics;
  const ObjectModel& object = model.objects[static_cast<size_t>(s.object)];
  p.rng.seed(s.seed);
  p.q_target = robot_start_posture(model, s);
  p.q_target_previous = p.q_target;
  p.q_servo = p.q_target;
  p.qd_target.setZero(model.robot.dof_count());
  start_driver(model, d);
  p.world->set_params(d.params);
  p.world->reset(p.q_target, s.world_T_object);
  p.world->read(p.state);
  init_vision(model, object, d.params, p.vision);
  p.estimate = ObjectEstimate{};
  p.prior_world_T_object = s.world_T_object;
  p.touching_since_s = -1.0;
  p.released_since_s = -1.0;
  p.closing_distance_m = d.params.approach_clearance_m;
  p.lift_offset_m.setZero();
  p.follow_m.setZero();
  p.hand_reference_set = false;
  p.squeezing = false;
  std::fill(p.was_touching.begin(), p.was_touching.end(), false);
  forward_kinematics(model.robot, model.world_T_robot_base, p.q_target, p.true_kin);  // a robot: q_target is measured
  p.measured_kin = p.true_kin;
  // The planner starts from where the arm really puts the palm.
  d.hand.world_T_palm = p.true_kin.world_T_link[model.hand.palm_link];
  p.measured_palm_previous = d.hand.world_T_palm;
  d.grip_force_command_N.setZero();
  d.joint_position_measured_rad = p.q_target;
  d.joint_torque_Nm.setZero();
  d.phase = GraspPhase::Approach;
  d.phase_since_s = 0.0;
  d.touched_table_after_lift = false;
  d.in_hand_drift_m = 0.0;
  d.lift_start_s = -1.0;
  d.vision_frames = 0;
  d.vision_rejected = 0;
}

/// A robot's camera measurement, if one came with this tick's state (taken as exposed now: the
/// robot's clock is not the session's).
bool take_driver_vision(SessionData& d, VisionMeasurement& frame) {
  if (!d.driver_state.vision_valid) return false;
  d.driver_state.vision_valid = false;
  frame = d.driver_state.vision;
  frame.exposure_time_s = d.t_s;
  frame.arrival_time_s = d.t_s;
  return true;
}

/// The command stage's output through the safety layer to the driver: position targets (the
/// arm's IK and the planned fingers), their velocities and the gravity feed-forward; in torque
/// mode the loop's own PD torques. The simulation driver servos them as a robot would.
void command_driver(const Model& model, SessionData& d) {
  PhysicsData& p = *d.physics;
  // The servo's targets: the planned joints without the force-controlled directions of the
  // touching fingers (q_servo), with the grip torques in the feed-forward.
  d.driver_command.position_rad = p.q_servo;
  d.driver_command.velocity_rad_s = p.qd_target;
  if (d.safety.config.mode == CommandMode::Torque)
    servo_torques(model, d.params, p.q_servo, p.qd_target, d.joint_position_measured_rad,
                  d.driver_state.joint_velocity_rad_s, p.gravity_ff, d.driver_command.torque_Nm);
  else
    d.driver_command.torque_Nm = p.gravity_ff;
  d.safety.dt_s = d.params.dt_s;
  safety_write(*session_driver(d), d.hardware() ? driver_clock_s() : d.t_s, d.t_s, d.driver_command, d.driver_state,
               d.safety);
  d.joint_torque_Nm = d.hardware() ? d.driver_state.joint_torque_Nm : p.sim_driver->applied_torque_Nm();
  publish_safety_notices(d);
}

void apply_setup(const Model& model, SessionData& d) {
  const SessionSetup& s = d.setup;
  d.params = s.params;
  d.t_s = 0.0;
  d.tick = 0;
  d.hand.world_T_palm = s.world_T_palm;
  d.hand.theta_rad = s.theta_rad;
  d.world_T_object_true = s.world_T_object;
  d.belief_offset_m.setZero();
  d.world_T_object_belief = s.world_T_object;
  d.planner.pending_object_twist.setZero();
  d.planner.distance_target_m.setZero();
  d.virtual_object = VirtualObject{};
  d.drag = DragState{};
  d.disturbance_count = 0;
  d.object_velocity_m_s.setZero();
  d.next_action = 0;
  if (s.physics) apply_physics_setup(model, d);
  if (s.virtual_approach) {
    start_virtual_approach(model, d.params, d.hand.world_T_palm, d.world_T_object_belief, 0.0, d.virtual_object);
    log_event(d, EventType::ApproachStarted, d.virtual_object.start_offset_m);
  }
  d.grasp_target = grasp_target_pose(d.world_T_object_belief, 0.0, d.virtual_object);
}

/// Hands every disturbance due this tick to `apply` (impulses once, forces while they last),
/// books the total as disturbance_force_N, and forgets the finished ones.
template <class F>
void consume_disturbances(SessionData& d, double dt, F&& apply) {
  d.disturbance_force_N.setZero();
  for (std::size_t i = 0; i < d.disturbance_count;) {
    const Disturbance& dist = d.disturbances[i];
    if (dist.impulse || d.t_s < dist.until_s) {
      apply(dist);
      d.disturbance_force_N += dist.impulse ? Vec3(dist.vector / dt) : dist.vector;
    }
    if (dist.impulse || d.t_s >= dist.until_s) d.disturbances[i] = d.disturbances[--d.disturbance_count];
    else ++i;
  }
}

/// Without physics, disturbances move the object as a point mass with strong damping (10 1/s),
/// and the drag spring pulls it like in the world; the hand does not push it.
void step_object_without_physics(const ObjectModel& object, const Params& p, SessionData& d) {
  const double dt = p.dt_s;
  Vec3 force = Vec3::Zero();
  consume_disturbances(d, dt, [&](const Disturbance& dist) {
    if (dist.impulse) d.object_velocity_m_s += dist.vector / object.mass_kg;
    else force += dist.vector;
  });
  if (d.drag.active) {
    const Vec3 grab = d.world_T_object_true * d.drag.grab_point_object_m;
    d.drag.applied_force_N = drag_force(p, object.mass_kg, grab, d.object_velocity_m_s, d.drag.target_world_m);
    force += d.drag.applied_force_N;
  } else {
    d.drag.applied_force_N.setZero();
  }
  const bool moving = force.squaredNorm() > 0.0 || d.object_velocity_m_s.squaredNorm() > 1e-18;
  if (!moving) return;
  d.object_velocity_m_s += force / object.mass_kg * dt;
  d.object_velocity_m_s *= std::max(0.0, 1.0 - 10.0 * dt);
  d.world_T_object_true.translation_m += d.object_velocity_m_s * dt;
}

/// The disturbances and the drag spring as forces on the ODE object.
void apply_disturbances_to_world(const ObjectModel& object, const Params& p, SessionData& d) {
  World& world = *d.physics->world;
  const WorldState& st = d.physics->state;
  consume_disturbances(d, p.dt_s, [&](const Disturbance& dist) {
    if (dist.impulse) world.add_object_impulse(dist.vector, dist.point_world_m);
    else world.add_object_force(dist.vector, dist.point_world_m);
  });
  if (d.drag.active) {
    const Vec3 grab = st.world_T_object * d.drag.grab_point_object_m;
    const Vec3 grab_velocity = st.object_twist.head<3>() + st.object_twist.tail<3>().cross(grab - st.world_T_object.translation_m);
    d.drag.applied_force_N = drag_force(p, object.mass_kg, grab, grab_velocity, d.drag.target_world_m);
    world.add_object_force(d.drag.applied_force_N, grab);
  } else {
    d.drag.applied_force_N.setZero();
  }
}

/// Phase machine of a physical grasp: approach, closing, held, lifting, carrying.
void update_phase(SessionData& d, int touching, int pads) {
  PhysicsData& p = *d.physics;
  const SessionSetup& s = d.setup;
  auto enter = [&](GraspPhase phase) {
    d.phase = phase;
    d.phase_since_s = d.t_s;
  };
  // Every pad touching, counted from when they all first did; a pad that lets go for less than
  // kTouchDebounce_s (a flicker of the squeeze) does not restart the count.
  if (touching == pads) {
    if (p.touching_since_s < 0) p.touching_since_s = d.t_s;
    p.released_since_s = -1.0;
  } else if (p.touching_since_s >= 0) {
    if (p.released_since_s < 0) p.released_since_s = d.t_s;
    if (d.t_s - p.released_since_s > kTouchDebounce_s) p.touching_since_s = -1.0;
  }
  switch (d.phase) {
    case GraspPhase::Approach:
      if (!d.virtual_object.active) enter(GraspPhase::Closing);
      break;
    case GraspPhase::Closing:
      if (p.touching_since_s >= 0 && d.t_s - p.touching_since_s >= s.hold_before_s) {
        enter(GraspPhase::Held);
        if (s.track_radius_m > 0) {
          d.drag.active = true;
          d.drag.grab_point_object_m.setZero();
          p.track_centre_m = p.state.world_T_object.translation_m - Vec3(s.track_radius_m, 0, 0);
          d.drag.target_world_m = p.state.world_T_object.translation_m;
          log_event(d, EventType::DragStarted, d.drag.target_world_m);
        }
      }
      break;
    case GraspPhase::Held:
      if (s.lift_height_m > 0) {
        enter(GraspPhase::Lifting);
        d.lift_start_s = d.t_s;
        log_event(d, EventType::LiftStarted, Vec3(0, 0, s.lift_height_m));
      }
      break;
    case GraspPhase::Lifting:
      if (d.t_s - d.lift_start_s >= s.lift_duration_s) enter(GraspPhase::Carrying);
      break;
    case GraspPhase::Carrying:
      break;
  }
}

}  // namespace

const char* phase_name(GraspPhase phase) {
  switch (phase) {
    case GraspPhase::Approach: return "approach";
    case GraspPhase::Closing: return "closing";
    case GraspPhase::Held: return "held";
    case GraspPhase::Lifting: return "lifting";
    case GraspPhase::Carrying: return "carrying";
  }
  return "unknown";
}


const char* event_name(EventType type) {
  switch (type) {
    case EventType::ApproachStarted: return "approach_started";
    case EventType::ApproachMerged: return "approach_merged";
    case EventType::ObjectJump: return "object_jump";
    case EventType::BeliefShift: return "belief_shift";
    case EventType::NumericalFault: return "numerical_fault";
    case EventType::Reset: return "reset";
    case EventType::DragStarted: return "drag_started";
    case EventType::DragEnded: return "drag_ended";
    case EventType::Impulse: return "impulse";
    case EventType::ForceStarted: return "force_started";
    case EventType::ObjectMoved: return "object_moved";
    case EventType::ParamsChanged: return "params_changed";
    case EventType::Paused: return "paused";
    case EventType::Resumed: return "resumed";
    case EventType::LimitHit: return "limit_hit";
    case EventType::Touch: return "touch";
    case EventType::Release: return "release";
    case EventType::LiftStarted: return "lift_started";
    case EventType::PushApplied: return "push_applied";
    case EventType::SafetyState: return "safety_state";
    case EventType::WatchdogTrip: return "watchdog_trip";
    case EventType::EStop: return "estop";
  }
  return "unknown";
}

const char* stage_name(int stage) {
  static constexpr const char* names[kStageCount] = {"script", "sense", "estimate", "plan", "command", "step", "publish"};
  return stage >= 0 && stage < kStageCount ? names[stage] : "unknown";
}

const KinematicsData& displayed_kinematics(const SessionData& d) {
  return d.physics ? d.physics->true_kin : d.planner.kin;
}

void log_event(SessionData& d, EventType type, const Vec3& v, const Vec3& w) {
  if (d.events.size() >= d.events.capacity()) {
    ++d.events_dropped;
    return;
  }
  Event e;
  e.t_s = d.t_s;
  e.type = type;
  e.values = {v.x(), v.y(), v.z(), w.x(), w.y(), w.z()};
  d.events.push_back(e);
}

std::vector<std::string> recording_columns(const Model& model) {
  std::vector<std::string> c = {"t", "eps_grasp", "eps_contact"};
  for (const char* name : kEvaluationNames) c.emplace_back(name);
  for (const PadModel& pad : model.hand.pads) c.push_back("l_" + pad.name);
  for (int dof : model.hand.finger_dofs) c.push_back("q_" + model.robot.joints[model.robot.dof_joints[dof]].name);
  for (const char* name : {"palm_x", "palm_y", "palm_z", "obj_x", "obj_y", "obj_z", "est_x", "est_y", "est_z",
                           "target_x", "target_y", "target_z", "eps_contact_true", "approach",
                           "barrier_joint_limit", "barrier_self_collision", "pad_alignment", "phase", "on_table", "palm_error_m"})
    c.emplace_back(name);
  for (const PadModel& pad : model.hand.pads) c.push_back("f_" + pad.name);
  for (const PadModel& pad : model.hand.pads) c.push_back("ltrue_" + pad.name);
  for (const PadModel& pad : model.hand.pads) c.push_back("ltarget_" + pad.name);
  for (const PadModel& pad : model.hand.pads) c.push_back("fcmd_" + pad.name);
  c.emplace_back("in_hand_drift_m");
  c.emplace_back("est_error_m");
  for (const char* name : {"palm_meas_x", "palm_meas_y", "palm_meas_z", "palm_tilt_rad"}) c.emplace_back(name);
  c.emplace_back("clearance_rows");
  c.emplace_back("link_gap_min_m");
  return c;
}

std::unique_ptr<SessionData> make_session(const Model& model, const SessionSetup& setup, std::size_t recording_rows) {
  return make_session(model, setup, recording_rows, nullptr, SafetyConfig{});
}

std::unique_ptr<SessionData> make_session(const Model& model, const SessionSetup& setup, std::size_t recording_rows,
                                          std::shared_ptr<Driver> driver, const SafetyConfig& safety_config) {
  if (driver && !setup.physics) throw std::runtime_error("driver: a robot's driver needs a physical session (physics ode)");
  auto d = std::make_unique<SessionData>();
  d->hardware_driver = std::move(driver);
  if (d->hardware_driver) d->safety_config = safety_config;
  d->setup = setup;
  resize_planner(model, d->planner);
  resize_contacts(model, d->truth_contacts);
  d->events.reserve(kEventCapacity);
  if (recording_rows == 0)
    recording_rows = static_cast<std::size_t>(std::ceil(setup.duration_s / setup.params.dt_s)) + 2;
  d->recording = Recording(recording_columns(model), recording_rows);
  d->row_scratch.resize(d->recording.column_count());
  apply_setup(model, *d);
  return d;
}

Driver* session_driver(SessionData& d) {
  if (d.hardware_driver) return d.hardware_driver.get();
  return d.physics ? d.physics->sim_driver.get() : nullptr;
}

void publish_safety_notices(SessionData& d) {
  drain_safety_notices(d.safety, [&](const SafetyNotice& n) {
    const double t = d.t_s;
    d.t_s = n.t_s;
    switch (n.type) {
      case SafetyNotice::Type::StateChanged:
        log_event(d, EventType::SafetyState, Vec3(static_cast<double>(n.state), static_cast<double>(n.fault), 0));
        break;
      case SafetyNotice::Type::LimitHit:
        log_event(d, EventType::LimitHit, Vec3(n.dof, n.value, n.limit), Vec3(static_cast<double>(n.kind), 0, 0));
        break;
      case SafetyNotice::Type::WatchdogTrip:
        log_event(d, EventType::WatchdogTrip, Vec3(static_cast<double>(n.fault), n.value, n.limit));
        break;
      case SafetyNotice::Type::EStop: log_event(d, EventType::EStop); break;
    }
    d.t_s = t;
  });
}

void reset_session(const Model& model, SessionData& d) {
  log_event(d, EventType::Reset);
  apply_setup(model, d);
}

void step_session(const Model& model, SessionData& d) {
  const ObjectModel& object = model.objects[static_cast<std::size_t>(d.setup.object)];
  const Params& p = d.params;
  PhysicsData* phys = d.physics.get();
  const int m_c = model.pad_count(), m_theta = model.finger_dof_count();

  timed(d, kStageScript, [&] {
    const auto& script = d.setup.script;
    while (d.next_action < script.size() && script[d.next_action].t_s <= d.t_s + 0.5 * p.dt_s) {
      const ScriptedAction& a = script[d.next_action++];
      if (a.type == EventType::ObjectJump) {
        d.world_T_object_true.translation_m += a.vector_m;
        if (phys) phys->world->set_object_pose(d.world_T_object_true, Vec6::Zero());
      } else if (a.type == EventType::BeliefShift) {
        d.belief_offset_m += a.vector_m;
        if (phys) phys->estimate.world_T_object.translation_m += a.vector_m;
      } else if (a.type == EventType::PushApplied && phys) {
        phys->world->add_object_impulse(a.vector_m, d.world_T_object_true.translation_m);
      }
      log_event(d, a.type, a.vector_m);
    }
  });
  timed(d, kStageSense, [&] {
    if (!phys) return;  // without physics the measurement is the true pose
    // Through the driver and its safety layer (watchdog): the simulation's encoder and tactile
    // models on the world, or a robot's sensors.
    safety_read(*session_driver(d), d.hardware() ? driver_clock_s() : d.t_s, d.t_s, d.missed_deadlines_in_row,
                d.driver_state, d.safety);
    d.joint_position_measured_rad = d.driver_state.joint_position_rad;
    std::copy(d.driver_state.pads.begin(), d.driver_state.pads.end(), d.tactile.begin());
    if (!d.hardware()) {
      const WorldState& st = phys->state;  // what the simulation driver read: the truth
      d.world_T_object_true = st.world_T_object;
      d.object_on_table = st.object_on_table;
      forward_kinematics(model.robot, model.world_T_robot_base, st.joint_position_rad, phys->true_kin);
      vision_capture(model, p, phys->rng, d.t_s, st.world_T_object, phys->true_kin, phys->vision);
    }
    forward_kinematics(model.robot, model.world_T_robot_base, d.joint_position_measured_rad, phys->measured_kin);
    if (d.hardware()) phys->true_kin = phys->measured_kin;  // a robot has no other truth
    publish_safety_notices(d);
  });
  timed(d, kStageEstimate, [&] {
    if (!phys) {
      d.world_T_object_belief = d.world_T_object_true;
      d.world_T_object_belief.translation_m += d.belief_offset_m;
      return;
    }
    ObjectEstimate& e = phys->estimate;
    const Pose& palm_now = phys->measured_kin.world_T_link[model.hand.palm_link];
    phys->palm_motion = twist_between(phys->measured_palm_previous, palm_now);
    const bool carried = d.phase == GraspPhase::Lifting || d.phase == GraspPhase::Carrying;
    if (carried && e.initialised) {
      // A held object moves with the hand: predict it with the palm's measured motion.
      const Pose delta = palm_now * phys->measured_palm_previous.inverse();
      e.world_T_object = delta * e.world_T_object;
      Vec6 twist = phys->palm_motion / p.dt_s;
      twist.head<3>() += twist.tail<3>().cross(e.world_T_object.translation_m - palm_now.translation_m);
      e.twist = twist;
    } else {
      estimator_predict(p.dt_s, e);
      // Without fresh frames (occlusion) the constant-velocity guess fades out.
      if (d.t_s - e.last_vision_exposure_s > 3.0 / p.vision_rate_hz) e.twist *= std::max(0.0, 1.0 - 20.0 * p.dt_s);
    }
    phys->measured_palm_previous = palm_now;
    if (d.hardware() ? take_driver_vision(d, phys->frame) : vision_receive(d.t_s, phys->vision, phys->frame)) {
      // While the hand holds the object, a frame far from the carried estimate is an outlier
      // (the object is mostly hidden by the fingers then).
      const bool outlier = carried && e.initialised &&
                           (phys->frame.world_T_object.translation_m - e.world_T_object.translation_m).norm() >
                               p.vision_gate_m;
      if (outlier) ++d.vision_rejected;
      else if (estimator_vision_update(p, phys->frame, d.t_s, e)) ++d.vision_frames;
    }
    estimator_tactile_update(model, p, object, d.tactile, phys->measured_kin, e, phys->tactile_scratch);
    d.world_T_object_belief = e.initialised ? e.world_T_object : phys->prior_world_T_object;
    int touching = 0;
    for (int k = 0; k < m_c; ++k) {
      const bool now = d.tactile[static_cast<size_t>(k)].touching;
      touching += now ? 1 : 0;
      if (now != phys->was_touching[static_cast<size_t>(k)])
        log_event(d, now ? EventType::Touch : EventType::Release, Vec3(k, d.tactile[static_cast<size_t>(k)].force_N, 0));
      phys->was_touching[static_cast<size_t>(k)] = now;
    }
    update_phase(d, touching, m_c);
    // The truth, for telemetry and the summary: where the object sits in the hand since the lift.
    const Pose palm_T_object = phys->true_kin.world_T_link[model.hand.palm_link].inverse() * d.world_T_object_true;
    if (d.phase == GraspPhase::Carrying && d.t_s - d.phase_since_s < 0.5 * p.dt_s) d.palm_T_object_lifted = palm_T_object;
    d.in_hand_drift_m = d.phase == GraspPhase::Carrying
                            ? (palm_T_object.translation_m - d.palm_T_object_lifted.translation_m).norm()
                            : 0.0;
    if ((d.phase == GraspPhase::Carrying) && d.object_on_table) d.touched_table_after_lift = true;
  });
  double* row = d.row_scratch.data();
  timed(d, kStagePlan, [&] {
    // A physical hand holding the object: held, lifting or carrying.
    const bool in_hand = phys && d.phase >= GraspPhase::Held;
    const bool was_approaching = d.virtual_object.active;
    const Pose target = grasp_target_pose(d.world_T_object_belief, d.t_s, d.virtual_object);
    if (was_approaching && !d.virtual_object.active) log_event(d, EventType::ApproachMerged);
    Vec6 dc = twist_between(d.grasp_target, target);  // dc_real + dc_virtual, Eqn (29)
    d.grasp_target = target;
    if (phys) {
      const Pose& palm_now = phys->measured_kin.world_T_link[model.hand.palm_link];
      if (d.phase == GraspPhase::Lifting || d.phase == GraspPhase::Carrying) {
        // The hand carries the object: only motion relative to the hand is the object's own.
        Vec6 carried = phys->palm_motion;
        carried.head<3>() += phys->palm_motion.tail<3>().cross(target.translation_m - palm_now.translation_m);
        dc -= carried;
      }
      if (d.phase == GraspPhase::Lifting) {
        // The lift is a motion of the virtual object the hand holds (Eqn 29).
        const double u0 = (d.t_s - d.lift_start_s) / d.setup.lift_duration_s;
        const double u1 = (d.t_s + p.dt_s - d.lift_start_s) / d.setup.lift_duration_s;
        dc[2] += d.setup.lift_height_m * (minimum_jerk(u1) - minimum_jerk(u0));
      }
      if (d.drag.active && d.setup.track_radius_m > 0) {
        const double phi = d.setup.track_speed_m_s / d.setup.track_radius_m * (d.t_s - d.phase_since_s);
        d.drag.target_world_m = phys->track_centre_m + d.setup.track_radius_m * Vec3(std::cos(phi), std::sin(phi), 0);
      }
      // Closing: the fingers' contact-distance target falls from the approach clearance at a bounded
      // speed (no impact); a pad that touches holds at the surface and presses with the force loop
      // of the command stage; one that does not yet touch goes on closing slowly.
      if (d.phase == GraspPhase::Approach) phys->closing_distance_m = p.approach_clearance_m;
      else phys->closing_distance_m = std::max(phys->closing_distance_m - p.grip_closing_speed_m_s * p.dt_s, -p.grip_search_depth_m);
      for (int k = 0; k < m_c; ++k) {
        const bool touching = d.tactile[static_cast<size_t>(k)].touching;
        // Once the hand holds the object a touching pad keeps its distance (the force loop
        // presses it): driving it on to the pad's own point would roll the finger on the object.
        const double hold_m = d.planner.contacts.distance_m[k];
        d.planner.distance_target_m[k] = !touching ? phys->closing_distance_m : (in_hand ? hold_m : 0.0);
      }
    }
    // The state this tick reports is the one the planner evaluated, before its step.
    const Vec3 palm = d.hand.world_T_palm.translation_m;
    for (int i = 0; i < m_theta; ++i) row[11 + m_c + i] = d.hand.theta_rad[i];
    for (int i = 0; i < 3; ++i) row[11 + m_c + m_theta + i] = palm[i];
    const bool from_measured = in_hand || (phys && d.phase == GraspPhase::Closing);
    if (!from_measured) {
      d.last_step = plan_step(model, p, object, target, dc, d.hand, d.planner);
    } else {
      // Plan from the measured state (encoders), as a robot must: contact distances and link
      // clearances are then the ones the real hand has, whatever the servo lag, the arm's
      // tracking error or a blocked finger. The step moves the command, which stays within a
      // bounded lead of the measured state.
      HandConfiguration& q = phys->at_measured_palm;
      q.world_T_palm = phys->measured_kin.world_T_link[model.hand.palm_link];
      for (int i = 0; i < m_theta; ++i) q.theta_rad[i] = d.joint_position_measured_rad[model.hand.finger_dofs[i]];
      const Pose before = q.world_T_palm;
      phys->theta_before = q.theta_rad;
      d.planner.null_space = !in_hand;
      d.last_step = plan_step(model, p, object, target, dc, q, d.planner);
      if (!in_hand) {
        // Closing: the planned palm step is taken.
        d.hand.world_T_palm = displace(d.hand.world_T_palm, twist_between(before, q.world_T_palm));
      } else {
        // In the hand the palm does not close contact distances (the force-controlled fingers keep
        // them) and does not integrate the estimate's tick-to-tick changes (vision noise would make
        // it a random walk of about 0.25 mm per tick): it holds the pose at which it took the object,
        // lifts it, and follows the object's own motion relative to the palm (a drag, a slip) at
        // kInHandFollowGain: the displacement of the estimate from where it sat in the hand.
        if (!phys->hand_reference_set) {
          phys->hand_reference_set = true;
          phys->palm_at_hold = d.hand.world_T_palm;
          phys->object_from_palm_at_hold_m = target.translation_m - before.translation_m;
          phys->follow_m.setZero();
          phys->yield_m.setZero();
          phys->lift_offset_m.setZero();
        }
        if (d.phase == GraspPhase::Lifting)
          phys->lift_offset_m.z() =
              d.setup.lift_height_m * minimum_jerk(std::min(1.0, (d.t_s + p.dt_s - d.lift_start_s) / d.setup.lift_duration_s));
        else if (d.phase == GraspPhase::Carrying && d.setup.lift_height_m > 0)
          phys->lift_offset_m.z() = d.setup.lift_height_m;
        const Vec3 drift_m = target.translation_m - before.translation_m - phys->object_from_palm_at_hold_m;
        phys->follow_m += kInHandFollowGain_per_s * p.dt_s * (drift_m - kInHandFollowLeak * phys->follow_m);
        if (d.phase == GraspPhase::Held && p.grip_yield_gain_per_s > 0.0) {
          // A compliant hold: the arm's tracking error (measured minus last commanded palm) is the
          // push of whatever drags the object; the command goes along with it, in the table's plane.
          Vec3 pushed_m = before.translation_m - d.hand.world_T_palm.translation_m;
          pushed_m.z() = 0.0;
          phys->yield_m += p.grip_yield_gain_per_s * p.dt_s * pushed_m;
        }
        d.hand.world_T_palm.rotation = phys->palm_at_hold.rotation;
        d.hand.world_T_palm.translation_m = phys->palm_at_hold.translation_m + phys->lift_offset_m + phys->follow_m + phys->yield_m;
      }
      Vec6 lead = twist_between(before, d.hand.world_T_palm);
      const double lead_m = lead.head<3>().norm(), lead_rad = lead.tail<3>().norm();
      const double lead_limit_m = in_hand ? kPalmLead_m : kClosingPalmLead_m;
      if (lead_m > lead_limit_m) lead.head<3>() *= lead_limit_m / lead_m;
      if (lead_rad > kPalmLead_rad) lead.tail<3>() *= kPalmLead_rad / lead_rad;
      d.hand.world_T_palm = displace(before, lead);
      for (int i = 0; i < m_theta; ++i)
        d.hand.theta_rad[i] = std::clamp(d.hand.theta_rad[i] + q.theta_rad[i] - phys->theta_before[i],
                                         q.theta_rad[i] - kFingerLead_rad, q.theta_rad[i] + kFingerLead_rad);
    }
  });
  timed(d, kStageCommand, [&] {
    if (!phys) {
      // The free-floating hand follows the plan exactly; the truth contacts are for telemetry.
      compute_contacts(model, d.planner.kin, object, d.world_T_object_true, d.truth_contacts);
    } else {
      // Arm IK realises the planned palm; the fingers take the planned joints; PD + gravity.
      arm_ik_step(model, p, d.hand.world_T_palm, phys->q_target, phys->ik);
      for (int i = 0; i < m_theta; ++i) phys->q_target[model.hand.finger_dofs[i]] = d.hand.theta_rad[i];
      phys->qd_target = (phys->q_target - phys->q_target_previous) / p.dt_s;
      phys->q_target_previous = phys->q_target;
      gravity_torques(model, phys->measured_kin, Vec3(0, 0, -p.gravity_m_s2), phys->gravity_ff);
      // Grasp force (hybrid position/force control of each touching finger): along the pad normal
      // the finger is force controlled, tau = J^T n f, with f following the tactile reading to the
      // set point (integral action; it ramps in after a touch and out when the pad lets go); in the
      // other directions it keeps the position servo. So the servo's error along J^T n is removed.
      phys->q_servo = phys->q_target;
      phys->finger_torque_Nm.setZero();
      // Until every pad touches (the first time), a touching pad only keeps a light contact, so that
      // the first finger to arrive does not shove the object across the table.
      bool all_touching = d.phase >= GraspPhase::Held;
      if (!all_touching) {
        all_touching = true;
        for (const TactileReading& r : d.tactile) all_touching = all_touching && r.touching;
      }
      // Once every pad has touched, the fingers squeeze at the set point for good: dropping back to
      // the light contact force whenever one pad flickers off let the others lose the object.
      if (d.phase == GraspPhase::Approach) phys->squeezing = false;
      phys->squeezing = phys->squeezing || all_touching;
      all_touching = phys->squeezing;
      const double set_point_N = all_touching ? p.grip_force_N : std::min(p.grip_force_N, p.grip_contact_force_N);
      for (int k = 0; k < m_c; ++k) {
        const TactileReading& r = d.tactile[static_cast<size_t>(k)];
        double& f = d.grip_force_command_N[k];
        const bool pressing = r.touching && d.phase != GraspPhase::Approach;
        const double rate_N = p.grip_force_N * p.dt_s / std::max(p.grip_ramp_s, p.dt_s);  // per tick
        if (pressing)
          f = std::clamp(f + std::clamp(p.grip_force_gain * (set_point_N - r.force_N) * p.dt_s, -rate_N, rate_N), 0.0,
                         p.grip_force_max_factor * p.grip_force_N);
        else
          f = std::max(0.0, f - rate_N);
        if (!pressing && f <= 0.0) continue;
        // At the contact the pad's tactile sensor feels (it may lie off the pad's own point).
        if (r.touching && r.located) pad_jacobian_at(model, phys->measured_kin, k, r.point_world_m, phys->pad_jacobian, 0);
        else pad_jacobian(model, phys->measured_kin, k, phys->pad_jacobian, 0);
        phys->pad_axis.noalias() = phys->pad_jacobian.transpose() * pad_normal_world(model, phys->measured_kin, k);
        phys->finger_torque_Nm += phys->pad_axis * f;
        const double axis_sq = phys->pad_axis.squaredNorm();
        if (!pressing || axis_sq < 1e-12) continue;
        double error_along = 0.0, velocity_along = 0.0;
        for (int i = 0; i < m_theta; ++i) {
          const int dof = model.hand.finger_dofs[i];
          error_along += phys->pad_axis[i] * (phys->q_servo[dof] - d.joint_position_measured_rad[dof]);
          velocity_along += phys->pad_axis[i] * phys->qd_target[dof];
        }
        for (int i = 0; i < m_theta; ++i) {
          const int dof = model.hand.finger_dofs[i];
          phys->q_servo[dof] -= phys->pad_axis[i] * error_along / axis_sq;
          phys->qd_target[dof] -= phys->pad_axis[i] * velocity_along / axis_sq;
        }
      }
      for (int i = 0; i < m_theta; ++i) phys->gravity_ff[model.hand.finger_dofs[i]] += phys->finger_torque_Nm[i];
      command_driver(model, d);
      compute_contacts(model, phys->true_kin, object, d.world_T_object_true, d.truth_contacts);
      d.palm_tracking_error_m = (phys->true_kin.world_T_link[model.hand.palm_link].translation_m -
                                 d.hand.world_T_palm.translation_m).norm();
    }
    d.eps_contact_true = contact_evaluation(d.truth_contacts.distance_m, p.contact_weight);
  });
  bool fault = false;
  timed(d, kStageStep, [&] {
    if (phys && d.hardware()) {
      // A robot moves on its own; there is nothing to step.
    } else if (phys) {
      apply_disturbances_to_world(object, p, d);
      phys->world->step(p.dt_s);
      fault = !phys->world->finite();
    } else {
      step_object_without_physics(object, p, d);
    }
    fault = fault || !all_finite(d.hand) || !std::isfinite(d.planner.evaluation.grasp) ||
            !std::isfinite(d.planner.evaluation.contact) || !d.world_T_object_true.all_finite();
    d.t_s += p.dt_s;
    ++d.tick;
  });
  timed(d, kStagePublish, [&] {
    const Evaluation& e = d.planner.evaluation;
    row[0] = d.t_s - p.dt_s;
    row[1] = e.grasp;
    row[2] = e.contact;
    for (int i = 0; i < 8; ++i) row[3 + i] = e.components[i];
    for (int k = 0; k < m_c; ++k) row[11 + k] = d.planner.contacts.distance_m[k];
    double* tail = row + 11 + m_c + m_theta + 3;
    for (int i = 0; i < 3; ++i) {
      tail[i] = d.world_T_object_true.translation_m[i];
      tail[3 + i] = d.world_T_object_belief.translation_m[i];
      tail[6 + i] = d.grasp_target.translation_m[i];
    }
    tail[9] = d.eps_contact_true;
    tail[10] = d.virtual_object.active ? 1.0 : 0.0;
    tail[11] = e.joint_limit_barrier;
    tail[12] = e.self_collision_barrier;
    tail[13] = e.pad_alignment;
    tail[14] = static_cast<double>(d.phase);
    tail[15] = d.object_on_table ? 1.0 : 0.0;
    tail[16] = d.palm_tracking_error_m;
    for (int k = 0; k < m_c; ++k) {
      tail[17 + k] = d.tactile.empty() ? 0.0 : d.tactile[static_cast<size_t>(k)].force_N;
      tail[17 + m_c + k] = d.truth_contacts.distance_m[k];
      tail[17 + 2 * m_c + k] = d.planner.distance_target_m[k];
      tail[17 + 3 * m_c + k] = d.grip_force_command_N.size() > 0 ? d.grip_force_command_N[k] : 0.0;
    }
    tail[17 + 4 * m_c] = d.in_hand_drift_m;
    tail[17 + 4 * m_c + 1] = (d.world_T_object_belief.translation_m - d.world_T_object_true.translation_m).norm();
    {
      // The palm as the robot really holds it (physics), else as planned; tilt: palm normal vs straight down.
      const Pose& palm_true = phys ? phys->true_kin.world_T_link[model.hand.palm_link] : d.hand.world_T_palm;
      for (int i = 0; i < 3; ++i) tail[17 + 4 * m_c + 2 + i] = palm_true.translation_m[i];
      tail[17 + 4 * m_c + 5] = std::acos(std::clamp(-palm_true.rotation.col(2).z(), -1.0, 1.0));
    }
    tail[17 + 4 * m_c + 6] = d.planner.clearance_rows;
    tail[17 + 4 * m_c + 7] = std::isfinite(d.planner.clearance_min_gap_m) ? d.planner.clearance_min_gap_m : 1.0;
    const auto out = d.recording.append();
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = row[i];
  });
  if (fault) {
    // Never a crash: report, then start the session again from its setup (time goes on).
    log_event(d, EventType::NumericalFault);
    const double t = d.t_s;
    const std::int64_t tick = d.tick;
    const std::size_t next_action = d.next_action;
    apply_setup(model, d);
    d.t_s = t;
    d.tick = tick;
    d.next_action = next_action;
    log_event(d, EventType::Reset);
  }
}

}  // namespace graspd::engine
