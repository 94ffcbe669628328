// The grasp controller of a physical session: the phase machine (approach, closing, held,
// lifting, carrying), the closing schedule of the contact-distance targets, the in-hand palm
// command (hold, leaky follow, compliant yield, the scenario's held motion), the bounded lead of
// the command over the measured state, and the grip-force loop with its position/force
// projection. Free functions on the Model, the Params (group grip.*) and GraspControllerData;
// the loop calls them and turns what they report into events. Generic over the hand: pads,
// fingers and joints come from the Model. Allocation free after `resize_grasp_controller`.
#pragma once

#include <Eigen/Core>
#include <span>
#include <vector>

#include "engine/kinematics/kinematics.hpp"
#include "engine/model/model.hpp"
#include "engine/sensors/tactile.hpp"

namespace graspd::engine {

/// Grasp phases of a physical session.
enum class GraspPhase { Approach, Closing, Held, Lifting, Carrying };
const char* phase_name(GraspPhase phase);

/// A motion the scenario adds to the held object (and so to the palm) once the hand holds it: a
/// displacement along a minimum-jerk profile. Zero displacement: none.
struct HeldMotion {
  Vec3 displacement_m = Vec3::Zero();  ///< world frame
  double duration_s = 1.0;
  bool active() const { return displacement_m.squaredNorm() > 0.0; }
};

/// A drag target the scenario moves once the hand holds the object: a horizontal circle through
/// the object's position at that moment. Zero radius: none.
struct DragPath {
  double radius_m = 0.0;
  double speed_m_s = 0.1;
  bool active() const { return radius_m > 0.0; }
};

/// What a scenario hooks into the grasp controller.
struct GraspHooks {
  HeldMotion held_motion;  ///< e.g. the lift: 10 cm up over 1 s
  DragPath drag_path;      ///< e.g. track: a 5 cm circle at 0.1 m/s
  double hold_before_s = 0.3;  ///< every pad touches this long before the hand counts as holding
};

struct GraspControllerData {
  GraspPhase phase = GraspPhase::Approach;
  double phase_since_s = 0.0;
  double motion_start_s = -1.0;        ///< when the held motion (lift) started; -1: not yet
  std::vector<bool> was_touching;      ///< per pad, last tick
  double touching_since_s = -1.0;      ///< every finger touching since (debounced); -1: not all
  std::vector<int> pad_finger;         ///< per pad: its finger (from the Model)
  std::vector<int> finger_touching;    ///< scratch: per finger, its touching pads this tick
  int fingers_with_pads = 0;
  double released_since_s = -1.0;      ///< when a pad last let go while all were counted as touching
  double closing_distance_m = 0.0;     ///< contact distance the closing fingers aim at
  bool squeezing = false;              ///< every pad has touched since the approach: squeeze at the set point
  // The palm while the hand holds the object: the command when it took the object, plus the
  // held motion so far, plus the following of the object's own motion in the hand, plus the yield.
  bool hand_reference_set = false;
  Pose palm_at_hold;
  Vec3 object_from_palm_at_hold_m = Vec3::Zero();  ///< estimate minus measured palm, world frame
  Vec3 held_motion_offset_m = Vec3::Zero();        ///< held motion commanded so far
  Vec3 follow_m = Vec3::Zero();
  Vec3 yield_m = Vec3::Zero();
  Vec3 drag_centre_m = Vec3::Zero();               ///< centre of the drag path
  Eigen::VectorXd grip_force_command_N;            ///< per pad: the normal force its finger presses with
  Eigen::VectorXd force_blend;                     ///< per pad, 0-1: how much of its direction the force loop has
  Eigen::VectorXd untouched_s;                     ///< per pad: time since its tactile sensor last felt a touch
  Eigen::MatrixXd pad_jacobian;                    ///< scratch: 3 x m_theta
  Eigen::VectorXd finger_torque_Nm;                ///< scratch: m_theta
  Eigen::VectorXd pad_axis;                        ///< scratch: J^T n of one pad, m_theta
};

void resize_grasp_controller(const Model& model, GraspControllerData& data);
/// Back to the approach: phase, timers, schedule, hold reference and forces.
void reset_grasp_controller(const Params& params, GraspControllerData& data);

/// A physical hand holding the object (held, lifting or carrying).
inline bool in_hand(const GraspControllerData& c) { return c.phase >= GraspPhase::Held; }
/// The hand carries the object (lifting or carrying): it moves with the palm.
inline bool carried(const GraspControllerData& c) {
  return c.phase == GraspPhase::Lifting || c.phase == GraspPhase::Carrying;
}

/// Touch and release of one pad this tick, for events.
struct PadChange {
  int pad = 0;
  bool touching = false;
};

/// The pads' touch state: counts the touching pads, writes the pads that changed into `changes`
/// (size m_c at least) and returns how many changed; keeps the debounced "every finger touching
/// since": each finger that carries pads touches with at least one of them (a hand with pads on
/// several phalanges holds an object that its fingertips alone grasp).
int update_touch_state(const Params& params, double t_s, std::span<const TactileReading> tactile,
                       GraspControllerData& c, std::span<PadChange> changes, int& touching);

/// What the phase machine did this tick, for events.
enum class PhaseTransition { None, Closing, Held, MotionStarted, Carrying };

/// The phase machine: approach ends when the virtual object has merged; closing ends when every
/// pad has touched for hooks.hold_before_s; held starts the held motion if there is one; the
/// motion's end starts carrying. `object_world_m` (the object's position) places a drag path.
PhaseTransition update_grasp_phase(const GraspHooks& hooks, double t_s, bool approach_active,
                                   const Vec3& object_world_m, GraspControllerData& c);

/// The held motion's displacement commanded for the step that ends at `t_s` (m, world).
Vec3 held_motion_at(const HeldMotion& motion, double motion_start_s, double t_s);
/// The held motion's displacement over the step from `t_s` to `t_s + dt_s` (m, world): the
/// motion of the virtual object the hand holds (Eqn 29).
Vec3 held_motion_step(const HeldMotion& motion, double motion_start_s, double t_s, double dt_s);
/// The drag path's target at `t_s` (m, world), the phase started at c.phase_since_s.
Vec3 drag_path_target(const DragPath& path, const GraspControllerData& c, double t_s);

/// The closing schedule: the contact-distance target of every pad (m). Before the merge the
/// pads keep approach_clearance_m; then the target falls at grip.closing_speed_m_s to
/// -grip.search_depth_m; a touching pad aims at the surface (0), or once in the hand keeps its
/// current distance (the force loop presses it).
void closing_distance_targets(const Params& params, std::span<const TactileReading> tactile,
                              const Eigen::VectorXd& distance_m, GraspControllerData& c,
                              Eigen::VectorXd& target_m);

/// The palm command while the hand holds the object (m, world): the pose at which it took the
/// object, plus the held motion, plus a leaky follow (grip.follow_gain_per_s, grip.follow_leak)
/// of the object's drift in the hand, plus a compliant yield to the arm's deflection before a
/// lift (grip.yield_gain_per_s). `object_world_m`: the grasp target; `measured_palm`: the palm
/// from the encoders; `command_palm`: the last command, updated in place.
void in_hand_palm_command(const Params& params, const GraspHooks& hooks, double t_s, const Vec3& object_world_m,
                          const Pose& measured_palm, GraspControllerData& c, Pose& command_palm);

/// Bounds the command's lead over the measured state: the palm's lead over `measured_palm` by
/// grip.palm_lead_m (in the hand) or grip.closing_palm_lead_m (closing) and grip.palm_lead_rad.
/// The command's fingers move by the planner's step (`planned_theta_rad` - `theta_measured_rad`,
/// planned from the measured joints) and stay within grip.finger_lead_rad of the planned joints.
void limit_command_lead(const Params& params, bool hand_holds, const Pose& measured_palm,
                        const Eigen::VectorXd& theta_measured_rad, const Eigen::VectorXd& planned_theta_rad,
                        Pose& command_palm, Eigen::VectorXd& command_theta_rad);

/// The grip-force loop (hybrid position/force control of each touching finger): along J^T n the
/// finger is force controlled, tau = J^T n f, f integrating the tactile error to the set point
/// (grip.force_N once every pad has touched, grip.contact_force_N before), ramping in after a touch
/// and out after a release; the servo's error along J^T n is projected out of `q_servo` and
/// `qd_target` (every robot dof), and the torques are added to `feed_forward_Nm`.
void grip_force_control(const Model& model, const Params& params, std::span<const TactileReading> tactile,
                        const KinematicsData& measured_kin, const Eigen::VectorXd& joint_position_measured_rad,
                        GraspControllerData& c, Eigen::VectorXd& q_servo, Eigen::VectorXd& qd_target,
                        Eigen::VectorXd& feed_forward_Nm);

}  // namespace graspd::engine
