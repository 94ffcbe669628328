// Forward kinematics and Jacobians of the robot tree, of the hand below a (possibly free) palm,
// and of the virtual contact points on the pads. Free functions on (Model, Data).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "engine/model/model.hpp"

namespace graspd::engine {

/// Per-session kinematic results; sized once by `resize_kinematics`.
struct KinematicsData {
  std::vector<Pose> world_T_link;
  std::vector<Vec3> joint_axis_world;      ///< per joint (movable or not)
  std::vector<Vec3> joint_origin_world_m;  ///< per joint
};

void resize_kinematics(const RobotModel& robot, KinematicsData& data);

/// Whole tree from the root: `q` holds every dof of the robot (RobotModel::dof_joints order).
void forward_kinematics(const RobotModel& robot, const Pose& world_T_root, const Eigen::VectorXd& q,
                        KinematicsData& data);

/// The palm subtree only, with the palm placed at `world_T_palm` (free-floating hand) and the
/// finger joints `theta_rad` (HandModel::finger_dofs order). Links above the palm are untouched.
void hand_forward_kinematics(const Model& model, const Pose& world_T_palm, const Eigen::VectorXd& theta_rad,
                             KinematicsData& data);

/// Re-places only `joints` (a parents-first subset of the palm subtree, e.g. one finger below a
/// changed joint) for finger joints `theta_rad`; the other links keep their poses.
void hand_forward_kinematics_partial(const Model& model, const Eigen::VectorXd& theta_rad,
                                     const std::vector<int>& joints, KinematicsData& data);

/// World position of pad k's virtual contact point x_k and its pad normal.
Vec3 pad_point_world(const Model& model, const KinematicsData& data, int pad);
Vec3 pad_normal_world(const Model& model, const KinematicsData& data, int pad);

/// d x_k / d theta (3 x m_theta), written into the 3 rows starting at `row` of `jacobian`
/// (which must have m_theta columns; other entries of those rows are set to zero).
void pad_jacobian(const Model& model, const KinematicsData& data, int pad, Eigen::Ref<Eigen::MatrixXd> jacobian,
                  int row);
/// The same for a point `point_world_m` fixed to the pad's link (e.g. where its tactile sensor
/// feels the contact) instead of the pad's own point.
void pad_jacobian_at(const Model& model, const KinematicsData& data, int pad, const Vec3& point_world_m,
                     Eigen::Ref<Eigen::MatrixXd> jacobian, int row);

/// Geometric Jacobian (6 x arm dofs) of the palm: rows (v of the palm origin, w), base frame,
/// after `forward_kinematics`.
void palm_jacobian(const Model& model, const KinematicsData& data, Eigen::Ref<Eigen::MatrixXd> jacobian);

}  // namespace graspd::engine
