// The wrench margin: a smooth, sign-aware stand-in for the Ferrari-Canny epsilon that the
// null-space term can climb (docs/grasp-math.md section 5b). The L1 grasp wrench space is the hull
// of every contact's friction cone at unit normal force; its support in a wrench direction u is
// the largest u.w it holds, and the Ferrari-Canny epsilon is the smallest support over all unit u.
// The margin is that minimum over a fixed set of 72 directions of the object frame (the 12 signed
// axes of force and moment and the 60 signed diagonals of two of them) and one tracked direction,
// taken as a soft minimum; the support of each direction is a soft maximum over the contacts. The
// fixed set alone misses the weak direction of many grasps (a four-finger grasp of a capsule: 0.30
// sampled against an epsilon of 0.028, whose weak direction mixes a force and a moment on four
// axes), so the planner tracks the direction of least support: each tick a few steps of descent on
// the unit sphere from where it was, or from the lowest fixed direction when that holds less
// (`track_margin_direction`). Within one evaluation the tracked direction is a constant, so the
// margin's partials are exact. The margin is negative when a direction holds nothing (no force
// closure); its hard minimum over the directions is an upper bound of the exact epsilon, and the
// soft forms lie below it by at most softness * ln 73 (directions) and above it by softness * ln
// m_c (contacts).
#pragma once

#include <Eigen/Core>

#include "engine/grasp/contact.hpp"
#include "engine/math/se3.hpp"

namespace graspd::engine {

/// Cones and smoothing of the margin.
struct MarginModel {
  double mu = 0.5;           ///< Coulomb coefficient of the (circular) cones
  double torsion_m = 0.0;    ///< soft-finger torsion (moment per newton of normal force)
  double softness = 0.01;    ///< temperature of the soft minimum over directions (dimensionless wrench)
};

struct WrenchMargin {
  double margin = 0;   ///< soft minimum over the directions of the hull's support (dimensionless)
  double hard_min = 0; ///< the smallest support itself
};

/// d margin by the contact quantities (world frame), added into the given columns (3 x m_c).
struct MarginPartials {
  Eigen::Matrix3Xd* object_normal = nullptr;
  Eigen::Matrix3Xd* object_point = nullptr;
  double scale = 1.0;  ///< the partials are multiplied by this (d term / d margin)
};

/// The margin of the contacts' cones about `world_T_object`'s origin, torques over rho_m. With
/// `partials`, adds scale * d margin / d n_k and d o_k. No allocation.
/// `tracked_object` is the tracked direction in the object frame (unit; zero: none).
WrenchMargin wrench_margin(const ContactState& contacts, const Pose& world_T_object, double rho_m,
                           const MarginModel& model, const Vec6& tracked_object, const MarginPartials* partials = nullptr);

/// How the tracked direction moves each tick.
struct MarginTracking {
  int steps = 3;      ///< backtracking descent steps a tick, for the tracked direction and each explorer
  int explorers = 0;  ///< descents from other fixed directions kept beside it (at most kMarginExplorers)
};

/// The most explorers the tracker keeps.
inline constexpr int kMarginExplorers = 3;
using MarginExplorers = Eigen::Matrix<double, 6, kMarginExplorers>;

/// The tracker's state, per session (object frame; zero: not yet tracked).
struct MarginTrackerState {
  Vec6& direction;              ///< the tracked direction, the margin's 73rd
  MarginExplorers& explorers;   ///< zero columns: not started
  int& tick;                    ///< ticks since the start (explorer restarts)
};

/// Moves the tracked direction towards the direction of least support of the contacts' wrench
/// hull: to the lowest fixed direction when that holds less, then `tracking.steps` steps of
/// backtracking descent on the unit sphere. The support has local minima on the sphere (a
/// polytope's support is locally least towards each of its facets, not only the nearest), so
/// `tracking.explorers` more descents run beside it (multi-start): each restarts every
/// kMarginExplorerLife ticks from a fixed direction, the 2nd to 13th lowest in turn, descends
/// `tracking.steps` steps a tick, and becomes the tracked direction when it holds less. Only the
/// tracked direction enters the margin, so it moves only down while the contacts stand still.
/// Deterministic, no allocation.
void track_margin_direction(const ContactState& contacts, const Pose& world_T_object, double rho_m,
                            const MarginModel& model, const MarginTracking& tracking, const MarginTrackerState& state);

/// Ticks an explorer descends before it restarts from another fixed direction.
inline constexpr int kMarginExplorerLife = 8;

}  // namespace graspd::engine
