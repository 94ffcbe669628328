#include "engine/model/params.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace graspd::engine {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// key, member, unit, min, max, help
const std::array kSpecs = {
    ParamSpec{"sim.dt_s", &Params::dt_s, "s", 1e-4, 0.01, "control and physics step"},
    ParamSpec{"planner.gamma_c", &Params::gamma_c_per_s, "1/s", 0.0, 1000.0,
              "contact gain of Eqn (28): contact distances decay with tau = 1/gamma_c"},
    ParamSpec{"planner.gamma_g", &Params::gamma_g, "1", 0.0, 100.0,
              "null-space gain on d eps_grasp/dq (q dimensionless)"},
    ParamSpec{"planner.damping_mu", &Params::damping_mu, "1", 0.0, 1.0,
              "damping of G+ = G^T (G G^T + mu^2 I)^-1"},
    ParamSpec{"planner.null_step_decay", &Params::null_step_decay, "1", 1e-3, 1.0,
              "the null-space step's scale is multiplied by this when the step reverses the last one (it passed the minimum along it); 1: off, the paper's fixed gain"},
    ParamSpec{"planner.null_step_recovery", &Params::null_step_recovery, "1", 1.0, 10.0,
              "the null-space step's scale is multiplied by this (up to 1) after a step that does not reverse the last"},
    ParamSpec{"planner.length_scale_m", &Params::length_scale_m, "m", 1e-3, 10.0,
              "palm translations enter q divided by this length"},
    ParamSpec{"planner.max_joint_speed_rad_s", &Params::max_joint_speed_rad_s, "rad/s", 0.0, 100.0,
              "step cap on each finger joint"},
    ParamSpec{"planner.max_palm_speed_m_s", &Params::max_palm_speed_m_s, "m/s", 0.0, 10.0,
              "step cap on the palm origin"},
    ParamSpec{"planner.max_palm_rate_rad_s", &Params::max_palm_rate_rad_s, "rad/s", 0.0, 100.0,
              "step cap on the palm rotation"},
    ParamSpec{"planner.trail_object", &Params::trail_object, "bool", 0.0, 1.0,
              "sessions without physics: 1, an object motion faster than the palm's caps (a jump of the object or of its estimate) is grasped on a copy that trails the object at the hand's speed, so that no pad crosses a thin wall (distances and eps_contact stay measured against the object); 0, the contacts are planned on the moved object at once"},
    ParamSpec{"planner.gradient_step", &Params::gradient_step, "1", 1e-9, 1e-2,
              "central-difference step of the eps_grasp gradient (rad, or m / length_scale)"},
    ParamSpec{"planner.joint_limit_margin_rad", &Params::joint_limit_margin_rad, "rad", 1e-3, 1.0,
              "the joint-limit barrier acts this close to a limit"},
    ParamSpec{"planner.joint_limit_weight", &Params::joint_limit_weight, "1", 0.0, 1e3,
              "weight of the joint-limit barrier in eps_grasp"},
    ParamSpec{"planner.self_collision_distance_m", &Params::self_collision_distance_m, "m", 0.0, 0.2,
              "pads of different fingers closer than this are penalised"},
    ParamSpec{"planner.self_collision_weight", &Params::self_collision_weight, "1", 0.0, 1e3,
              "weight of the self-collision barrier in eps_grasp"},
    ParamSpec{"planner.pad_alignment_weight", &Params::pad_alignment_weight, "1", 0.0, 1e3,
              "weight of the pad-facing term (pad normal against object normal) in eps_grasp"},
    ParamSpec{"planner.normal_patch", &Params::normal_patch, "1", 0.0, 4.0,
              "contact normals on edged shapes (box, cylinder, meshes): the mean over a patch of this times the pad's radius, so a normal turns over an edge instead of jumping (0: the normal at the nearest point)"},
    ParamSpec{"approach.clearance_m", &Params::approach_clearance_m, "m", 0.0, 0.1,
              "physical sessions: the pads keep this distance from the virtual object until it merges, then close"},
    ParamSpec{"planner.grip_balance_weight", &Params::grip_balance_weight, "1", 0.0, 1e3,
              "weight of the grip-balance term: the pad normals should sum along the palm normal"},
    ParamSpec{"planner.contact_weight", &Params::contact_weight, "1", 0.0, 1e3,
              "M_l = contact_weight * I in eps_contact"},
    ParamSpec{"planner.link_clearance_m", &Params::link_clearance_m, "m", 0.0, 0.05,
              "physical sessions: the palm and the finger links without pads keep this distance from the object, a task above the contact one (a pad's link is the contact term's); 0 turns it off"},
    ParamSpec{"eval.weight_velocity_1", &Params::weight_velocity_1, "1", 0.0, 1e3,
              "a of eps_velocity_1 = s_1(W)^2"},
    ParamSpec{"eval.weight_velocity_2", &Params::weight_velocity_2, "1", 0.0, 1e3,
              "a of eps_velocity_2 = tr(W^T W)/m_c"},
    ParamSpec{"eval.weight_force_1", &Params::weight_force_1, "1", 0.0, 1e3,
              "a of eps_force_1 = 1/(s_r(W)^2 + delta)"},
    ParamSpec{"eval.weight_force_2", &Params::weight_force_2, "1", 0.0, 1e3,
              "a of eps_force_2 = tr((W^T W + delta I)^-1)/m_c"},
    ParamSpec{"eval.weight_passive_1", &Params::weight_passive_1, "1", 0.0, 1e3,
              "a of eps_passive_1 = s_1(K)^2"},
    ParamSpec{"eval.weight_passive_2", &Params::weight_passive_2, "1", 0.0, 1e3,
              "a of eps_passive_2 = tr(K^T K)/m_c"},
    ParamSpec{"eval.weight_active_1", &Params::weight_active_1, "1", 0.0, 1e3,
              "b of 1/eps_active_1, eps_active_1 = s_r(K)^2"},
    ParamSpec{"eval.weight_active_2", &Params::weight_active_2, "1", 0.0, 1e3,
              "b of 1/eps_active_2, eps_active_2 = m_c / tr((K^T K + delta I)^-1)"},
    ParamSpec{"eval.delta", &Params::eval_delta, "1", 0.0, 1.0, "damping delta of the inverse measures"},
    ParamSpec{"eval.finger_length_scale_m", &Params::finger_length_scale_m, "m", 1e-3, 1.0,
              "L of K = J^T N / L"},
    ParamSpec{"eval.friction", &Params::eval_friction, "1", 0.0, 10.0,
              "mu of the friction cones in the contact map of the velocity and force measures (0: the paper's frictionless W)"},
    ParamSpec{"eval.torsion_m", &Params::eval_torsion_m, "m", 0.0, 0.1,
              "soft-finger torsional friction in the contact map (0: point contacts)"},
    ParamSpec{"eval.rank_tolerance", &Params::eval_rank_tolerance, "1", 0.0, 1e-2,
              "eigenvalues of the contact map's Gram matrix below this times the largest lie outside the span of the contacts"},
    ParamSpec{"eval.weight_equilibrium", &Params::weight_equilibrium, "1", 0.0, 1e4,
              "weight of the squared net-wrench residual (frictionless equilibrium) in eps_grasp"},
    ParamSpec{"eval.weight_margin", &Params::weight_margin, "1", 0.0, 1e4,
              "weight of exp(-margin / eval.margin_scale) in eps_grasp; margin: the friction cones' smallest wrench support over 72 directions (a smooth Ferrari-Canny epsilon)"},
    ParamSpec{"eval.margin_scale", &Params::margin_scale, "1", 1e-4, 10.0,
              "wrench margin over which the margin term falls by a factor e"},
    ParamSpec{"eval.margin_softness", &Params::margin_softness, "1", 1e-5, 1.0,
              "temperature of the wrench margin's soft minimum over its directions and soft maximum over the contacts"},
    ParamSpec{"eval.margin_track_steps", &Params::margin_track_steps, "1", 0.0, 100.0,
              "descent steps per tick of the wrench margin's tracked direction of least support (0: the 72 fixed directions only)"},
    ParamSpec{"eval.margin_track_explorers", &Params::margin_track_explorers, "1", 0.0, 3.0,
              "descents beside the margin's tracked direction, restarted from other low fixed directions in turn; the lowest is tracked (multi-start)"},
    ParamSpec{"planner.analytic_gradient", &Params::analytic_gradient, "1", 0.0, 1.0,
              "1: the analytic gradient of eps_grasp; 0: 2 (m_theta + 6) central differences"},
    ParamSpec{"planner.surface_jacobian_step_m", &Params::surface_jacobian_step_m, "m", 1e-9, 1e-3,
              "step of the nearest-point differences (object surface Jacobian) of the analytic gradient"},
    ParamSpec{"quality.friction", &Params::quality_friction, "1", 0.0, 10.0,
              "Coulomb coefficient of the friction cones of the quality measures"},
    ParamSpec{"quality.cone_edges", &Params::quality_cone_edges, "1", 3, 32, "edges of each friction cone's pyramid"},
    ParamSpec{"quality.torsion_m", &Params::quality_torsion_m, "m", 0.0, 0.1,
              "soft-finger torsional friction of the quality measures (moment per newton; 0: hard point contacts)"},
    ParamSpec{"quality.linf", &Params::quality_linf, "1", 0.0, 1.0,
              "1: also the L-infinity epsilon of the summary (a 6-d Minkowski sum of the cones: seconds per grasp)"},
    ParamSpec{"approach.speed_m_s", &Params::approach_speed_m_s, "m/s", 1e-3, 5.0,
              "mean speed of the virtual object towards the real one"},
    ParamSpec{"approach.min_duration_s", &Params::approach_min_duration_s, "s", 0.0, 60.0,
              "shortest approach of the virtual object"},
    ParamSpec{"world.gravity_m_s2", &Params::gravity_m_s2, "m/s^2", 0.0, 20.0, "gravity along world -z"},
    ParamSpec{"world.friction", &Params::friction, "1", 0.0, 10.0, "Coulomb friction coefficient of contacts"},
    ParamSpec{"world.contact_erp", &Params::contact_erp, "1", 0.0, 1.0, "ODE error reduction of contacts"},
    ParamSpec{"world.contact_cfm", &Params::contact_cfm, "1", 0.0, 1.0, "ODE constraint force mixing (softness) of contacts"},
    ParamSpec{"world.quickstep_iterations", &Params::quickstep_iterations, "1", 1, 500, "dWorldQuickStep iterations: the friction of a held object converges with them (the default hand holding the 0.2 kg rock, three pads at 5 N and friction 1: it creeps in the hand 4.4 mm/s at 20, 1.5 at 40, 0.5 at 60)"},
    ParamSpec{"world.max_contacts_per_pair", &Params::max_contacts_per_pair, "1", 1, 16, "contact points per colliding geom pair"},
    ParamSpec{"control.arm_kp_per_effort", &Params::arm_kp_per_effort, "1/rad", 0.0, 1e3, "arm servo stiffness per N m of effort limit"},
    ParamSpec{"control.arm_kd_per_effort", &Params::arm_kd_per_effort, "s/rad", 0.0, 10.0, "arm servo damping per N m of effort limit"},
    ParamSpec{"control.finger_kp_per_effort", &Params::finger_kp_per_effort, "1/rad", 0.0, 1e3, "finger servo stiffness per N m of effort limit"},
    ParamSpec{"control.finger_kd_per_effort", &Params::finger_kd_per_effort, "s/rad", 0.0, 10.0, "finger servo damping per N m of effort limit"},
    ParamSpec{"control.ik_damping", &Params::ik_damping, "1", 0.0, 1.0, "damping of the arm's least-squares IK"},
    ParamSpec{"control.ik_posture_gain", &Params::ik_posture_gain, "1/s", 0.0, 100.0, "null-space pull of the arm towards its home posture"},
    ParamSpec{"grip.force_N", &Params::grip_force_N, "N", 0.0, 50.0, "normal-force set point of each touching finger"},
    ParamSpec{"grip.force_gain", &Params::grip_force_gain, "1/s", 0.0, 100.0,
              "integral action of the force loop: commanded newtons per newton of tactile force error, per second"},
    ParamSpec{"grip.contact_force_N", &Params::grip_contact_force_N, "N", 0.0, 50.0,
              "force of a touching pad while not every pad touches yet"},
    ParamSpec{"grip.ramp_s", &Params::grip_ramp_s, "s", 0.0, 5.0, "the commanded force ramps in over this time after a touch"},
    ParamSpec{"grip.force_blend_s", &Params::grip_force_blend_s, "s", 0.0, 1.0,
              "a pressing pad's direction (J^T n) passes from the position servo to the force loop over this time, and back when it stops pressing: a touch that flickers from tick to tick does not make the servo command jump (0: at once)"},
    ParamSpec{"grip.force_max_factor", &Params::grip_force_max_factor, "1", 1.0, 10.0,
              "the commanded force stays below this times the set point"},
    ParamSpec{"grip.yield_gain_per_s", &Params::grip_yield_gain_per_s, "1/s", 0.0, 2000.0,
              "while the hand holds the object before a lift, the palm command moves towards where the arm has been pushed (measured minus commanded palm, horizontal) at this rate: a compliant hold that goes along with an object something else drags (track sets 400); 0 holds stiffly"},
    ParamSpec{"grip.payload_margin", &Params::feasibility_payload_margin, "1", 0.0, 100.0,
              "feasibility: the pads' grip force times friction must exceed the object's weight by this factor, else the object is refused"},
    ParamSpec{"grip.refuse_infeasible", &Params::feasibility_refuse, "bool", 0.0, 1.0,
              "1: a physical session refuses an object its hand cannot grasp (too wide, too small, too flat, out of reach, too heavy) with a reason; 0: attempts it anyway"},
    ParamSpec{"grip.closing_speed_m_s", &Params::grip_closing_speed_m_s, "m/s", 1e-4, 1.0,
              "how fast the closing fingers' contact-distance target falls"},
    ParamSpec{"grip.search_depth_m", &Params::grip_search_depth_m, "m", 0.0, 0.05,
              "a pad not yet touching aims this far into the believed surface"},
    ParamSpec{"grip.palm_lead_m", &Params::grip_palm_lead_m, "m", 0.0, 1.0,
              "while the hand holds the object, the palm command stays within this of the measured palm"},
    ParamSpec{"grip.palm_lead_rad", &Params::grip_palm_lead_rad, "rad", 0.0, 3.2,
              "physical sessions planned from the measured state: the palm command's rotation stays within this of the measured palm"},
    ParamSpec{"grip.finger_lead_rad", &Params::grip_finger_lead_rad, "rad", 0.0, 10.0,
              "physical sessions planned from the measured state: each finger command stays within this of the planned joint"},
    ParamSpec{"grip.closing_palm_lead_m", &Params::grip_closing_palm_lead_m, "m", 0.0, 1.0,
              "while the fingers close, the palm command stays within this of the measured palm (a palm blocked on a cylinder's top with 2 cm of lead tipped it over)"},
    ParamSpec{"grip.touch_debounce_s", &Params::grip_touch_debounce_s, "s", 0.0, 1.0,
              "a pad letting go for at most this long does not restart the count of the hold"},
    ParamSpec{"grip.follow_gain_per_s", &Params::grip_follow_gain_per_s, "1/s", 0.0, 1000.0,
              "in the hand: how fast the palm follows the object's own motion relative to it (a drag, a slip)"},
    ParamSpec{"grip.follow_leak", &Params::grip_follow_leak, "1", 0.0, 100.0,
              "leak of the in-hand follow: a steady drift is followed by 1 / (1 + leak) of it (0: fully, but the estimate's noise integrates into a walk)"},
    ParamSpec{"grip.null_space_when_held", &Params::grip_null_space_when_held, "bool", 0.0, 1.0,
              "1: the null-space term also runs while the hand holds the object (0: off, every finger motion would roll the object)"},
    ParamSpec{"planner.null_space_scaled", &Params::planner_null_space_scaled, "bool", 0.0, 1.0,
              "physical sessions: 1 scales the null-space step by 1/max(1, eps_grasp) (the gradient of log eps_grasp above 1); 0 the paper's term"},
    ParamSpec{"encoder.resolution_rad", &Params::encoder_resolution_rad, "rad", 0.0, 0.1, "encoder quantisation step"},
    ParamSpec{"encoder.noise_rad", &Params::encoder_noise_rad, "rad", 0.0, 0.1, "encoder noise (standard deviation)"},
    ParamSpec{"tactile.threshold_N", &Params::tactile_threshold_N, "N", 0.0, 100.0, "a pad touches above this normal force"},
    ParamSpec{"tactile.noise_N", &Params::tactile_noise_N, "N", 0.0, 10.0, "tactile force noise (standard deviation)"},
    ParamSpec{"vision.rate_hz", &Params::vision_rate_hz, "Hz", 0.1, 10000.0, "camera frame rate (1000: high-speed vision, 30: an ordinary camera)"},
    ParamSpec{"vision.latency_ms", &Params::vision_latency_ms, "ms", 0.0, 1000.0, "from exposure to the measurement's arrival"},
    ParamSpec{"vision.noise_m", &Params::vision_noise_m, "m", 0.0, 0.1, "position noise of a fully visible object (standard deviation)"},
    ParamSpec{"vision.noise_rad", &Params::vision_noise_rad, "rad", 0.0, 1.0, "orientation noise of a fully visible object"},
    ParamSpec{"vision.occlusion_limit", &Params::vision_occlusion_limit, "1", 0.0, 1.0, "hidden share of the object above which no measurement comes"},
    ParamSpec{"estimator.vision_gain", &Params::estimator_vision_gain, "1", 0.0, 1.0, "share of a vision innovation taken into the estimate"},
    ParamSpec{"estimator.velocity_gain", &Params::estimator_velocity_gain, "1", 0.0, 1.0, "share of a vision innovation taken into the velocity estimate"},
    ParamSpec{"estimator.vision_gate_m", &Params::vision_gate_m, "m", 0.0, 1.0,
              "while the object is held, a camera frame farther than this from the estimate is rejected"},
    ParamSpec{"estimator.tactile_gain", &Params::estimator_tactile_gain, "1", 0.0, 1.0, "share of the tactile correction taken per tick"},
    ParamSpec{"estimator.stale_frames", &Params::estimator_stale_frames, "1", 0.0, 1e6,
              "without a camera frame for this many frame periods (occlusion) the estimated velocity fades"},
    ParamSpec{"estimator.stale_fade_per_s", &Params::estimator_stale_fade_per_s, "1/s", 0.0, 1e4,
              "how fast the estimated velocity fades without frames"},
    ParamSpec{"drag.stiffness_per_kg", &Params::drag_stiffness_per_kg, "1/s^2", 0.0, 1e5, "drag spring stiffness per kg of object (critically damped)"},
    ParamSpec{"drag.max_force_N", &Params::drag_max_force_N, "N", 0.0, 1000.0, "drag spring force clamp"},
    ParamSpec{"kinematic.object_damping_per_s", &Params::kinematic_object_damping_per_s, "1/s", 0.0, 1e4,
              "sessions without physics: damping of the object as a point mass (disturbances, drag)"},
    ParamSpec{"scenario.hold_before_s", &Params::scenario_hold_before_s, "s", 0.0, 10.0,
              "physical scenarios: every pad touches this long before the hand counts as holding the object"},
    ParamSpec{"scenario.lift_height_m", &Params::scenario_lift_height_m, "m", 0.0, 1.0, "lift: how far the held object is lifted"},
    ParamSpec{"scenario.lift_duration_s", &Params::scenario_lift_duration_s, "s", 0.01, 60.0, "lift: over this time (minimum jerk)"},
    ParamSpec{"scenario.push_time_s", &Params::scenario_push_time_s, "s", 0.0, kInf, "lift: when the push hits the held object"},
    ParamSpec{"scenario.push_impulse_Ns", &Params::scenario_push_impulse_Ns, "N s", -5.0, 5.0,
              "lift: the push's impulse along world +y at the object's centre (0: no push)"},
    ParamSpec{"scenario.track_radius_m", &Params::scenario_track_radius_m, "m", 0.001, 1.0, "track: radius of the drag's circle"},
    ParamSpec{"scenario.track_speed_m_s", &Params::scenario_track_speed_m_s, "m/s", 0.0, 2.0, "track: speed along the circle"},
    ParamSpec{"scenario.track_yield_gain_per_s", &Params::scenario_track_yield_gain_per_s, "1/s", 0.0, 2000.0,
              "track: the compliant hold's gain (grip.yield_gain_per_s is raised to at least this)"},
    ParamSpec{"scenario.palm_rate_rad_s", &Params::scenario_palm_rate_rad_s, "rad/s", 0.0, 100.0,
              "physical scenarios: the palm's rotation rate cap (planner.max_palm_rate_rad_s is lowered to at most this; a tilted palm sweeps the fingers into the table)"},
    ParamSpec{"fig12.jump_time_s", &Params::fig12_jump_time_s, "s", 0.0, kInf,
              "fig12: time of the object's sideways jump"},
    ParamSpec{"fig12.jump_m", &Params::fig12_jump_m, "m", -0.2, 0.2, "fig12: size of the sideways jump"},
    ParamSpec{"fig12.belief_time_s", &Params::fig12_belief_time_s, "s", 0.0, kInf,
              "fig12: time of the new estimate"},
    ParamSpec{"fig12.belief_shift_m", &Params::fig12_belief_shift_m, "m", -0.1, 0.1,
              "fig12: shift of the believed object pose by the new estimate"},
    ParamSpec{"scenario.push_direction_deg", &Params::scenario_push_direction_deg, "deg", -360.0, 360.0,
              "lift: the push's direction in the world xy plane, from +x towards +y (90: along +y, the default)"},
};

}  // namespace

