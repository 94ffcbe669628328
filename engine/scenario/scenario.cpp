#include "engine/scenario/scenario.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

namespace graspd::engine {
namespace {

constexpr std::array kScenarios = {
    ScenarioInfo{"fig12",
                 "the paper's Fig. 12: approach from >= 20 cm through the virtual object, the object jumps 3 cm "
                 "sideways at 2 s, a new estimate shifts the believed pose by 5 mm at 4 s"},
    ScenarioInfo{"lift",
                 "physics: the object rests on the table, the hand approaches from >= 20 cm through the virtual object, "
                 "grasps, lifts it 10 cm and holds it; a push impulse hits the held object at 3.5 s"},
    ScenarioInfo{"track",
                 "physics: the hand grasps the object on the table, then the drag spring pulls it along a circle "
                 "(radius 5 cm, 0.1 m/s) while the hand keeps its grasp"},
    ScenarioInfo{"hold", "the hand starts around the object and keeps its grasp; nothing happens"},
};

/// Offset of the hand's grasp centre from the object at the start of an approach.
const Vec3 kApproachOffset_m{-0.15, 0.0, 0.20};

}  // namespace

std::span<const ScenarioInfo> scenarios() { return kScenarios; }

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
    s.world_T_palm = palm_pose_for_grasp_centre(model, object_centre + kApproachOffset_m);  // the arm's home replaces it
    s.virtual_approach = true;
    if (name == "lift") {
      s.lift_height_m = 0.10;
      s.lift_duration_s = 1.0;
      s.script.push_back({3.5, EventType::PushApplied, Vec3(0.0, 0.04, 0.0)});
    } else {
      s.track_radius_m = 0.05;
      s.track_speed_m_s = 0.1;
      s.params.grip_force_N = std::min(s.params.grip_force_N, 1.0);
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
  const double first = settle_time(rec.at(0, t_col), first_end, true);
  report.initial_convergence_s = first < 0 ? -1 : first - rec.at(0, t_col);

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

nlohmann::json run_summary(const Model& model, const SessionData& data) {
  using nlohmann::json;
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

  const ConvergenceReport report = convergence_report(data);
  json conv;
  conv["threshold"] = report.threshold;
  conv["initial_s"] = report.initial_convergence_s < 0 ? json(nullptr) : json(report.initial_convergence_s);
  json recoveries = json::array();
  bool success = report.initial_convergence_s >= 0 && report.initial_convergence_s <= 1.5;
  for (const auto& r : report.recoveries) {
    recoveries.push_back({{"event", event_name(r.event.type)},
                          {"t", r.event.t_s},
                          {"eps_contact_before", r.eps_contact_before},
                          {"eps_contact_peak", r.eps_contact_peak},
                          {"eps_grasp_before", r.eps_grasp_before},
                          {"eps_grasp_peak", r.eps_grasp_peak},
                          {"eps_grasp_low", r.eps_grasp_low},
                          {"recovery_s", r.recovery_s < 0 ? json(nullptr) : json(r.recovery_s)}});
    success = success && r.recovery_s >= 0 && r.recovery_s <= 0.5;
  }
  conv["recoveries"] = recoveries;
  j["convergence"] = conv;
  j["success"] = success;
  json timing = json::object();
  for (int s = 0; s < kStageCount; ++s)
    timing[stage_name(s)] = data.tick > 0 ? data.timing.total_s[s] / static_cast<double>(data.tick) * 1e6 : 0.0;
  j["stage_mean_us"] = timing;
  j["warnings"] = model.warnings;
  return j;
}

}  // namespace graspd::engine
