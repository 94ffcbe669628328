// The state of a session at one tick, as the server publishes it: sized once per model (the
// vectors are allocated by `make_snapshot`), then filled in place every tick without allocation.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "engine/loop/session.hpp"

namespace graspd::engine {

/// A pose as position (m) and unit quaternion (w, x, y, z).
struct PoseValues {
  std::array<double, 3> position_m{};
  std::array<double, 4> quaternion_wxyz{1, 0, 0, 0};
};

/// Lateness of the loop's ticks against their absolute deadlines.
struct LoopTiming {
  std::int64_t ticks = 0;              ///< loop periods run
  std::int64_t missed_ticks = 0;       ///< periods that started more than one period late
  std::int64_t max_consecutive_missed = 0;
  std::int64_t consecutive_missed = 0;
  double lateness_p50_s = 0, lateness_p99_s = 0, lateness_max_s = 0;
  double tick_cost_mean_s = 0;         ///< mean wall time of one session tick
};

struct Snapshot {
  double t_s = 0;
  std::int64_t tick = 0;
  std::int64_t wall_ns = 0;  ///< steady_clock time when the snapshot was filled
  bool paused = false;
  double time_scale = 1;
  /// This tick's row of the recording (recording_schema order): the evaluation, contact distances,
  /// ...; the telemetry frame takes the columns it carries from here (ColumnGroup::telemetry).
  std::vector<double> columns;
  std::vector<double> theta_rad;                ///< finger joints as displayed, HandModel::finger_dofs order
  PoseValues world_T_palm, world_T_object_true, world_T_object_estimate, grasp_target;
  std::vector<PoseValues> world_T_link;         ///< every robot link (hand subtree from the planner's FK)
  /// Pad contact state and measured normal force (N), from the tactile sensors of a physical
  /// session; zeros (and pads_provided false) without physics.
  std::vector<std::uint8_t> pad_touching;
  std::vector<double> pad_force_N;
  bool pads_provided = false;
  bool drag_active = false;
  std::array<double, 3> drag_target_world_m{};
  std::array<double, 3> drag_force_N{};
  std::array<double, 3> disturbance_force_N{};
  std::size_t disturbance_count = 0;
  std::array<double, kStageCount> stage_last_s{};
  std::array<double, kStageCount> stage_total_s{};
  std::size_t events_dropped = 0;
  LoopTiming loop;
  /// The driver's safety layer (physical sessions; `driver_present` false without physics).
  bool driver_present = false;
  bool driver_hardware = false;
  SafetyState safety_state = SafetyState::Unconfigured;
  SafetyFault safety_fault = SafetyFault::None;
  std::int64_t safety_trips = 0;
  std::array<std::int64_t, kLimitKindCount> limit_hits{};  ///< LimitKind order
  int watchdog_bad_cycles = 0;
  double driver_state_age_s = 0;
  /// The session's parameters and scenario, as of `params_version` (SessionData::params_version):
  /// copied only when the version moved, so the server reads them without a copy of its own.
  std::uint64_t params_version = ~std::uint64_t{0};
  Params params;
  std::array<char, 32> scenario{};  ///< NUL-terminated (cut to 31 bytes)
};

/// A snapshot sized for `model`.
Snapshot make_snapshot(const Model& model);

/// Copies the session's state into `out` (sized by make_snapshot for the same model). No allocation.
/// `recorded_row`, when not empty, is the recording's row of the session's current state (the
/// record stage's, this tick): it is copied instead of written again.
void fill_snapshot(const Model& model, const SessionData& data, Snapshot& out, std::span<const double> recorded_row = {});

PoseValues pose_values(const Pose& pose);

}  // namespace graspd::engine
