#include "engine/loop/recording_schema.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>

#include "engine/loop/stages.hpp"

namespace graspd::engine {
namespace {

using D = const SessionData&;
using M = const Model&;
constexpr const char* kAxes[3] = {"x", "y", "z"};
constexpr double kNoGapMeasured_m = 1.0;  ///< link_gap_min_m when no link was near enough to measure

/// The palm as the robot really holds it (physics), else as planned.
const Pose& palm_true(M model, D d) {
  return d.physics ? d.physics->true_kin.world_T_link[model.hand.palm_link] : d.hand.world_T_palm;
}
std::size_t at(int i) { return static_cast<std::size_t>(i); }

// clang-format off
const std::array kGroups = {
  ColumnGroup{"t", ColumnRepeat::One, "s", "session time at the start of the tick",
              [](M, D d, std::span<double> out) { out[0] = d.t_s - d.params.dt_s; }},
  ColumnGroup{"eps_grasp", ColumnRepeat::One, "1", "grasp evaluation eps_grasp, Eqn (27), at the planner's state",
              [](M, D d, std::span<double> out) { out[0] = d.planner.evaluation.grasp; }, {"eps", "grasp"}},
  ColumnGroup{"eps_contact", ColumnRepeat::One, "m^2", "contact evaluation (l - l*)^T M_l (l - l*) / (2 m_c) against the planner's distance targets l*",
              [](M, D d, std::span<double> out) { out[0] = d.planner.evaluation.contact; }, {"eps", "contact"}},
  ColumnGroup{"", ColumnRepeat::PerEvaluation, "1", "the paper's evaluation functions (grasp-math.md section 4)",
              [](M, D d, std::span<double> out) {
                for (int i = 0; i < static_cast<int>(out.size()); ++i) out[at(i)] = d.planner.evaluation.components[at(i)];
              }, {"eps", nullptr}},
  ColumnGroup{"l_", ColumnRepeat::PerPad, "m", "contact distance of the pad to the believed object (the planner's)",
              [](M, D d, std::span<double> out) {
                for (int k = 0; k < static_cast<int>(out.size()); ++k) out[at(k)] = d.planner.reported_distance_m[k];
              }, {"", "contact_distance_m"}},
  ColumnGroup{"q_", ColumnRepeat::PerFingerJoint, "rad", "finger joint the planner evaluated (before its step)",
              [](M, D d, std::span<double> out) {
                for (int i = 0; i < static_cast<int>(out.size()); ++i) out[at(i)] = d.hand_reported.theta_rad[i];
              }},
  ColumnGroup{"palm_", ColumnRepeat::Xyz, "m", "palm origin the planner evaluated (before its step), world",
              [](M, D d, std::span<double> out) {
                for (int i = 0; i < static_cast<int>(out.size()); ++i) out[at(i)] = d.hand_reported.world_T_palm.translation_m[i];
              }},
  ColumnGroup{"obj_", ColumnRepeat::Xyz, "m", "true object position, world",
              [](M, D d, std::span<double> out) {
                for (int i = 0; i < static_cast<int>(out.size()); ++i) out[at(i)] = d.world_T_object_true.translation_m[i];
              }},
  ColumnGroup{"est_", ColumnRepeat::Xyz, "m", "believed (estimated) object position, world",
              [](M, D d, std::span<double> out) {
                for (int i = 0; i < static_cast<int>(out.size()); ++i) out[at(i)] = d.world_T_object_belief.translation_m[i];
              }},
  ColumnGroup{"target_", ColumnRepeat::Xyz, "m", "grasp target position (the virtual object while it approaches), world",
              [](M, D d, std::span<double> out) {
                for (int i = 0; i < static_cast<int>(out.size()); ++i) out[at(i)] = d.grasp_target.translation_m[i];
              }},
  ColumnGroup{"eps_contact_true", ColumnRepeat::One, "m^2", "contact evaluation of the true distances against the planner's distance targets",
              [](M, D d, std::span<double> out) { out[0] = d.eps_contact_true; }, {"eps", "contact_true"}},
  ColumnGroup{"approach", ColumnRepeat::One, "bool", "1 while the virtual object approaches",
              [](M, D d, std::span<double> out) { out[0] = d.virtual_object.active ? 1.0 : 0.0; }, {"", "approach_active"}},
  ColumnGroup{"barrier_joint_limit", ColumnRepeat::One, "1", "joint-limit barrier term of eps_grasp",
              [](M, D d, std::span<double> out) { out[0] = d.planner.evaluation.joint_limit_barrier; }, {"eps", "joint_limit_barrier"}},
  ColumnGroup{"barrier_self_collision", ColumnRepeat::One, "1", "self-collision barrier term of eps_grasp",
              [](M, D d, std::span<double> out) { out[0] = d.planner.evaluation.self_collision_barrier; }, {"eps", "self_collision_barrier"}},
  ColumnGroup{"pad_alignment", ColumnRepeat::One, "1", "pad-alignment term of eps_grasp",
              [](M, D d, std::span<double> out) { out[0] = d.planner.evaluation.pad_alignment; }, {"eps", "pad_alignment"}},
  ColumnGroup{"grip_balance", ColumnRepeat::One, "1", "grip-balance term of eps_grasp", [](M, D d, std::span<double> out) { out[0] = d.planner.evaluation.grip_balance; }, {"eps", "grip_balance"}},
  ColumnGroup{"equilibrium", ColumnRepeat::One, "1", "equilibrium term of eps_grasp (eval.weight_equilibrium * residual^2)", [](M, D d, std::span<double> out) { out[0] = d.planner.evaluation.equilibrium; }, {"eps", "equilibrium"}},
  ColumnGroup{"net_wrench_residual", ColumnRepeat::One, "1", "min |W f| over f >= 0, sum f = 1: 0 when the pads balance without friction (docs/grasp-math.md)", [](M, D d, std::span<double> out) { out[0] = d.planner.evaluation.net_wrench_residual; }, {"eps", "net_wrench_residual"}},
  ColumnGroup{"wrench_margin", ColumnRepeat::One, "1", "smallest support of the friction cones' wrench hull over 72 directions, soft (a smooth Ferrari-Canny epsilon; negative: no force closure)", [](M, D d, std::span<double> out) { out[0] = d.planner.evaluation.wrench_margin; }, {"eps", "wrench_margin"}},
  ColumnGroup{"margin", ColumnRepeat::One, "1", "wrench-margin term of eps_grasp (eval.weight_margin * exp(-wrench_margin / eval.margin_scale))", [](M, D d, std::span<double> out) { out[0] = d.planner.evaluation.margin; }, {"eps", "margin"}},
  ColumnGroup{"wrench_rank", ColumnRepeat::One, "1", "dimension of the wrench space the contacts span (the contact map's informative eigenvalues)", [](M, D d, std::span<double> out) { out[0] = d.planner.evaluation.wrench_rank; }},
  ColumnGroup{"phase", ColumnRepeat::One, "enum", "grasp phase: 0 approach, 1 closing, 2 held, 3 lifting, 4 carrying",
              [](M, D d, std::span<double> out) { out[0] = static_cast<double>(d.grasp.phase); }},
  ColumnGroup{"on_table", ColumnRepeat::One, "bool", "1 while the object touches the table",
              [](M, D d, std::span<double> out) { out[0] = d.object_on_table ? 1.0 : 0.0; }},
  ColumnGroup{"palm_error_m", ColumnRepeat::One, "m", "distance of the true palm from the commanded one",
              [](M, D d, std::span<double> out) { out[0] = d.palm_tracking_error_m; }},
  ColumnGroup{"f_", ColumnRepeat::PerPad, "N", "measured normal force of the pad (tactile)",
              [](M, D d, std::span<double> out) {
                for (int k = 0; k < static_cast<int>(out.size()); ++k) out[at(k)] = d.tactile.empty() ? 0.0 : d.tactile[at(k)].force_N;
              }, {"pads", "force_N"}},
  ColumnGroup{"ltrue_", ColumnRepeat::PerPad, "m", "contact distance of the pad to the true object",
              [](M, D d, std::span<double> out) {
                for (int k = 0; k < static_cast<int>(out.size()); ++k) out[at(k)] = d.truth_contacts.distance_m[k];
              }, {"", "contact_distance_true_m"}},
  ColumnGroup{"ltarget_", ColumnRepeat::PerPad, "m", "the planner's contact-distance target of the pad (closing schedule, hold)",
              [](M, D d, std::span<double> out) {
                for (int k = 0; k < static_cast<int>(out.size()); ++k) out[at(k)] = d.planner.distance_target_m[k];
              }},
  ColumnGroup{"fcmd_", ColumnRepeat::PerPad, "N", "normal force the pad's finger is commanded to press with",
              [](M, D d, std::span<double> out) {
                for (int k = 0; k < static_cast<int>(out.size()); ++k) out[at(k)] = d.grasp.grip_force_command_N.size() > 0 ? d.grasp.grip_force_command_N[k] : 0.0;
              }},
  ColumnGroup{"in_hand_drift_m", ColumnRepeat::One, "m", "carrying: how far the object moved in the hand since the lift (truth)",
              [](M, D d, std::span<double> out) { out[0] = d.in_hand_drift_m; }},
  ColumnGroup{"est_error_m", ColumnRepeat::One, "m", "distance of the believed object position from the true one",
              [](M, D d, std::span<double> out) { out[0] = (d.world_T_object_belief.translation_m - d.world_T_object_true.translation_m).norm(); }},
  ColumnGroup{"palm_meas_", ColumnRepeat::Xyz, "m", "palm origin as the robot holds it (physics), else as planned, world",
              [](M m, D d, std::span<double> out) {
                for (int i = 0; i < static_cast<int>(out.size()); ++i) out[at(i)] = palm_true(m, d).translation_m[i];
              }},
  ColumnGroup{"palm_tilt_rad", ColumnRepeat::One, "rad", "angle of the palm normal from straight down",
              [](M m, D d, std::span<double> out) { out[0] = std::acos(std::clamp(-palm_true(m, d).rotation.col(2).z(), -1.0, 1.0)); }},
  ColumnGroup{"clearance_rows", ColumnRepeat::One, "1", "active rows of the planner's link-clearance task",
              [](M, D d, std::span<double> out) { out[0] = static_cast<double>(d.planner.clearance_rows); }},
  ColumnGroup{"link_gap_min_m", ColumnRepeat::One, "m", "smallest gap of a non-pad link to the object (1 when none was measured)",
              [](M, D d, std::span<double> out) { out[0] = std::isfinite(d.planner.clearance_min_gap_m) ? d.planner.clearance_min_gap_m : kNoGapMeasured_m; }},
};
// clang-format on

int repeat_count(const Model& model, ColumnRepeat repeat) {
  switch (repeat) {
    case ColumnRepeat::One: return 1;
    case ColumnRepeat::Xyz: return 3;
    case ColumnRepeat::PerPad: return model.pad_count();
    case ColumnRepeat::PerFingerJoint: return model.finger_dof_count();
    case ColumnRepeat::PerEvaluation: return static_cast<int>(std::size(kEvaluationNames));
  }
  return 0;
}

std::string column_name(const Model& model, const ColumnGroup& g, int i) {
  switch (g.repeat) {
    case ColumnRepeat::One: return g.name;
    case ColumnRepeat::Xyz: return std::string(g.name) + kAxes[i];
    case ColumnRepeat::PerPad: return std::string(g.name) + model.hand.pads[at(i)].name;
    case ColumnRepeat::PerFingerJoint:
      return std::string(g.name) + model.robot.joints[model.robot.dof_joints[model.hand.finger_dofs[at(i)]]].name;
    case ColumnRepeat::PerEvaluation: return kEvaluationNames[i];
  }
  return g.name;
}

/// The JSON pointer of column i of the group in a telemetry frame ("" when it is not there).
std::string telemetry_pointer(const Model& model, const ColumnGroup& g, int i) {
  if (g.telemetry.object == nullptr) return {};
  std::string p = *g.telemetry.object ? std::string("/") + g.telemetry.object : std::string();
  if (g.telemetry.key == nullptr) return p + "/" + column_name(model, g, i);
  p += std::string("/") + g.telemetry.key;
  return g.repeat == ColumnRepeat::One ? p : p + "/" + std::to_string(i);
}

}  // namespace

std::span<const ColumnGroup> recording_groups() { return kGroups; }

int group_width(const Model& model, const ColumnGroup& group) { return repeat_count(model, group.repeat); }

std::vector<ColumnSpec> recording_schema(const Model& model) {
  std::vector<ColumnSpec> columns;
  for (const ColumnGroup& g : kGroups)
    for (int i = 0; i < repeat_count(model, g.repeat); ++i)
      columns.push_back({column_name(model, g, i), g.unit, g.description, telemetry_pointer(model, g, i)});
  return columns;
}

std::vector<std::string> recording_column_names(const Model& model) {
  std::vector<std::string> names;
  for (ColumnSpec& c : recording_schema(model)) names.push_back(std::move(c.name));
  return names;
}

void write_recording_row(const Model& model, const SessionData& d, std::span<double> row) {
  std::size_t c = 0;
  for (const ColumnGroup& g : kGroups) {
    const auto n = static_cast<std::size_t>(repeat_count(model, g.repeat));
    g.write(model, d, row.subspan(c, n));
    c += n;
  }
  assert(c == row.size());
}

}  // namespace graspd::engine
