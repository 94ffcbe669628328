#include "engine/model/posture.hpp"

#include <algorithm>

namespace graspd::engine {

Eigen::VectorXd home_joint_positions_rad(const Model& model) {
  const RobotModel& robot = model.robot;
  Eigen::VectorXd q(robot.dof_count());
  for (int d = 0; d < robot.dof_count(); ++d) {
    const JointModel& j = robot.joints[robot.dof_joints[d]];
    q[d] = std::clamp(0.0, j.lower_rad, j.upper_rad);
  }
  const HandModel& hand = model.hand;
  for (size_t i = 0; i < hand.arm_dofs.size() && i < hand.home_arm_rad.size(); ++i) q[hand.arm_dofs[i]] = hand.home_arm_rad[i];
  for (size_t i = 0; i < hand.finger_dofs.size() && i < hand.home_finger_rad.size(); ++i)
    q[hand.finger_dofs[i]] = hand.home_finger_rad[i];
  return q;
}

}  // namespace graspd::engine
