#include "engine/kinematics/kinematics.hpp"

#include <gtest/gtest.h>

#include <random>

#include "support/test_support.hpp"

namespace graspd::engine {
namespace {

class KinematicsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    model = load_model(test::default_config());
    resize_kinematics(model->robot, kin);
  }
  Eigen::VectorXd random_joints(std::mt19937& rng) const {
    Eigen::VectorXd q(model->robot.dof_count());
    for (int d = 0; d < q.size(); ++d) {
      const JointModel& j = model->robot.joints[model->robot.dof_joints[d]];
      q[d] = std::uniform_real_distribution<double>(j.lower_rad, j.upper_rad)(rng);
    }
    return q;
  }
  Eigen::VectorXd finger_part(const Eigen::VectorXd& q) const {
    Eigen::VectorXd theta(model->finger_dof_count());
    for (int i = 0; i < theta.size(); ++i) theta[i] = q[model->hand.finger_dofs[i]];
    return theta;
  }
  std::shared_ptr<const Model> model;
  KinematicsData kin;
};

TEST_F(KinematicsTest, PadJacobianMatchesCentralDifferences) {
  std::mt19937 rng(7);
  const int m_theta = model->finger_dof_count();
  Pose palm;
  palm.rotation = rotation_from_rpy(0.3, -0.4, 1.1);
  palm.translation_m = {0.4, -0.1, 0.9};
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd theta = finger_part(random_joints(rng));
    hand_forward_kinematics(*model, palm, theta, kin);
    Eigen::MatrixXd J(3 * model->pad_count(), m_theta);
    for (int k = 0; k < model->pad_count(); ++k) pad_jacobian(*model, kin, k, J, 3 * k);
    const double h = 1e-6;
    for (int i = 0; i < m_theta; ++i) {
      Eigen::VectorXd plus = theta, minus = theta;
      plus[i] += h;
      minus[i] -= h;
      KinematicsData kp = kin, km = kin;
      hand_forward_kinematics(*model, palm, plus, kp);
      hand_forward_kinematics(*model, palm, minus, km);
      for (int k = 0; k < model->pad_count(); ++k) {
        const Vec3 fd = (pad_point_world(*model, kp, k) - pad_point_world(*model, km, k)) / (2 * h);
        EXPECT_LT((fd - J.block<3, 1>(3 * k, i)).norm(), 1e-8) << "pad " << k << " joint " << i;
      }
    }
  }
}

TEST_F(KinematicsTest, HandKinematicsAgreesWithWholeTree) {
  std::mt19937 rng(3);
  const Eigen::VectorXd q = random_joints(rng);
  forward_kinematics(model->robot, model->world_T_robot_base, q, kin);
  KinematicsData hand_only;
  resize_kinematics(model->robot, hand_only);
  hand_forward_kinematics(*model, kin.world_T_link[model->hand.palm_link], finger_part(q), hand_only);
  for (int k = 0; k < model->pad_count(); ++k)
    EXPECT_LT((pad_point_world(*model, kin, k) - pad_point_world(*model, hand_only, k)).norm(), 1e-12);
}

TEST_F(KinematicsTest, PalmJacobianMatchesCentralDifferences) {
  std::mt19937 rng(11);
  const int n_arm = static_cast<int>(model->hand.arm_dofs.size());
  ASSERT_EQ(n_arm, 7) << "the default arm has 7 axes";
  const Eigen::VectorXd q = random_joints(rng);
  forward_kinematics(model->robot, model->world_T_robot_base, q, kin);
  Eigen::MatrixXd J(6, n_arm);
  palm_jacobian(*model, kin, J);
  const Pose palm = kin.world_T_link[model->hand.palm_link];
  const double h = 1e-6;
  for (int i = 0; i < n_arm; ++i) {
    Eigen::VectorXd plus = q, minus = q;
    plus[model->hand.arm_dofs[i]] += h;
    minus[model->hand.arm_dofs[i]] -= h;
    KinematicsData kp = kin, km = kin;
    forward_kinematics(model->robot, model->world_T_robot_base, plus, kp);
    forward_kinematics(model->robot, model->world_T_robot_base, minus, km);
    const Vec6 fd = (twist_between(km.world_T_link[model->hand.palm_link], kp.world_T_link[model->hand.palm_link])) / (2 * h);
    EXPECT_LT((fd - J.col(i)).norm(), 1e-7) << "arm joint " << i;
  }
  (void)palm;
}

}  // namespace
}  // namespace graspd::engine
