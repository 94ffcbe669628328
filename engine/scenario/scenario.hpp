// Scenarios: how a session starts and what happens in it; and the summary of a finished run.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string_view>
#include <string>

#include "engine/loop/session.hpp"

namespace graspd::engine {

/// Which worlds a scenario runs in.
enum class ScenarioPhysics {
  Either,    ///< kinematic (the hand follows the plan) by default, or physical on request
  Physical,  ///< only with physics (the ODE world or a robot)
};

struct ScenarioInfo {
  const char* name;
  const char* description;
  ScenarioPhysics physics;
};

std::span<const ScenarioInfo> scenarios();
/// The scenario `name`, or nullptr.
const ScenarioInfo* find_scenario(std::string_view name);

/// The one rule for a session's physics (CLI, REST, client): the scenario decides when the
/// request says nothing (lift, track: physical; fig12, hold: kinematic); a request the scenario
/// allows is taken. Throws std::invalid_argument naming both for a conflict (lift without
/// physics) and listing the known scenarios for an unknown name.
bool session_physics(std::string_view scenario, std::optional<bool> requested_physics);

/// The setup of scenario `name` for the model's object `object` (index). Throws
/// std::invalid_argument naming an unknown scenario and listing the known ones.
SessionSetup make_setup(const Model& model, const std::string& name, const Params& params, int object,
                        std::uint64_t seed, double duration_s, bool physics = false);

/// The palm pose that puts the hand's grasp centre at `grasp_centre_world_m`, palm normal down
/// (world -z) and fingers along world +x.
Pose palm_pose_for_grasp_centre(const Model& model, const Vec3& grasp_centre_world_m);

/// Runs `data` until its setup's duration (free-running clock).
void run_to_end(const Model& model, SessionData& data);

/// Convergence and recovery figures computed from a recording and its events.
struct ConvergenceReport {
  double threshold = 1e-6;
  double initial_convergence_s = -1;  ///< time from start after which eps_contact stays below its threshold, -1: never
  double approach_merged_s = -1;      ///< time from start when the virtual object merged into the real one, -1: never
  struct Recovery {
    Event event;
    double eps_contact_before = 0, eps_grasp_before = 0;
    double eps_contact_peak = 0, eps_grasp_peak = 0, eps_grasp_low = 0;  ///< extremes until the next event
    double recovery_s = -1;  ///< from the event until eps_contact stays below threshold, -1: never
  };
  std::vector<Recovery> recoveries;  ///< one per ObjectJump / BeliefShift event
};
ConvergenceReport convergence_report(const SessionData& data, double threshold = 1e-6);

/// Thresholds of a physical grasp's success (issue 3: the object never touches the table after the
/// lift and ends within 1 cm of where it sat in the hand).
struct GraspCriteria {
  double max_drift_m = 0.01;           ///< the object ends within this of where it sat in the hand after the lift
  double lifted_share = 0.8;           ///< the object rose by at least this share of the lift height
  double min_touching_share = 0.95;    ///< track: all pads touch for this share of the held time
  double drift_settle_m = 0.001;       ///< a push has settled when the drift stays within this of its final value
  double estimate_tolerance_m = 0.002; ///< the estimate has recovered when its error stays below this
  double eps_contact_threshold = 1e-6; ///< eps_contact (true distances) recovered below this
};

/// Figures of a physical grasp from the recording and events: phases, lift, in-hand drift,
/// recovery after each push, contact and estimate quality while held.
struct GraspReport {
  double held_at_s = -1, lift_started_s = -1, carrying_from_s = -1;
  double lifted_m = 0;                     ///< object height at the end minus at the start
  bool touched_table_after_lift = false;
  double drift_final_m = 0, drift_max_m = 0;
  double all_touching_share = 0;           ///< of the held time (phase held and later)
  double eps_contact_mean = 0, eps_contact_max = 0, eps_contact_true_mean = 0, eps_contact_true_max = 0;
  double estimate_error_mean_m = 0;
  struct PushRecovery {
    double t_s = 0;
    Vec3 impulse_Ns = Vec3::Zero();
    double drift_before_m = 0, drift_peak_m = 0;
    double drift_settle_s = -1;            ///< -1: still moving at the end
    double estimate_error_peak_m = 0, estimate_recovery_s = -1;
    double eps_contact_true_peak = 0, eps_contact_true_recovery_s = -1;
    double eps_contact_peak = 0, eps_contact_recovery_s = -1;  ///< the planner's (against its distance targets)
    bool held = true;                      ///< the grasp phase stayed held or later
  };
  std::vector<PushRecovery> pushes;
  nlohmann::json criteria = nlohmann::json::object();  ///< name -> met
  bool success = false;
};
GraspReport grasp_report(const SessionData& data, const GraspCriteria& criteria = {});

/// The summary JSON of a run: scenario, object, final values, events, convergence, success.
nlohmann::json run_summary(const Model& model, const SessionData& data);

}  // namespace graspd::engine
