#include "engine/grasp/profile.hpp"

#include <array>
#include <stdexcept>
#include <string>

namespace graspd::engine {
namespace {

constexpr std::array kProfiles = {
    ProfileInfo{"graspd", "the defaults: the paper's method with graspd's departures (docs/grasp-math.md)"},
    ProfileInfo{"paper", "Eqns (18)-(29) as the paper states them: every departure of graspd off"},
};

// Every departure from the paper, off. Keys that are not departures (gains, caps, the hand's
// servos) keep the scene's values.
constexpr std::array kPaper = {
    ProfileEntry{"eval.friction", 0.0, "the paper's force measures are frictionless (force closure without friction)"},
    ProfileEntry{"eval.torsion_m", 0.0, "point contacts"},
    ProfileEntry{"eval.rank_tolerance", 0.0, "every eigenvalue counts, as in the reconstruction of the paper's measures"},
    ProfileEntry{"eval.weight_equilibrium", 0.0, "eps_grasp is the linear sum of the eight functions, Eqn (18)"},
    ProfileEntry{"eval.weight_margin", 0.0, "eps_grasp is the linear sum of the eight functions, Eqn (18)"},
    ProfileEntry{"planner.pad_alignment_weight", 0.0, "not in Eqn (18)"},
    ProfileEntry{"planner.normal_patch", 0.0, "n_k is the normal at the nearest point, Eqn (19)"},
    ProfileEntry{"planner.grip_balance_weight", 0.0, "not in Eqn (18)"},
    ProfileEntry{"planner.joint_limit_weight", 0.0, "not in Eqn (18)"},
    ProfileEntry{"planner.self_collision_weight", 0.0, "not in Eqn (18)"},
    ProfileEntry{"planner.link_clearance_m", 0.0, "Eqn (28) has no task above the contact term"},
    ProfileEntry{"approach.clearance_m", 0.0, "the virtual object model, Eqn (29), is grasped at contact"},
    ProfileEntry{"planner.null_space_scaled", 0.0, "Eqn (28)'s null-space term is not scaled"},
    ProfileEntry{"planner.null_step_decay", 1.0, "Eqn (28)'s null-space gain is the constant gamma_g"},
    ProfileEntry{"planner.trail_object", 0.0, "Eqn (29)'s dc moves the grasped object at once; the virtual copy exists only for the approach"},
    ProfileEntry{"grip.null_space_when_held", 1.0, "Eqn (28) runs in every phase"},
    ProfileEntry{"grip.palm_lead_m", 1.0, "no bound on the palm command's lead over the measured palm (the range's top)"},
    ProfileEntry{"grip.palm_lead_rad", 3.2, "no bound on the palm command's rotation lead"},
    ProfileEntry{"grip.finger_lead_rad", 10.0, "no bound on the finger commands' lead"},
    ProfileEntry{"grip.closing_palm_lead_m", 1.0, "no bound on the palm lead while closing"},
    ProfileEntry{"scenario.palm_rate_rad_s", 100.0, "lift and track keep planner.max_palm_rate_rad_s (no 0.05 rad/s cap)"},
};

}  // namespace

std::span<const ProfileInfo> profiles() { return kProfiles; }

std::span<const ProfileEntry> profile_entries(std::string_view name) {
  if (name == "paper") return kPaper;
  if (name == "graspd" || name.empty()) return {};
  std::string known;
  for (const ProfileInfo& p : kProfiles) known += (known.empty() ? "" : ", ") + std::string(p.name);
  throw std::invalid_argument("unknown profile '" + std::string(name) + "' (known: " + known + ")");
}

void apply_profile(Params& params, std::string_view name) {
  for (const ProfileEntry& e : profile_entries(name)) set_param(params, e.key, e.value);
}

}  // namespace graspd::engine
