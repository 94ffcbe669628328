// Every tunable number of graspd, with its key, unit, range and default. One instance lives in
// the immutable Model (the defaults of a scene); each session copies it and may change it.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace graspd::engine {

struct Params {
  // Simulation clock.
  double dt_s = 0.001;

  // Planner, Eqn (27)-(28).
  double gamma_c_per_s = 20.0;           ///< contact gain: l decays with tau = 1/gamma_c
  double gamma_g = 0.02;                 ///< null-space gain on d eps_grasp / dq (dimensionless q)
  double damping_mu = 1e-3;              ///< damped inverse G^T (G G^T + mu^2 I)^-1
  double null_step_decay = 0.3;          ///< null-space step scale times this when a step reverses the last (1: off)
  double null_step_recovery = 1.05;      ///< null-space step scale times this (up to 1) when it does not
  double length_scale_m = 0.1;           ///< palm translations are divided by this in q
  double max_joint_speed_rad_s = 4.0;    ///< step cap per finger joint
  double max_palm_speed_m_s = 0.6;       ///< step cap on the palm origin
  double max_palm_rate_rad_s = 3.0;      ///< step cap on the palm rotation
  double trail_object = 1.0;             ///< no physics, 1: the planner grasps a copy that trails an object motion faster than the palm's caps
  double gradient_step = 1e-5;           ///< central-difference step (rad, or m / length_scale)
  double joint_limit_margin_rad = 0.15;  ///< barrier active this close to a limit
  double joint_limit_weight = 1.0;
  double self_collision_distance_m = 0.025;  ///< barrier when pads of two fingers come closer
  double self_collision_weight = 1.0;
  double pad_alignment_weight = 0.5;     ///< prefers pad normals that face the object normal
  double normal_patch = 1.0;             ///< n_k averaged over a patch of this times the pad's radius (0: the point normal)
  double grip_balance_weight = 1.0;      ///< prefers pad normals whose sum lies along the palm normal
  double contact_weight = 1.0;           ///< M_l = contact_weight * I
  double link_clearance_m = 0.003;       ///< physics: the hand's links (not the pads) keep this off the object; 0: off

  // Evaluation functions, grasp-math.md section 4.
  double weight_velocity_1 = 0.0;
  double weight_velocity_2 = 1.0;
  double weight_force_1 = 0.0;
  double weight_force_2 = 1.0;
  double weight_passive_1 = 0.0;
  double weight_passive_2 = 0.1;
  double weight_active_1 = 0.0;
  double weight_active_2 = 0.1;
  double eval_delta = 1e-6;
  double finger_length_scale_m = 0.04;   ///< L of K = J^T N / L
  // graspd's departures in the evaluation (docs/grasp-math.md): 0 gives the paper's reconstruction.
  double eval_friction = 0.5;            ///< mu of the contact map's friction cones (0: frictionless W)
  double eval_torsion_m = 0.001;         ///< soft-finger torsion of the contact map (moment per newton)
  double eval_rank_tolerance = 1e-9;     ///< eigenvalues below this times the largest lie outside the span
  double weight_equilibrium = 1000.0;    ///< weight of the net-wrench residual^2 in eps_grasp
  double weight_margin = 5.0;            ///< weight of exp(-wrench margin / margin_scale) in eps_grasp
  double margin_scale = 0.1;             ///< wrench margin (dimensionless) over which that term falls by e
  double margin_softness = 0.01;         ///< temperature of the margin's soft minimum over directions
  double margin_track_steps = 3;         ///< descent steps a tick of the margin's tracked direction
  double margin_track_explorers = 3;     ///< descents beside the tracked direction (multi-start), at most 3
  double analytic_gradient = 1.0;        ///< 1: the analytic gradient of eps_grasp; 0: central differences
  double surface_jacobian_step_m = 1e-6; ///< step of the nearest-point differences of the analytic gradient

  // Classic quality measures (engine/grasp/quality.hpp).
  double quality_friction = 0.5;         ///< Coulomb coefficient of the cones
  double quality_cone_edges = 16;        ///< edges of each cone's pyramid
  double quality_torsion_m = 0.001;      ///< soft-finger torsional friction (m); 0: hard point contacts
  double quality_linf = 0;               ///< 1: the summary also has the L-infinity epsilon (dear: see docs/grasp-math.md)

