// Classic grasp quality measures (docs/grasp-math.md section 6): Coulomb friction cones at the
// contacts, the grasp wrench space (GWS) as a convex hull (qhull), the Ferrari-Canny epsilon Q1 in
// its L1 and L-infinity forms, the hull volume, force closure, and the frictionless net-wrench
// residual.
//
// Wrenches are dimensionless: a contact force of unit normal component at o_k gives
// w = [f ; (o_k - c) x f / rho], rho the object's characteristic radius (ObjectModel::rho_m,
// the mean of its principal semi-axes), so force and torque rows have comparable size.
//
// Cost: `grasp_quality` runs qhull, which allocates; it is for summaries, tests and benchmarks,
// never inside the 1 kHz tick. `net_wrench_residual` and `min_norm_point` allocate nothing and
// run every tick.
#pragma once

#include <Eigen/Core>

#include "engine/grasp/contact.hpp"

namespace graspd::engine {

/// The contact model of the measures.
struct FrictionModel {
  double mu = 0.5;              ///< Coulomb coefficient of the cones
  int cone_edges = 16;          ///< edges of the pyramid that approximates each cone (>= 3)
  double torsion_m = 0.0;       ///< soft finger: |moment about n| <= torsion_m * f_n (0: hard point contact)
  bool linf = true;             ///< also the L-infinity epsilon (a Minkowski sum: the dearest measure)
};

/// The measures of one grasp.
struct GraspQuality {
  double epsilon_l1 = 0.0;      ///< Ferrari-Canny Q1: radius of the largest origin-centred ball in conv(all edge wrenches); 0 without force closure
  double epsilon_linf = 0.0;    ///< the same in the Minkowski sum of the contacts' cones (each normal force <= 1)
  double volume = 0.0;          ///< 6-volume of the L1 GWS hull (dimensionless)
  bool force_closure = false;   ///< the origin lies strictly inside the L1 GWS
  double net_wrench_residual = 0.0;  ///< min ||W f|| over f >= 0, sum f = 1 (frictionless normals)
  int wrench_rank = 0;          ///< rank of the edge wrenches (6 for a full-dimensional GWS)
};

/// Edge wrenches of the friction cones at the contacts (6 x (m_c * generators)), columns of
/// contact k together; `generators` per contact: cone_edges, or 2 * cone_edges with torsion.
Eigen::Matrix<double, 6, Eigen::Dynamic> friction_cone_wrenches(const ContactState& contacts,
                                                                const Vec3& object_origin_world_m, double rho_m,
                                                                const FrictionModel& friction);

/// Every measure by qhull (allocates; not for the tick).
GraspQuality grasp_quality(const ContactState& contacts, const Vec3& object_origin_world_m, double rho_m,
                           const FrictionModel& friction);

/// The same from given edge wrenches (6 x n, `per_contact` columns per contact; the L-infinity
/// epsilon needs the grouping).
GraspQuality grasp_quality_from_wrenches(const Eigen::Matrix<double, 6, Eigen::Dynamic>& wrenches,
                                         int per_contact, const Eigen::Matrix<double, 6, Eigen::Dynamic>& normals,
                                         bool linf = true);

/// The most points `min_norm_point` takes.
inline constexpr int kMaxMinNormPoints = 32;
using WrenchColumns = Eigen::Matrix<double, 6, Eigen::Dynamic, Eigen::ColMajor, 6, kMaxMinNormPoints>;
using SimplexWeights = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxMinNormPoints, 1>;

/// Wolfe's minimum-norm-point algorithm: the point of conv(columns of P) nearest the origin, as
/// P f with f >= 0, sum f = 1 (exact up to rounding; at most kMaxMinNormPoints columns). Returns
/// ||P f||; f receives the weights. No allocation.
double min_norm_point(const WrenchColumns& P, SimplexWeights& f);

/// The frictionless wrenches of the contacts: column k = [-n_k ; (o_k - c) x (-n_k) / rho] (a
/// unit push into the object at o_k).
void normal_wrenches(const ContactState& contacts, const Vec3& object_origin_world_m, double rho_m, WrenchColumns& W);

/// min ||W f|| over f >= 0, sum f = 1 for the frictionless contact wrenches: 0 when the
/// contacts can balance each other without friction. No allocation.
double net_wrench_residual(const ContactState& contacts, const Vec3& object_origin_world_m, double rho_m);

}  // namespace graspd::engine
