#include "engine/scenario/scenario.hpp"

#include "engine/grasp/quality.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

namespace graspd::engine {
namespace {

constexpr std::array kScenarios = {
    ScenarioInfo{"fig12",
                 "the paper's Fig. 12: approach from >= 20 cm through the virtual object, the object jumps 3 cm "
                 "sideways at 2 s, a new estimate shifts the believed pose by 5 mm at 4 s",
                 ScenarioPhysics::Either},
    ScenarioInfo{"lift",
                 "physics: the object rests on the table, the hand approaches from >= 20 cm through the virtual object, "
                 "grasps, lifts it 10 cm and holds it; a push impulse hits the held object at 3.5 s",
                 ScenarioPhysics::Physical},
    ScenarioInfo{"track",
                 "physics: the hand grasps the object on the table, then the drag spring pulls it along a circle "
                 "(radius 5 cm, 0.1 m/s) while the hand keeps its grasp",
                 ScenarioPhysics::Physical},
    ScenarioInfo{"hold", "the hand starts around the object and keeps its grasp; nothing happens", ScenarioPhysics::Either},
};

/// Offset of the hand's grasp centre from the object at the start of an approach.
const Vec3 kApproachOffset_m{-0.15, 0.0, 0.20};

/// The lift's push (N s): the signed impulse along scenario.push_direction_deg in the xy plane;
/// exact on the axes, so that the default (90 deg) gives (0, impulse, 0) to the last bit.
Vec3 push_impulse_Ns(const Params& p) {
  const double quarter_turns = p.scenario_push_direction_deg / 90.0;
  if (quarter_turns == std::round(quarter_turns)) {
    const int q = ((static_cast<int>(quarter_turns) % 4) + 4) % 4;
    constexpr double kCos[4] = {1, 0, -1, 0}, kSin[4] = {0, 1, 0, -1};
    return Vec3(p.scenario_push_impulse_Ns * kCos[q], p.scenario_push_impulse_Ns * kSin[q], 0.0);
  }
  const double a = p.scenario_push_direction_deg * M_PI / 180.0;
  return Vec3(p.scenario_push_impulse_Ns * std::cos(a), p.scenario_push_impulse_Ns * std::sin(a), 0.0);
}

}  // namespace

std::span<const ScenarioInfo> scenarios() { return kScenarios; }

const ScenarioInfo* find_scenario(std::string_view name) {
  for (const ScenarioInfo& s : kScenarios)
    if (name == s.name) return &s;
  return nullptr;
}

bool session_physics(std::string_view scenario, std::optional<bool> requested) {
  const ScenarioInfo* info = find_scenario(scenario);
  if (info == nullptr) {
    std::string known;
    for (const ScenarioInfo& s : kScenarios) known += (known.empty() ? "" : ", ") + std::string(s.name);
    throw std::invalid_argument("unknown scenario '" + std::string(scenario) + "' (known: " + known + ")");
  }
  const bool physical_only = info->physics == ScenarioPhysics::Physical;
  if (!requested) return physical_only;
  if (physical_only && !*requested)
    throw std::invalid_argument("scenario '" + std::string(scenario) + "' needs physics ode, and physics none was requested");
  return *requested;
}

Pose palm_pose_for_grasp_centre(const Model& model, const Vec3& grasp_centre_world_m) {
  Pose palm;
  palm.rotation = Eigen::AngleAxisd(M_PI, Vec3::UnitX()).toRotationMatrix();  // normal down, fingers +x
  palm.translation_m = grasp_centre_world_m - palm.rotation * model.hand.grasp_centre_palm_m;
  return palm;
}

SessionSetup make_setup(const Model& model, const std::string& name, const Params& params, int object,
                        std::uint64_t seed, double duration_s, bool physics) {
  if (object < 0 || object >= static_cast<int>(model.objects.size()))
    throw std::invalid_argument("object index out of range");
  SessionSetup s;
  s.remake = &make_setup;
  s.scenario = name;
  s.params = params;
  s.object = object;
  s.seed = seed;
  s.duration_s = duration_s;
  s.physics = physics;
  s.world_T_object = model.world_T_object_start;
  if (physics) {
    // Resting on the table: the lowest point of the object at the table top.
    const ObjectModel& o = model.objects[static_cast<size_t>(object)];
    // For a convex shape the point nearest to one far below is its lowest point.
    const double lowest = -nearest_surface_point(o.shape, Vec3(0, 0, -10.0)).point_m.z();
    s.world_T_object.translation_m.z() = model.table.height_m + lowest + 1e-4;
  }
  s.theta_rad = Eigen::Map<const Eigen::VectorXd>(model.hand.home_finger_rad.data(),
                                                  static_cast<Eigen::Index>(model.hand.home_finger_rad.size()));
  const Vec3 object_centre = s.world_T_object.translation_m;
  if (name == "fig12") {
    s.world_T_palm = palm_pose_for_grasp_centre(model, object_centre + kApproachOffset_m);
    s.virtual_approach = true;
    s.script.push_back({params.fig12_jump_time_s, EventType::ObjectJump, Vec3(0.0, params.fig12_jump_m, 0.0)});
    s.script.push_back({params.fig12_belief_time_s, EventType::BeliefShift, Vec3(params.fig12_belief_shift_m, 0.0, 0.0)});
    std::sort(s.script.begin(), s.script.end(), [](const auto& a, const auto& b) { return a.t_s < b.t_s; });
  } else if (name == "lift" || name == "track") {
    if (!physics) throw std::invalid_argument("scenario '" + name + "' needs physics (--physics ode)");
    // A real arm turns the palm slowly near an object on a table: a tilted palm sweeps the fingers
    // into the table and shoves the object.
    s.params.max_palm_rate_rad_s = std::min(s.params.max_palm_rate_rad_s, params.scenario_palm_rate_rad_s);
    s.world_T_palm = palm_pose_for_grasp_centre(model, object_centre + kApproachOffset_m);  // the arm's home replaces it
    s.virtual_approach = true;
    s.hooks.hold_before_s = params.scenario_hold_before_s;
    if (name == "lift") {
      // The lift is a motion of the held object (and so of the palm), after the hold.
      s.hooks.held_motion.displacement_m = Vec3(0.0, 0.0, params.scenario_lift_height_m);
      s.hooks.held_motion.duration_s = params.scenario_lift_duration_s;
      if (params.scenario_push_impulse_Ns != 0.0)
        s.script.push_back({params.scenario_push_time_s, EventType::PushApplied, push_impulse_Ns(params)});
    } else {
      // Track: once held, the drag spring pulls the object along a horizontal circle.
      s.hooks.drag_path.radius_m = params.scenario_track_radius_m;
      s.hooks.drag_path.speed_m_s = params.scenario_track_speed_m_s;
      // The spring pulls with a few newtons (400/s^2 per kg over the few centimetres the object
      // lags its target): the stiff arm would hold the object against it; the compliant hold goes along.
      s.params.grip_yield_gain_per_s = std::max(s.params.grip_yield_gain_per_s, params.scenario_track_yield_gain_per_s);
    }
  } else if (name == "hold") {
    s.world_T_palm = palm_pose_for_grasp_centre(model, object_centre);
    s.virtual_approach = false;
  } else {
    std::string names;
    for (const ScenarioInfo& info : kScenarios) names += (names.empty() ? "" : ", ") + std::string(info.name);
    throw std::invalid_argument("unknown scenario '" + name + "' (known: " + names + ")");
  }
  return s;
}

void run_to_end(const Model& model, SessionData& data) {
  const auto ticks = static_cast<std::int64_t>(std::llround(data.setup.duration_s / data.params.dt_s));
  while (data.tick < ticks) step_session(model, data);
}

ConvergenceReport convergence_report(const SessionData& data, double threshold) {
  ConvergenceReport report;
  report.threshold = threshold;
  const Recording& rec = data.recording;
  const int t_col = rec.column("t"), c_col = rec.column("eps_contact"), g_col = rec.column("eps_grasp"),
            a_col = rec.column("approach");
  const std::size_t n = rec.size();
  if (n == 0) return report;

  // Disturbances split the run into windows; in each, find when eps_contact settles below threshold.
  std::vector<const Event*> disturbances;
  for (const Event& e : data.events)
    if (e.type == EventType::ObjectJump || e.type == EventType::BeliefShift) disturbances.push_back(&e);
  auto settle_time = [&](double from_s, double to_s, bool require_merged) {
    double settled = -1.0;
    for (std::size_t r = 0; r < n; ++r) {
      const double t = rec.at(r, t_col);
      if (t < from_s || t >= to_s) continue;
      const bool below = rec.at(r, c_col) < threshold && (!require_merged || rec.at(r, a_col) == 0.0);
      if (!below) settled = -1.0;
      else if (settled < 0.0) settled = t;
    }
    return settled;
  };
  const double end_s = rec.at(n - 1, t_col) + 1e-9;
  const double first_end = disturbances.empty() ? end_s : disturbances.front()->t_s;
  // The first time eps_contact stays below its threshold (the hand may converge on the virtual
  // object before it merges: that counts), and, apart, when the approach merged.
  const double first = settle_time(rec.at(0, t_col), first_end, false);
  report.initial_convergence_s = first < 0 ? -1 : first - rec.at(0, t_col);
  for (std::size_t r = 0; r < n && report.approach_merged_s < 0; ++r)
    if (rec.at(r, a_col) == 0.0) report.approach_merged_s = rec.at(r, t_col) - rec.at(0, t_col);

  for (std::size_t i = 0; i < disturbances.size(); ++i) {
    const Event& e = *disturbances[i];
    const double to_s = i + 1 < disturbances.size() ? disturbances[i + 1]->t_s : end_s;
    ConvergenceReport::Recovery r;
    r.event = e;
    for (std::size_t row = 0; row < n; ++row) {
      const double t = rec.at(row, t_col);
      if (t < e.t_s - 1e-9) {
        r.eps_contact_before = rec.at(row, c_col);
        r.eps_grasp_before = rec.at(row, g_col);
      } else if (t < to_s) {
        const bool first = r.eps_grasp_peak == 0.0 && r.eps_grasp_low == 0.0;
        r.eps_contact_peak = std::max(r.eps_contact_peak, rec.at(row, c_col));
        r.eps_grasp_peak = first ? rec.at(row, g_col) : std::max(r.eps_grasp_peak, rec.at(row, g_col));
        r.eps_grasp_low = first ? rec.at(row, g_col) : std::min(r.eps_grasp_low, rec.at(row, g_col));
      }
    }
    const double settled = settle_time(e.t_s, to_s, false);
    r.recovery_s = settled < 0 ? -1 : settled - e.t_s;
    report.recoveries.push_back(r);
  }
  return report;
}

namespace {

/// Phase times, the share of the held time with every pad touching, and the contact and estimate
/// figures while held.
void held_figures(const SessionData& data, GraspReport& g) {
  const Recording& rec = data.recording;
  const std::size_t n = rec.size();
  const int t_col = rec.column("t"), phase_col = rec.column("phase"), drift_col = rec.column("in_hand_drift_m"),
            est_col = rec.column("est_error_m"), ct_col = rec.column("eps_contact_true"), c_col = rec.column("eps_contact");
  std::vector<int> force_cols;
  for (std::size_t c = 0; c < rec.column_count(); ++c)
    if (rec.columns()[c].rfind("f_", 0) == 0) force_cols.push_back(static_cast<int>(c));
  const double threshold = data.params.tactile_threshold_N;
  double held_rows = 0, touching_rows = 0, c_sum = 0, ct_sum = 0, est_sum = 0;
  for (std::size_t r = 0; r < n; ++r) {
    const double t = rec.at(r, t_col);
    const auto phase = static_cast<GraspPhase>(static_cast<int>(rec.at(r, phase_col)));
    if (phase >= GraspPhase::Held && g.held_at_s < 0) g.held_at_s = t;
    if (phase >= GraspPhase::Lifting && g.lift_started_s < 0) g.lift_started_s = t;
    if (phase == GraspPhase::Carrying && g.carrying_from_s < 0) g.carrying_from_s = t;
    if (phase == GraspPhase::Carrying) g.drift_max_m = std::max(g.drift_max_m, rec.at(r, drift_col));
    if (phase < GraspPhase::Held) continue;
    held_rows += 1;
    bool all = true;
    for (int c : force_cols) all = all && rec.at(r, c) > threshold;
    touching_rows += all ? 1 : 0;
    c_sum += rec.at(r, c_col);
    ct_sum += rec.at(r, ct_col);
    est_sum += rec.at(r, est_col);
    g.eps_contact_max = std::max(g.eps_contact_max, rec.at(r, c_col));
    g.eps_contact_true_max = std::max(g.eps_contact_true_max, rec.at(r, ct_col));
  }
  if (held_rows > 0) {
    g.all_touching_share = touching_rows / held_rows;
    g.eps_contact_mean = c_sum / held_rows;
    g.eps_contact_true_mean = ct_sum / held_rows;
    g.estimate_error_mean_m = est_sum / held_rows;
  }
}

/// After the push `e`: peaks, and when each figure settles for good; false when the recording
/// has no row after it.
bool push_recovery(const SessionData& data, const GraspCriteria& criteria, const Event& e, GraspReport::PushRecovery& p) {
  const Recording& rec = data.recording;
  const std::size_t n = rec.size();
  const int t_col = rec.column("t"), phase_col = rec.column("phase"), drift_col = rec.column("in_hand_drift_m"),
            est_col = rec.column("est_error_m"), ct_col = rec.column("eps_contact_true"), c_col = rec.column("eps_contact");
  p.t_s = e.t_s;
  p.impulse_Ns = Vec3(e.values[0], e.values[1], e.values[2]);
  const double drift_end = rec.at(n - 1, drift_col);
  double drift_last_out = -1, est_last_out = -1, ct_last_out = -1, c_last_out = -1;
  bool seen = false;
  p.held = true;
  for (std::size_t r = 0; r < n; ++r) {
    const double t = rec.at(r, t_col);
    if (t < e.t_s - 1e-9) {
      p.drift_before_m = rec.at(r, drift_col);
      continue;
    }
    seen = true;
    const double drift = rec.at(r, drift_col), est = rec.at(r, est_col), ct = rec.at(r, ct_col);
    p.drift_peak_m = std::max(p.drift_peak_m, drift);
    p.estimate_error_peak_m = std::max(p.estimate_error_peak_m, est);
    p.eps_contact_true_peak = std::max(p.eps_contact_true_peak, ct);
    if (std::abs(drift - drift_end) > criteria.drift_settle_m) drift_last_out = t;
    if (est > criteria.estimate_tolerance_m) est_last_out = t;
    if (ct > criteria.eps_contact_threshold) ct_last_out = t;
    p.eps_contact_peak = std::max(p.eps_contact_peak, rec.at(r, c_col));
    if (rec.at(r, c_col) > criteria.eps_contact_threshold) c_last_out = t;
    if (static_cast<int>(rec.at(r, phase_col)) < static_cast<int>(GraspPhase::Held)) p.held = false;
  }
  if (!seen) return false;
  const double end = rec.at(n - 1, t_col);
  auto settle = [&](double last_out) { return last_out < 0 ? 0.0 : (last_out >= end - 1e-9 ? -1.0 : last_out - e.t_s + data.params.dt_s); };
  p.drift_settle_s = settle(drift_last_out);
  p.estimate_recovery_s = settle(est_last_out);
  p.eps_contact_true_recovery_s = settle(ct_last_out);
  p.eps_contact_recovery_s = settle(c_last_out);
  return true;
}

/// The scenario's named success criteria, and success when all are met.
void grasp_criteria(const SessionData& data, const GraspCriteria& criteria, GraspReport& g) {
  nlohmann::json& c = g.criteria;
  const SessionSetup& s = data.setup;
  if (s.hooks.held_motion.active()) {
    c["lifted"] = g.carrying_from_s >= 0 && g.lifted_m >= criteria.lifted_share * s.hooks.held_motion.displacement_m.z();
    c["never_touched_table_after_lift"] = g.carrying_from_s >= 0 && !g.touched_table_after_lift;
    c["ends_within_drift"] = g.carrying_from_s >= 0 && g.drift_final_m <= criteria.max_drift_m;
  } else if (s.hooks.drag_path.active()) {
    c["held"] = g.held_at_s >= 0;
    c["kept_touching"] = g.held_at_s >= 0 && g.all_touching_share >= criteria.min_touching_share;
  } else {
    c["held"] = g.held_at_s >= 0;
  }
  g.success = true;
  for (const auto& [name, ok] : c.items()) g.success = g.success && ok.get<bool>();
}

}  // namespace

GraspReport grasp_report(const SessionData& data, const GraspCriteria& criteria) {
  GraspReport g;
  const Recording& rec = data.recording;
  const std::size_t n = rec.size();
  if (n == 0) return g;
  held_figures(data, g);
  g.lifted_m = rec.at(n - 1, rec.column("obj_z")) - data.setup.world_T_object.translation_m.z();
  g.touched_table_after_lift = data.touched_table_after_lift;
  g.drift_final_m = rec.at(n - 1, rec.column("in_hand_drift_m"));
  for (const Event& e : data.events) {
    if (e.type != EventType::PushApplied && e.type != EventType::Impulse) continue;
    GraspReport::PushRecovery p;
    if (push_recovery(data, criteria, e, p)) g.pushes.push_back(p);
  }
  grasp_criteria(data, criteria, g);
  return g;
}

namespace {

using nlohmann::json;

json time_or_null(double t) { return t < 0 ? json(nullptr) : json(t); }

/// The convergence section; `success` becomes whether the initial convergence and every recovery
/// were fast enough (1.5 s, 0.5 s).
json convergence_json(const SessionData& data, bool& success) {
  const ConvergenceReport report = convergence_report(data);
  json conv;
  conv["threshold"] = report.threshold;
  conv["initial_s"] = time_or_null(report.initial_convergence_s);
  conv["approach_merged_s"] = time_or_null(report.approach_merged_s);
  json recoveries = json::array();
  success = report.initial_convergence_s >= 0 && report.initial_convergence_s <= 1.5;
  for (const auto& r : report.recoveries) {
    recoveries.push_back({{"event", event_name(r.event.type)},
                          {"t", r.event.t_s},
                          {"eps_contact_before", r.eps_contact_before},
                          {"eps_contact_peak", r.eps_contact_peak},
                          {"eps_grasp_before", r.eps_grasp_before},
                          {"eps_grasp_peak", r.eps_grasp_peak},
                          {"eps_grasp_low", r.eps_grasp_low},
                          {"recovery_s", time_or_null(r.recovery_s)}});
    success = success && r.recovery_s >= 0 && r.recovery_s <= 0.5;
  }
  conv["recoveries"] = recoveries;
  return conv;
}

/// The classic quality measures of the final grasp (docs/grasp-math.md section 6): the planner's
/// contacts against what it grasps, and the true contacts against the true object.
json quality_json(const Model& model, const SessionData& data) {
  const Params& p = data.params;
  const FrictionModel friction{p.quality_friction, static_cast<int>(p.quality_cone_edges), p.quality_torsion_m,
                               p.quality_linf > 0.5};
  const double rho = model.objects[static_cast<std::size_t>(data.setup.object)].rho_m;
  auto figures = [&friction](const GraspQuality& q) {
    // The L-infinity epsilon only when asked for (quality.linf): null, not 0, when not computed.
    const json linf = friction.linf ? json(q.epsilon_linf) : json(nullptr);
    return json{{"epsilon_l1", q.epsilon_l1},   {"epsilon_linf", linf}, {"volume", q.volume},
                {"force_closure", q.force_closure}, {"net_wrench_residual", q.net_wrench_residual},
                {"wrench_rank", q.wrench_rank}};
  };
  json j = figures(grasp_quality(data.planner.contacts, data.grasp_target.translation_m, rho, friction));
  j["true"] = figures(grasp_quality(data.truth_contacts, data.world_T_object_true.translation_m, rho, friction));
  j["friction"] = p.quality_friction;
  j["cone_edges"] = friction.cone_edges;
  j["torsion_m"] = p.quality_torsion_m;
  return j;
}

json push_json(const GraspReport::PushRecovery& r) {
  return {{"t", r.t_s},
          {"impulse_Ns", {r.impulse_Ns.x(), r.impulse_Ns.y(), r.impulse_Ns.z()}},
          {"drift_before_m", r.drift_before_m},
          {"drift_peak_m", r.drift_peak_m},
          {"drift_settle_s", time_or_null(r.drift_settle_s)},
          {"estimate_error_peak_m", r.estimate_error_peak_m},
          {"estimate_recovery_s", time_or_null(r.estimate_recovery_s)},
          {"eps_contact_true_peak", r.eps_contact_true_peak},
          {"eps_contact_true_recovery_s", time_or_null(r.eps_contact_true_recovery_s)},
          {"eps_contact_peak", r.eps_contact_peak},
          {"eps_contact_recovery_s", time_or_null(r.eps_contact_recovery_s)},
          {"held", r.held}};
}

/// The grasp section of a physical run.
json grasp_json(const SessionData& data, const GraspReport& g) {
  json grasp;
  grasp["final_phase"] = phase_name(data.grasp.phase);
  grasp["held_at_s"] = time_or_null(g.held_at_s);
  grasp["lift_started_s"] = time_or_null(g.lift_started_s);
  grasp["carrying_from_s"] = time_or_null(g.carrying_from_s);
  grasp["lifted_m"] = g.lifted_m;
  grasp["touched_table_after_lift"] = g.touched_table_after_lift;
  grasp["in_hand_drift_final_m"] = g.drift_final_m;
  grasp["in_hand_drift_max_m"] = g.drift_max_m;
  grasp["all_pads_touching_share"] = g.all_touching_share;
  grasp["eps_contact_mean"] = g.eps_contact_mean;
  grasp["eps_contact_max"] = g.eps_contact_max;
  grasp["eps_contact_true_mean"] = g.eps_contact_true_mean;
  grasp["eps_contact_true_max"] = g.eps_contact_true_max;
  grasp["estimate_error_mean_m"] = g.estimate_error_mean_m;
  grasp["vision_frames"] = data.vision_frames;
  grasp["vision_rejected"] = data.vision_rejected;
  json pushes = json::array();
  for (const auto& r : g.pushes) pushes.push_back(push_json(r));
  grasp["pushes"] = pushes;
  grasp["success"] = g.success;
  grasp["criteria"] = g.criteria;
  return grasp;
}

json feasibility_json(const GraspFeasibility& f, bool refused) {
  return {{"feasible", f.feasible},
          {"refused", refused},
          {"code", f.code},
          {"reason", f.reason},
          {"object_width_m", f.object_width_m},
          {"object_height_m", f.object_height_m},
          {"hand_span_max_m", f.hand.span_max_m},
          {"hand_span_min_m", f.hand.span_min_m},
          {"object_distance_m", f.object_distance_m},
          {"arm_reach_m", f.hand.arm_reach_m},
          {"weight_N", f.weight_N},
          {"hold_capacity_N", f.hold_capacity_N}};
}

}  // namespace

nlohmann::json run_summary(const Model& model, const SessionData& data) {
  json j;
  j["scenario"] = data.setup.scenario;
  j["object"] = model.objects[static_cast<std::size_t>(data.setup.object)].name;
  j["seed"] = data.setup.seed;
  j["duration_s"] = data.t_s;
  j["ticks"] = data.tick;
  const Recording& rec = data.recording;
  json final_values = json::object();
  if (rec.size() > 0) {
    const auto last = rec.row(rec.size() - 1);
    for (std::size_t c = 0; c < rec.column_count(); ++c) final_values[rec.columns()[c]] = last[c];
  }
  j["final"] = final_values;
  json events = json::array();
  for (const Event& e : data.events)
    events.push_back({{"t", e.t_s}, {"type", event_name(e.type)}, {"values", e.values}});
  j["events"] = events;
  j["events_dropped"] = data.events_dropped;
  j["quality"] = quality_json(model, data);
  bool success = false;
  j["convergence"] = convergence_json(data, success);
  if (data.setup.physics) {
    const GraspReport g = grasp_report(data);
    j["grasp"] = grasp_json(data, g);
    success = g.success;
  }
  if (data.setup.physics) j["feasibility"] = feasibility_json(data.feasibility, data.grasp_refused);
  // A lost object, or a summary that lost events, is no success.
  j["object_lost"] = data.object_lost;
  j["success"] = success && !data.object_lost && data.events_dropped == 0;
  json timing = json::object();
  for (int s = 0; s < kStageCount; ++s)
    timing[stage_name(s)] = data.tick > 0 ? data.timing.total_s[s] / static_cast<double>(data.tick) * 1e6 : 0.0;
  j["stage_mean_us"] = timing;
  j["warnings"] = model.warnings;
  return j;
}

}  // namespace graspd::engine
