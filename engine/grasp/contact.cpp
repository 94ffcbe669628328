#include "engine/grasp/contact.hpp"

#include <algorithm>
#include <cmath>

namespace graspd::engine {

void resize_contacts(const Model& model, ContactState& contacts) {
  const int m_c = model.pad_count();
  contacts.pad_point_world_m.setZero(3, m_c);
  contacts.pad_normal_world.setZero(3, m_c);
  contacts.object_point_world_m.setZero(3, m_c);
  contacts.object_normal_world.setZero(3, m_c);
  contacts.distance_m.setZero(m_c);
  contacts.pad_jacobian.setZero(3 * m_c, model.finger_dof_count());
  contacts.patch_radius_m.setZero(m_c);
}

void set_patch_radii(const Model& model, double scale, ContactState& contacts) {
  for (int k = 0; k < model.pad_count(); ++k) contacts.patch_radius_m[k] = scale * model.hand.pads[static_cast<size_t>(k)].radius_m;
}

namespace {

constexpr double kPatchDistanceFactorMin = 0.5;

/// Two unit tangents of unit n, continuous in n but at n = -z (Frisvad 2012).
void tangent_basis(const Vec3& n, Vec3& t1, Vec3& t2) {
  if (n.z() < -0.9999999) {
    t1 = Vec3(0.0, -1.0, 0.0);
    t2 = Vec3(-1.0, 0.0, 0.0);
    return;
  }
  const double a = 1.0 / (1.0 + n.z());
  const double b = -n.x() * n.y() * a;
  t1 = Vec3(1.0 - n.x() * n.x() * a, b, -n.x());
  t2 = Vec3(b, 1.0 - n.y() * n.y() * a, -n.y());
}

/// A sample's normal, weighted by how far outside the surface it lies: 1 from the lift up, falling
/// to 0 at the surface and 0 inside. Inside a shape the nearest-point normal jumps between faces
/// (where two faces are equally near), so a sample that a tilted pad's ring dips below the surface
/// fades out instead of flipping the mean.
Vec3 weighted_sample_normal(const Shape& shape, const Vec3& p, double lift_m) {
  const SurfacePoint s = nearest_surface_point(shape, p);
  return std::clamp(s.signed_distance_m / lift_m, 0.0, 1.0) * s.normal;
}

/// patch_normal, given the nearest surface point of the pad point (its caller has it already).
Vec3 patch_normal_from(const Shape& shape, const Vec3& x_m, const SurfacePoint& at_x, const Vec3& pad_normal,
                       double patch_radius_m) {
  constexpr int kRing = 6;
  Vec3 t1, t2;
  tangent_basis(pad_normal, t1, t2);
  // Lifted r / 2 off the surface, not off the pad point: a pad pressed into the surface (a grip
  // aims grip.search_depth_m in) keeps its samples as far out as a pad on it.
  const double depth = std::max(0.0, -at_x.signed_distance_m);
  const double lift = 0.5 * patch_radius_m;
  const Vec3 centre = x_m - (lift + depth) * pad_normal;
  Vec3 sum = weighted_sample_normal(shape, centre, lift);
  for (int j = 0; j < kRing; ++j) {
    const double angle = 2.0 * M_PI * j / kRing;
    const Vec3 p = centre + patch_radius_m * (std::cos(angle) * t1 + std::sin(angle) * t2);
    sum += weighted_sample_normal(shape, p, lift);
  }
  const double length = sum.norm();
  return length > 1e-12 ? Vec3(sum / length) : at_x.normal;
}

}  // namespace

Vec3 patch_normal(const Shape& shape, const Vec3& x_m, const Vec3& pad_normal, double patch_radius_m) {
  return patch_normal_from(shape, x_m, nearest_surface_point(shape, x_m), pad_normal, patch_radius_m);
}

bool uses_patch_normal(const Shape& shape, double patch_radius_m) {
  if (patch_radius_m <= 0.0) return false;
  return std::holds_alternative<Box>(shape) || std::holds_alternative<Cylinder>(shape) ||
         std::holds_alternative<ConvexHull>(shape) || std::holds_alternative<ConvexParts>(shape);
}

void update_object_contact(const ObjectModel& object, const Pose& world_T_object, int k, ContactState& contacts) {
  const Vec3 x = contacts.pad_point_world_m.col(k);
  const Vec3 x_object = world_T_object.rotation.transpose() * (x - world_T_object.translation_m);
  const SurfacePoint s = nearest_surface_point(object.shape, x_object);
  contacts.object_point_world_m.col(k) = world_T_object * s.point_m;
  contacts.distance_m[k] = s.signed_distance_m;
  const double r = contacts.patch_radius_m[k];
  if (!uses_patch_normal(object.shape, r)) {
    contacts.object_normal_world.col(k) = world_T_object.rotation * s.normal;
    return;
  }
  const Vec3 pad_normal_object = world_T_object.rotation.transpose() * contacts.pad_normal_world.col(k);
  const Vec3 n = patch_normal_from(object.shape, x_object, s, pad_normal_object, r);
  contacts.object_normal_world.col(k) = world_T_object.rotation * n;
  // l_k = n_k . (x_k - o_k), Eqn (19) (x_k - o_k lies along the normal at o_k): the distance along
  // the patch normal, as G's row measures it. Where the two normals are more than 60 degrees apart
  // (a pad in an inner corner) the factor stays at 1/2, so that l_k is 0 only on the surface.
  contacts.distance_m[k] = s.signed_distance_m * std::max(n.dot(s.normal), kPatchDistanceFactorMin);
}

void compute_pad_contact(const Model& model, const KinematicsData& kin, const ObjectModel& object,
                         const Pose& world_T_object, int k, ContactState& contacts) {
  contacts.pad_point_world_m.col(k) = pad_point_world(model, kin, k);
  contacts.pad_normal_world.col(k) = pad_normal_world(model, kin, k);
  pad_jacobian(model, kin, k, contacts.pad_jacobian, 3 * k);
  update_object_contact(object, world_T_object, k, contacts);
}

void compute_contacts(const Model& model, const KinematicsData& kin, const ObjectModel& object,
                      const Pose& world_T_object, ContactState& contacts) {
  contacts.palm_normal_world = kin.world_T_link[model.hand.palm_link].rotation.col(2);
  for (int k = 0; k < model.pad_count(); ++k) compute_pad_contact(model, kin, object, world_T_object, k, contacts);
}

void grasp_matrix_G(const ContactState& contacts, const Vec3& palm_origin_world_m, Eigen::Ref<Eigen::MatrixXd> G) {
  const Eigen::Index m_c = contacts.distance_m.size();
  const Eigen::Index m_theta = contacts.pad_jacobian.cols();
  for (Eigen::Index k = 0; k < m_c; ++k) {
    const Vec3 n = contacts.object_normal_world.col(k);
    const Vec3 r = contacts.pad_point_world_m.col(k) - palm_origin_world_m;
    G.row(k).head(m_theta).noalias() = n.transpose() * contacts.pad_jacobian.middleRows<3>(3 * k);
    G.block<1, 3>(k, m_theta) = n.transpose();
    G.block<1, 3>(k, m_theta + 3) = r.cross(n).transpose();
  }
}

Eqn6Matrices eqn6_matrices(const ContactState& contacts, const Vec3& palm_origin_world_m,
                           const Vec3& object_origin_world_m) {
  const Eigen::Index m_c = contacts.distance_m.size();
  Eqn6Matrices m;
  m.N.setZero(3 * m_c, m_c);
  m.J = contacts.pad_jacobian;
  m.H.setZero(3 * m_c, 6);
  m.C.setZero(3 * m_c, 6);
  for (Eigen::Index k = 0; k < m_c; ++k) {
    m.N.block<3, 1>(3 * k, k) = contacts.object_normal_world.col(k);
    m.H.block<3, 3>(3 * k, 0).setIdentity();
    m.H.block<3, 3>(3 * k, 3) = -skew(contacts.pad_point_world_m.col(k) - palm_origin_world_m);
    m.C.block<3, 3>(3 * k, 0).setIdentity();
    m.C.block<3, 3>(3 * k, 3) = -skew(contacts.object_point_world_m.col(k) - object_origin_world_m);
  }
  return m;
}

Mat6 object_to_palm_twist(const Vec3& palm_origin_world_m, const Vec3& object_origin_world_m) {
  Mat6 V = Mat6::Identity();
  V.block<3, 3>(0, 3) = -skew(palm_origin_world_m - object_origin_world_m);
  return V;
}

}  // namespace graspd::engine
