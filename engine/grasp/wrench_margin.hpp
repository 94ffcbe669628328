// The wrench margin: a smooth, sign-aware stand-in for the Ferrari-Canny epsilon that the
// null-space term can climb (docs/grasp-math.md section 5b). The L1 grasp wrench space is the hull
// of every contact's friction cone at unit normal force; its support in a wrench direction u is
// the largest u.w it holds, and the Ferrari-Canny epsilon is the smallest support over all unit u.
// The margin is that minimum over a fixed set of 72 directions of the object frame (the 12 signed
// axes of force and moment and the 60 signed diagonals of two of them), taken as a soft minimum.
// It is negative when a sampled direction holds nothing (no force closure). The hard minimum over
// the directions is an upper bound of the exact epsilon (the minimum over all of them); the soft
// minimum lies below it by at most softness * ln 72.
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
WrenchMargin wrench_margin(const ContactState& contacts, const Pose& world_T_object, double rho_m,
                           const MarginModel& model, const MarginPartials* partials = nullptr);

}  // namespace graspd::engine
