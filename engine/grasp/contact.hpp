// Virtual contact points, their nearest object points and normals, the contact distances l, and
// the matrices of the basic equation of grasping, Eqn (6): dl/dt = N^T (J dtheta + H dp - C dc).
#pragma once

#include <Eigen/Core>

#include "engine/kinematics/kinematics.hpp"

namespace graspd::engine {

/// Contact geometry of all m_c pads against one object, in the world (base) frame.
struct ContactState {
  Eigen::Matrix3Xd pad_point_world_m;     ///< x_k
  Eigen::Matrix3Xd pad_normal_world;      ///< the pad's own outward normal
  Eigen::Matrix3Xd object_point_world_m;  ///< o_k
  Eigen::Matrix3Xd object_normal_world;   ///< n_k, outward from the object (the patch normal on edged shapes)
  Eigen::VectorXd distance_m;             ///< l_k = n_k . (x_k - o_k): the signed distance, times max(1/2, n_k . the normal at o_k) with a patch normal
  Eigen::MatrixXd pad_jacobian;           ///< J: 3 m_c x m_theta, d x / d theta
  Vec3 palm_normal_world = Vec3::UnitZ();  ///< +z of the palm frame: the grasping side
  /// Radius of each pad's contact patch (the pad's radius times `planner.normal_patch`); 0: n_k is
  /// the normal at o_k, as in the paper. Else n_k is the mean normal over the patch
  /// (`patch_normal`), so that it turns smoothly as the pad nears an edge.
  Eigen::VectorXd patch_radius_m;
};

/// Sets the pads' patch radii: each pad's radius times `scale` (0: point normals).
void set_patch_radii(const Model& model, double scale, ContactState& contacts);

/// The mean outward normal (unit, shape frame) over a pad's contact patch: the normals of the
/// nearest surface points of seven points, the patch centre and six around it on a circle of
/// `patch_radius_m`, all lifted `patch_radius_m / 2` (plus the pad point's depth when it lies inside)
/// behind the pad point `x_m` against the pad's outward normal `pad_normal` (shape frame). On a face away from its edges it is the face normal;
/// where the patch overhangs an edge it turns towards the other face as the overhang grows, so a
/// pad sliding over an edge sees its normal turn instead of jump. Each sample's normal is weighted
/// by its distance outside the surface over the lift (at most 1; 0 inside): the ring of a pad
/// tilted more than 30 degrees off the surface dips inside, where the nearest-point normal jumps
/// between faces, and such a sample fades out instead. The ring's tangents come from the pad normal
/// continuously (Frisvad's basis). Allocation free.
Vec3 patch_normal(const Shape& shape, const Vec3& x_m, const Vec3& pad_normal, double patch_radius_m);

/// Whether n_k is the patch normal on this shape: a positive radius and a shape with edges (a box,
/// a cylinder's rims, a hull's or a decomposition's facets). Smooth shapes keep the point normal,
/// which is continuous already.
bool uses_patch_normal(const Shape& shape, double patch_radius_m);

void resize_contacts(const Model& model, ContactState& contacts);

/// Fills `contacts` from the hand's kinematics (after hand or full FK) and the object pose.
void compute_contacts(const Model& model, const KinematicsData& kin, const ObjectModel& object,
                      const Pose& world_T_object, ContactState& contacts);

/// Recomputes o_k, n_k and l_k of pad k from its (already set) x_k.
void update_object_contact(const ObjectModel& object, const Pose& world_T_object, int k, ContactState& contacts);

/// Pad k's x_k, pad normal and Jacobian rows from the kinematics, then its object contact.
void compute_pad_contact(const Model& model, const KinematicsData& kin, const ObjectModel& object,
                         const Pose& world_T_object, int k, ContactState& contacts);

/// G = N^T [J H] (m_c x (m_theta + 6)), Eqn (20), for the palm at `palm_origin_world_m`. The six
/// palm columns take a base-frame twist at the palm origin (v, w). Row k is
/// [n_k^T J_k, n_k^T, ((x_k - p) x n_k)^T].
void grasp_matrix_G(const ContactState& contacts, const Vec3& palm_origin_world_m, Eigen::Ref<Eigen::MatrixXd> G);

/// The dense matrices of Eqn (6), for tests and analysis (allocates).
struct Eqn6Matrices {
  Eigen::MatrixXd N;  ///< 3 m_c x m_c, blockdiag(n_k)
  Eigen::MatrixXd J;  ///< 3 m_c x m_theta
  Eigen::MatrixXd H;  ///< 3 m_c x 6, H_k = [I3, -[x_k - p]x]
  Eigen::MatrixXd C;  ///< 3 m_c x 6, C_k = [I3, -[o_k - c]x]
};
Eqn6Matrices eqn6_matrices(const ContactState& contacts, const Vec3& palm_origin_world_m,
                           const Vec3& object_origin_world_m);

/// V_c^p of Eqn (26): palm twist (at the palm origin) that keeps T_p^c constant when the
/// object moves by the twist `dc` (at the object origin): [[I, -[p - c]x], [0, I]].
Mat6 object_to_palm_twist(const Vec3& palm_origin_world_m, const Vec3& object_origin_world_m);

}  // namespace graspd::engine