std::span<const ParamSpec> param_specs() { return kSpecs; }

namespace {

/// Spec indices sorted by key, for the boundary's lookups.
const std::array<std::uint16_t, kSpecs.size()>& sorted_index() {
  static const auto index = [] {
    std::array<std::uint16_t, kSpecs.size()> out{};
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = static_cast<std::uint16_t>(i);
    std::sort(out.begin(), out.end(),
              [](std::uint16_t a, std::uint16_t b) { return std::string_view(kSpecs[a].key) < std::string_view(kSpecs[b].key); });
    return out;
  }();
  return index;
}

struct GroupPrefix {
  std::string_view prefix;
  ParamGroup group;
};
constexpr std::array kGroupPrefixes = {
    GroupPrefix{"sim.", ParamGroup::Sim},           GroupPrefix{"planner.", ParamGroup::Planner},
    GroupPrefix{"approach.", ParamGroup::Planner},  GroupPrefix{"eval.", ParamGroup::Planner},
    GroupPrefix{"world.", ParamGroup::World},       GroupPrefix{"control.", ParamGroup::Control},
    GroupPrefix{"grip.", ParamGroup::Grip},         GroupPrefix{"encoder.", ParamGroup::Sensors},
    GroupPrefix{"tactile.", ParamGroup::Sensors},   GroupPrefix{"vision.", ParamGroup::Sensors},
    GroupPrefix{"estimator.", ParamGroup::Sensors}, GroupPrefix{"drag.", ParamGroup::Disturbance},
    GroupPrefix{"fig12.", ParamGroup::Scenario},    GroupPrefix{"scenario.", ParamGroup::Scenario},
    GroupPrefix{"kinematic.", ParamGroup::Disturbance},  // how a kinematic session's object answers disturbances
    GroupPrefix{"quality.", ParamGroup::Scenario},  // the summary's quality measures (not read by the tick)
};

ParamGroup group_of_key(std::string_view key) {
  for (const GroupPrefix& g : kGroupPrefixes)
    if (key.substr(0, g.prefix.size()) == g.prefix) return g.group;
  return ParamGroup::Sim;  // a key without a known prefix: tested against (params_test)
}

}  // namespace

