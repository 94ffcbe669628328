// Scenarios: how a session starts and what happens in it; and the summary of a finished run.
#pragma once

#include <nlohmann/json.hpp>
#include <span>
#include <string>

#include "engine/loop/session.hpp"

namespace graspd::engine {

struct ScenarioInfo {
  const char* name;
  const char* description;
};

std::span<const ScenarioInfo> scenarios();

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
  double initial_convergence_s = -1;  ///< time from start after which eps_contact stays below (merged), -1: never
  struct Recovery {
    Event event;
    double eps_contact_before = 0, eps_grasp_before = 0;
    double eps_contact_peak = 0, eps_grasp_peak = 0, eps_grasp_low = 0;  ///< extremes until the next event
    double recovery_s = -1;  ///< from the event until eps_contact stays below threshold, -1: never
  };
  std::vector<Recovery> recoveries;  ///< one per ObjectJump / BeliefShift event
};
ConvergenceReport convergence_report(const SessionData& data, double threshold = 1e-6);

/// The summary JSON of a run: scenario, object, final values, events, convergence, success.
nlohmann::json run_summary(const Model& model, const SessionData& data);

}  // namespace graspd::engine
