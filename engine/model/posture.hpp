// The robot's home posture, from the model alone (the world, the driver and the feasibility
// check start from it).
#pragma once

#include <Eigen/Core>

#include "engine/model/model.hpp"

namespace graspd::engine {

/// The home posture of the robot: every dof, from HandModel::home_arm_rad and home_finger_rad
/// (others at 0 clamped into their limits).
Eigen::VectorXd home_joint_positions_rad(const Model& model);

}  // namespace graspd::engine
