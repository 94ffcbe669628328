#include "engine/loop/session.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "engine/loop/recording_schema.hpp"
#include "engine/loop/stages.hpp"

namespace graspd::engine {
namespace {

using Clock = std::chrono::steady_clock;

constexpr std::size_t kEventCapacity = 4096;

/// Runs one stage and books its duration: the one place stages are timed.
template <class F>
void timed(SessionData& d, int stage, F&& run) {
  const auto start = Clock::now();
  run();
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

/// The physical side's buffers, sized once for the model; the driver and the safety layer.
void allocate_physics(const Model& model, SessionData& d) {
  const SessionSetup& s = d.setup;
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
  p.q_servo.setZero(model.robot.dof_count());
  d.tactile.assign(static_cast<size_t>(model.pad_count()), TactileReading{});
  d.joint_position_measured_rad.setZero(model.robot.dof_count());
  d.joint_torque_Nm.setZero(model.robot.dof_count());
  d.planner.link_clearance = true;  // solid links
  p.sim_driver = std::make_unique<SimulationDriver>(model, *p.world, p.state, p.rng, d.params);
  const DriverInfo info = driver_info_for(model, s.params.dt_s);
  if (p.sim_driver->init(info, "{}") != DriverResult::Ok) throw std::runtime_error(p.sim_driver->last_error());
  resize_driver_state(info, d.driver_state);
  resize_driver_command(info, d.driver_command);
  SafetyConfig simulation;
  simulation.count_missed_deadlines = false;  // the simulated robot waits for a late loop
  init_safety(model, info, d.hardware() ? d.safety_config : simulation, s.params.dt_s, d.safety);
}

/// The physical side at a (re)start: the robot at its start posture (or where a robot is), the
/// world reset, the camera and the estimator anew, the planner starting from the real palm.
void reset_physics(const Model& model, SessionData& d) {
  const SessionSetup& s = d.setup;
  PhysicsData& p = *d.physics;
  p.rng.seed(s.seed);
  p.q_target = robot_start_posture(model, s);
  p.q_target_previous = p.q_target;
  p.q_servo = p.q_target;
  p.qd_target.setZero(model.robot.dof_count());
  start_driver(model, d);
  p.world->set_params(d.params);
  p.world->reset(p.q_target, s.world_T_object);
  p.world->read(p.state);
  init_vision(model, session_object(model, d), d.params, p.vision);
  p.estimate = ObjectEstimate{};
  p.prior_world_T_object = s.world_T_object;
  d.planner.null_space_scaled = d.params.planner_null_space_scaled > 0.5;  // a robot's steps: no dash from a degenerate start
  forward_kinematics(model.robot, model.world_T_robot_base, p.q_target, p.true_kin);  // a robot: q_target is measured
  p.measured_kin = p.true_kin;
  // The planner starts from where the arm really puts the palm.
  d.hand.world_T_palm = p.true_kin.world_T_link[model.hand.palm_link];
  p.measured_palm_previous = d.hand.world_T_palm;
  d.joint_position_measured_rad = p.q_target;
  d.joint_torque_Nm.setZero();
  d.touched_table_after_lift = false;
  d.in_hand_drift_m = 0.0;
  d.vision_frames = 0;
  d.vision_rejected = 0;
}

/// A physical session's feasibility: an object the hand cannot grasp is refused (an event with
/// the figures; the reason in SessionData::feasibility and the summary) and not attempted.
void judge_feasibility(const Model& model, SessionData& d) {
  d.feasibility = grasp_feasibility(model, d.params, d.setup.object, d.setup.world_T_object);
  d.grasp_refused = !d.feasibility.feasible && d.params.feasibility_refuse > 0.5;
  if (!d.grasp_refused) return;
  const GraspFeasibility& f = d.feasibility;
  log_event(d, EventType::GraspRefused, Vec3(f.object_width_m, f.hand.span_max_m, f.hand.span_min_m),
            Vec3(f.object_height_m, f.weight_N, f.hold_capacity_N));
}

/// Starts the session from its setup at session time `start_s` (0, or the time of a fault's
/// reset: the approach's clock and the driver's stamps start there, not at 0).
void apply_setup(const Model& model, SessionData& d, double start_s = 0.0) {
  const SessionSetup& s = d.setup;
  d.params = s.params;
  d.t_s = start_s;
  d.tick = 0;
  d.hand.world_T_palm = s.world_T_palm;
  d.hand.theta_rad = s.theta_rad;
  d.world_T_object_true = s.world_T_object;
  d.belief_offset_m.setZero();
  d.world_T_object_belief = s.world_T_object;
  reset_planner_state(d.planner);
  d.virtual_object = VirtualObject{};
  d.drag = DragState{};
  d.disturbance_count = 0;
  d.object_velocity_m_s.setZero();
  d.next_action = 0;
  reset_grasp_controller(d.params, d.grasp);
  d.grasp.phase_since_s = start_s;
  if (s.physics) {
    if (!d.physics) allocate_physics(model, d);
    reset_physics(model, d);
    judge_feasibility(model, d);
  }
  if (s.virtual_approach && !d.grasp_refused) {
    start_virtual_approach(model, d.params, d.hand.world_T_palm, d.world_T_object_belief, start_s, d.virtual_object);
    log_event(d, EventType::ApproachStarted, d.virtual_object.start_offset_m);
  }
  d.grasp_target = grasp_target_pose(d.world_T_object_belief, start_s, d.virtual_object);
}

}  // namespace

SessionData::SessionData() = default;
SessionData::~SessionData() = default;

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
    case EventType::ObjectLost: return "object_lost";
    case EventType::GraspRefused: return "grasp_refused";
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
  // Touches, releases and limit hits leave the last kReservedEvents slots to the rest (scripted
  // actions, pushes, faults, state changes), which are then never dropped for chatter.
  constexpr std::size_t kReservedEvents = 256;
  const bool chatter = type == EventType::Touch || type == EventType::Release || type == EventType::LimitHit;
  if (d.events.size() >= d.events.capacity() || (chatter && d.events.size() + kReservedEvents >= d.events.capacity())) {
    ++d.events_dropped;
    return;
  }
  Event e;
  e.t_s = d.t_s;
  e.type = type;
  e.values = {v.x(), v.y(), v.z(), w.x(), w.y(), w.z()};
  d.events.push_back(e);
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
  d->planner.free_hand = !setup.physics;
  resize_contacts(model, d->truth_contacts);
  resize_grasp_controller(model, d->grasp);
  d->pad_changes.resize(static_cast<std::size_t>(model.pad_count()));
  d->hand_reported.theta_rad.setZero(model.finger_dof_count());
  d->events.reserve(kEventCapacity);
  if (recording_rows == 0)
    recording_rows = static_cast<std::size_t>(std::ceil(setup.duration_s / setup.params.dt_s)) + 2;
  d->recording = Recording(recording_column_names(model), recording_rows);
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
        log_event(d, EventType::LimitHit, Vec3(n.dof, n.value, n.limit), Vec3(static_cast<double>(n.kind), static_cast<double>(n.count), 0));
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

bool step_session(const Model& model, SessionData& d) {
  timed(d, kStageScript, [&] { run_script(model, d); });
  timed(d, kStageSense, [&] { sense(model, d); });
  timed(d, kStageEstimate, [&] {
    estimate(model, d);
    update_phase(model, d);
  });
  timed(d, kStagePlan, [&] { plan(model, d); });
  timed(d, kStageCommand, [&] { control(model, d); });
  bool fault = false;
  timed(d, kStageStep, [&] { fault = actuate(model, d); });
  timed(d, kStagePublish, [&] { record(model, d); });
  if (fault) recover_from_fault(model, d);
  return !fault;
}

void recover_from_fault(const Model& model, SessionData& d) {
  // Never a crash: report, then start the session again from its setup (time goes on).
  log_event(d, EventType::NumericalFault, Vec3(static_cast<double>(d.fault_cause), 0, 0));
  const double t = d.t_s;
  const std::int64_t tick = d.tick;
  const std::size_t next_action = d.next_action;
  apply_setup(model, d, t);  // the approach and the driver's clock start now
  d.tick = tick;
  d.next_action = next_action;
  log_event(d, EventType::Reset);
}

void apply_live_params(const Model& model, SessionData& d) {
  (void)model;
  if (d.physics) d.physics->world->set_params(d.params);
}

void move_object(const Model& model, SessionData& d, const Pose& world_T_object) {
  (void)model;
  d.world_T_object_true = world_T_object;
  d.object_velocity_m_s.setZero();
  if (d.physics && !d.hardware()) {
    d.physics->world->set_object_pose(world_T_object, Vec6::Zero());
  }
}

}  // namespace graspd::engine