const char* param_group_name(ParamGroup group) {
  static constexpr const char* kNames[kParamGroupCount] = {"sim",  "planner", "world",       "control",
                                                           "grip", "sensors", "disturbance", "scenario"};
  const auto i = static_cast<std::size_t>(group);
  return i < kParamGroupCount ? kNames[i] : "unknown";
}

std::optional<ParamId> param_id(std::string_view key) {
  const auto& index = sorted_index();
  const auto it = std::lower_bound(index.begin(), index.end(), key,
                                   [](std::uint16_t i, std::string_view k) { return std::string_view(kSpecs[i].key) < k; });
  if (it == index.end() || kSpecs[*it].key != key) return std::nullopt;
  return static_cast<ParamId>(*it);
}

const ParamSpec& param_spec(ParamId id) { return kSpecs[static_cast<std::size_t>(id)]; }

ParamGroup param_group(ParamId id) { return group_of_key(param_spec(id).key); }

double param_value(const Params& params, ParamId id) { return params.*(param_spec(id).member); }

const ParamSpec* find_param(std::string_view key) {
  const auto id = param_id(key);
  return id ? &param_spec(*id) : nullptr;
}

namespace {
// The shortest text that reads back as the same double: 1e-09 and 1e+308, never "0.000000" or 309 digits.
std::string shortest_text(double value) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, value);
  return std::string(buf, r.ptr);
}
}  // namespace

