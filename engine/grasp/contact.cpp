#include "engine/grasp/contact.hpp"

namespace graspd::engine {

void resize_contacts(const Model& model, ContactState& contacts) {
  const int m_c = model.pad_count();
  contacts.pad_point_world_m.setZero(3, m_c);
  contacts.pad_normal_world.setZero(3, m_c);
  contacts.object_point_world_m.setZero(3, m_c);
  contacts.object_normal_world.setZero(3, m_c);
  contacts.distance_m.setZero(m_c);
  contacts.pad_jacobian.setZero(3 * m_c, model.finger_dof_count());
}

void update_object_contact(const ObjectModel& object, const Pose& world_T_object, int k, ContactState& contacts) {
  const Vec3 x = contacts.pad_point_world_m.col(k);
  const Vec3 x_object = world_T_object.rotation.transpose() * (x - world_T_object.translation_m);
  const SurfacePoint s = nearest_surface_point(object.shape, x_object);
  contacts.object_point_world_m.col(k) = world_T_object * s.point_m;
  contacts.object_normal_world.col(k) = world_T_object.rotation * s.normal;
  contacts.distance_m[k] = s.signed_distance_m;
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
