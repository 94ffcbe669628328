#include "engine/kinematics/kinematics.hpp"

#include <cassert>

namespace graspd::engine {
namespace {

/// child pose from the parent's, for joint value `q` (ignored for fixed joints).
void place_child(const JointModel& joint, double q, const Pose& world_T_parent, KinematicsData& data, int joint_index) {
  const Pose world_T_joint = world_T_parent * joint.parent_T_joint;
  data.joint_origin_world_m[joint_index] = world_T_joint.translation_m;
  data.joint_axis_world[joint_index] = world_T_joint.rotation * joint.axis;
  Pose motion;
  if (joint.type == JointType::Revolute) motion.rotation = Eigen::AngleAxisd(q, joint.axis).toRotationMatrix();
  else if (joint.type == JointType::Prismatic) motion.translation_m = joint.axis * q;
  data.world_T_link[joint.child_link] = world_T_joint * motion;
}

}  // namespace

void resize_kinematics(const RobotModel& robot, KinematicsData& data) {
  data.world_T_link.assign(robot.links.size(), Pose{});
  data.joint_axis_world.assign(robot.joints.size(), Vec3::UnitZ());
  data.joint_origin_world_m.assign(robot.joints.size(), Vec3::Zero());
}

void forward_kinematics(const RobotModel& robot, const Pose& world_T_root, const Eigen::VectorXd& q,
                        KinematicsData& data) {
  assert(q.size() == robot.dof_count());
  data.world_T_link[0] = world_T_root;
  for (size_t j = 0; j < robot.joints.size(); ++j) {
    const JointModel& joint = robot.joints[j];
    place_child(joint, joint.dof >= 0 ? q[joint.dof] : 0.0, data.world_T_link[joint.parent_link], data,
                static_cast<int>(j));
  }
}

void hand_forward_kinematics(const Model& model, const Pose& world_T_palm, const Eigen::VectorXd& theta_rad,
                             KinematicsData& data) {
  const HandModel& hand = model.hand;
  assert(theta_rad.size() == static_cast<Eigen::Index>(hand.finger_dofs.size()));
  data.world_T_link[hand.palm_link] = world_T_palm;
  for (int j : hand.subtree_joints) {
    const JointModel& joint = model.robot.joints[j];
    const double q = joint.dof >= 0 ? theta_rad[hand.finger_index_of_dof(joint.dof)] : 0.0;
    place_child(joint, q, data.world_T_link[joint.parent_link], data, j);
  }
}

void hand_forward_kinematics_partial(const Model& model, const Eigen::VectorXd& theta_rad,
                                     const std::vector<int>& joints, KinematicsData& data) {
  const HandModel& hand = model.hand;
  for (int j : joints) {
    const JointModel& joint = model.robot.joints[j];
    const double q = joint.dof >= 0 ? theta_rad[hand.finger_index_of_dof(joint.dof)] : 0.0;
    place_child(joint, q, data.world_T_link[joint.parent_link], data, j);
  }
}

Vec3 pad_point_world(const Model& model, const KinematicsData& data, int pad) {
  const PadModel& p = model.hand.pads[pad];
  return data.world_T_link[p.link] * p.position_link_m;
}

Vec3 pad_normal_world(const Model& model, const KinematicsData& data, int pad) {
  const PadModel& p = model.hand.pads[pad];
  return data.world_T_link[p.link].rotation * p.normal_link;
}

void pad_jacobian(const Model& model, const KinematicsData& data, int pad, Eigen::Ref<Eigen::MatrixXd> jacobian,
                  int row) {
  pad_jacobian_at(model, data, pad, pad_point_world(model, data, pad), jacobian, row);
}

void pad_jacobian_at(const Model& model, const KinematicsData& data, int pad, const Vec3& x,
                     Eigen::Ref<Eigen::MatrixXd> jacobian, int row) {
  jacobian.middleRows<3>(row).setZero();
  for (const auto& [joint_index, column] : model.hand.pads[pad].chain) {
    const JointModel& joint = model.robot.joints[joint_index];
    const Vec3& axis = data.joint_axis_world[joint_index];
    if (joint.type == JointType::Revolute)
      jacobian.block<3, 1>(row, column) = axis.cross(x - data.joint_origin_world_m[joint_index]);
    else
      jacobian.block<3, 1>(row, column) = axis;
  }
}

void palm_jacobian(const Model& model, const KinematicsData& data, Eigen::Ref<Eigen::MatrixXd> jacobian) {
  const HandModel& hand = model.hand;
  const Vec3 palm = data.world_T_link[hand.palm_link].translation_m;
  jacobian.setZero();
  int column = 0;
  for (int j : hand.arm_joints) {
    const JointModel& joint = model.robot.joints[j];
    if (joint.dof < 0) continue;
    const Vec3& axis = data.joint_axis_world[j];
    if (joint.type == JointType::Revolute) {
      jacobian.block<3, 1>(0, column) = axis.cross(palm - data.joint_origin_world_m[j]);
      jacobian.block<3, 1>(3, column) = axis;
    } else {
      jacobian.block<3, 1>(0, column) = axis;
    }
    ++column;
  }
}

}  // namespace graspd::engine