std::optional<std::string> param_value_problem(ParamId id, double value) {
  const ParamSpec& spec = param_spec(id);
  if (!std::isfinite(value)) return "parameter '" + std::string(spec.key) + "' must be a finite number";
  if (value < spec.min || value > spec.max)
    return "parameter '" + std::string(spec.key) + "' = " + shortest_text(value) + " is outside [" +
           shortest_text(spec.min) + ", " + shortest_text(spec.max) + "] " + spec.unit;
  return std::nullopt;
}

void set_param(Params& params, ParamId id, double value) {
  if (auto problem = param_value_problem(id, value)) throw std::invalid_argument(*problem);
  params.*(param_spec(id).member) = value;
}

void set_param(Params& params, std::string_view key, double value) {
  const auto id = param_id(key);
  if (!id) throw std::invalid_argument("unknown parameter '" + std::string(key) + "' (graspd params lists the keys)");
  set_param(params, *id, value);
}

void apply_assignment(Params& params, std::string_view assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string_view::npos || eq == 0)
    throw std::invalid_argument("expected key=value, got '" + std::string(assignment) + "'");
  const std::string_view key = assignment.substr(0, eq);
  const std::string value_text(assignment.substr(eq + 1));
  double value = 0.0;
  const char* begin = value_text.data();
  const char* end = begin + value_text.size();
  auto [ptr, ec] = std::from_chars(begin, end, value);
  if (ec != std::errc() || ptr != end || value_text.empty())
    throw std::invalid_argument("parameter '" + std::string(key) + "': '" + value_text + "' is not a number");
  set_param(params, key, value);
}

}  // namespace graspd::engine