  // Virtual object model, Eqn (29).
  double approach_speed_m_s = 0.3;
  double approach_min_duration_s = 0.6;

  // The ODE world.
  double gravity_m_s2 = 9.81;
  double friction = 1.0;                 ///< Coulomb coefficient of every contact
  double contact_erp = 0.2;
  double contact_cfm = 1e-5;
  double quickstep_iterations = 40;   ///< fewer let a held object creep in the hand (docs/benchmarks.md)
  double max_contacts_per_pair = 4;

  // Joint servos (PD on the commanded targets, torque clamped to the URDF effort limits).
  // Gains per N m of the joint's effort limit, so that a strong joint gets a stiff servo.
  double arm_kp_per_effort = 8.0;        ///< 1/rad
  double arm_kd_per_effort = 0.06;       ///< s/rad
  double finger_kp_per_effort = 2.0;     ///< 1/rad
  double finger_kd_per_effort = 0.002;   ///< s/rad
  double approach_clearance_m = 0.015;   ///< physics: pads keep this off the virtual object until it merges
  double ik_damping = 0.02;              ///< damped least squares of the arm IK
  double ik_posture_gain = 0.5;          ///< null-space pull towards the home posture (1/s)

  // Grasp force.
  double grip_force_N = 3.0;             ///< normal-force set point of each touching finger
  double grip_force_gain = 5.0;          ///< 1/s: integral action of the force loop (commanded N per N of error, per s)
  double grip_contact_force_N = 0.3;     ///< force of a touching pad while not every pad touches yet
  double grip_ramp_s = 0.1;              ///< the commanded force ramps from 0 to the set point in this time after a touch
  double grip_force_blend_s = 0.02;      ///< a pad's force-controlled direction passes from position to force control in this time
  double grip_force_max_factor = 2.5;    ///< the commanded force stays below this times the set point
  double grip_yield_gain_per_s = 0.0;   ///< held before a lift: the palm command goes towards where the arm is pushed (0: stiff)
  double grip_closing_speed_m_s = 0.03;  ///< how fast the closing fingers' distance target falls
  double grip_search_depth_m = 0.004;    ///< a pad not yet touching aims this far into the believed surface
  // The grasp controller (engine/controller): how far the command may lead the measured state,
  // the touch debounce, and the in-hand follow.
  double grip_palm_lead_m = 0.02;        ///< in the hand: the palm command within this of the measured palm
  double grip_palm_lead_rad = 0.2;       ///< the palm command's rotation within this of the measured palm
  double grip_finger_lead_rad = 0.15;    ///< each finger command within this of the planned joint
  double grip_closing_palm_lead_m = 0.003;  ///< closing: the palm command within this of the measured palm
  double grip_touch_debounce_s = 0.03;   ///< a pad letting go this long at most does not restart the hold's count
  double grip_follow_gain_per_s = 10.0;  ///< in the hand: how fast the palm follows the object's drift in it
  double grip_follow_leak = 0.2;         ///< leak of that follow: a steady drift is followed by 1 / (1 + leak)
  double grip_null_space_when_held = 0.0;  ///< 1: the null-space term runs while the hand holds the object
  double planner_null_space_scaled = 1.0;  ///< physics: 1 scales the null-space step by 1/max(1, eps_grasp)
  // Feasibility (engine/grasp/feasibility): a physical session refuses an object the hand cannot grasp.
  double feasibility_payload_margin = 2.0;  ///< the grip's friction hold must exceed the weight by this factor
  double feasibility_refuse = 1.0;          ///< 1: an infeasible object is refused (not attempted); 0: attempted anyway

  // Sensors.
  double encoder_resolution_rad = 1e-4;
  double encoder_noise_rad = 5e-5;
  double tactile_threshold_N = 0.1;
  double tactile_noise_N = 0.02;
  double vision_rate_hz = 1000.0;
  double vision_latency_ms = 1.0;
  double vision_noise_m = 0.0005;
  double vision_noise_rad = 0.005;
  double vision_occlusion_limit = 0.8;   ///< more of the object hidden than this: no measurement
  double estimator_vision_gain = 0.3;    ///< share of the innovation taken per measurement
  double estimator_velocity_gain = 0.05;
  double estimator_tactile_gain = 0.1;
  double vision_gate_m = 0.01;           ///< a held object's frame farther than this from the estimate is rejected
  double estimator_stale_frames = 3.0;   ///< without a frame for this many frame periods the velocity fades
  double estimator_stale_fade_per_s = 20.0;  ///< how fast it fades then

  // Disturbances.
  double drag_stiffness_per_kg = 400.0;  ///< drag spring k / m (1/s^2), critically damped
  double drag_max_force_N = 20.0;

  // Kinematic sessions (physics none): the object as a damped point mass.
  double kinematic_object_damping_per_s = 10.0;

  // Physical scenarios (lift, track): the hooks of the grasp controller and the push.
  double scenario_hold_before_s = 0.3;       ///< every pad touches this long before the hand holds
  double scenario_lift_height_m = 0.10;      ///< lift: the held object rises this much
  double scenario_lift_duration_s = 1.0;     ///< lift: over this time (minimum jerk)
  double scenario_push_time_s = 3.5;         ///< lift: when the push hits the held object
  double scenario_push_impulse_Ns = 0.04;    ///< lift: its impulse, along world +y (0: no push)
  double scenario_track_radius_m = 0.05;     ///< track: radius of the drag's circle
  double scenario_track_speed_m_s = 0.1;     ///< track: speed along it
  double scenario_track_yield_gain_per_s = 400.0;  ///< track: the compliant hold (grip.yield_gain_per_s at least this)
  double scenario_palm_rate_rad_s = 0.05;    ///< physical scenarios: the palm's rotation rate cap (planner.max_palm_rate_rad_s at most this)

  // fig12 script.
  double fig12_jump_time_s = 2.0;
  double fig12_jump_m = 0.03;
  double fig12_belief_time_s = 4.0;
  double fig12_belief_shift_m = 0.005;

  // lift: the push's direction (appended; scenario.push_impulse_Ns is its signed magnitude).
  double scenario_push_direction_deg = 90.0;  ///< in the world xy plane, from +x towards +y (90: +y)
};

/// Description of one key of Params: `graspd params` prints these, `--set key=value` uses them.
struct ParamSpec {
  const char* key;
  double Params::*member;
  const char* unit;
  double min;
  double max;
  const char* help;
};

/// All keys, in a stable order.
std::span<const ParamSpec> param_specs();

/// A parameter resolved once at the boundary (REST, WebSocket, CLI, files): the index of its
/// spec in param_specs(). Commands carry this id, never the key text.
enum class ParamId : std::uint16_t {};

/// The part of graspd that owns a parameter and applies a live change of it; from the key's
/// prefix (sim. and kinematic. to the simulation; planner., approach. and eval. to the planner;
/// encoder., tactile., vision. and estimator. to the sensors; fig12. and scenario. to the scenario).
enum class ParamGroup : std::uint8_t { Sim, Planner, World, Control, Grip, Sensors, Disturbance, Scenario };
inline constexpr int kParamGroupCount = 8;
const char* param_group_name(ParamGroup group);

/// The id of `key`, or nullopt (a binary search over a sorted index, built once).
std::optional<ParamId> param_id(std::string_view key);
/// The spec of a valid id.
const ParamSpec& param_spec(ParamId id);
/// The group of a valid id (from its key's prefix).
ParamGroup param_group(ParamId id);
/// The current value of a parameter.
double param_value(const Params& params, ParamId id);

/// The spec of `key`, or nullptr.
const ParamSpec* find_param(std::string_view key);

/// Why `value` is not valid for `id` (not finite, outside [min, max]), naming the key and the
/// range; nullopt when it is.
std::optional<std::string> param_value_problem(ParamId id, double value);

/// Sets `key` to `value`. Throws std::invalid_argument naming the key when it is unknown,
/// the value is not finite, or it is outside [min, max].
void set_param(Params& params, std::string_view key, double value);
/// The same for a resolved id.
void set_param(Params& params, ParamId id, double value);

/// Parses "key=value" and applies it (same errors, plus a malformed assignment or number).
void apply_assignment(Params& params, std::string_view assignment);

}  // namespace graspd::engine
