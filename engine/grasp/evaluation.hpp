// The evaluation functions of grasp quality (grasp-math.md section 4) and of contact distance,
// Eqn (19), plus the barrier terms that join eps_grasp.
#pragma once

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "engine/grasp/contact.hpp"

namespace graspd::engine {

/// Names of the eight evaluation functions, in the order of Evaluation::components.
inline constexpr const char* kEvaluationNames[8] = {"eps_velocity_1", "eps_velocity_2", "eps_force_1",
                                                    "eps_force_2",    "eps_passive_1",  "eps_passive_2",
                                                    "eps_active_1",   "eps_active_2"};

struct Evaluation {
  /// velocity_1, velocity_2, force_1, force_2, passive_1, passive_2, active_1, active_2.
  double components[8] = {};
  double joint_limit_barrier = 0;
  double self_collision_barrier = 0;
  double pad_alignment = 0;
  double grip_balance = 0;  ///< |sum of n_k across the palm normal|^2 / m_c^2, weighted
  double floor = 0;     ///< the lower bound subtracted so that eps_grasp reaches 0 at the optimum
  double grasp = 0;     ///< eps_grasp
  double contact = 0;   ///< eps_contact = l^T M_l l / (2 m_c)
};

/// Scratch for `evaluate`, sized once (no allocation afterwards).
struct EvaluationWorkspace {
  Eigen::MatrixXd W;       ///< 6 x m_c, dimensionless frictionless grasp map
  Eigen::MatrixXd K;       ///< m_theta x m_c, normal forces -> joint torques / L
  Eigen::MatrixXd gram_W;  ///< the smaller Gram matrix of W
  Eigen::MatrixXd gram_K;
  Eigen::VectorXd lambda_W, lambda_K;  ///< eigenvalues of the Gram matrices, ascending
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig_W;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig_K;
};

void resize_evaluation(const Model& model, EvaluationWorkspace& ws);

/// Builds W = [n_k ; (o_k - c) x n_k / rho] and K = J^T N / L into ws.
void grasp_maps(const ContactState& contacts, const Vec3& object_origin_world_m, double rho_m,
                double finger_length_m, EvaluationWorkspace& ws);

/// All evaluation values for the current contacts (object origin = its centre of gravity).
Evaluation evaluate(const Model& model, const Params& params, const ContactState& contacts,
                    const ObjectModel& object, const Pose& world_T_object, const Eigen::VectorXd& theta_rad,
                    EvaluationWorkspace& ws);

/// eps_contact = l^T M_l l / (2 m_c) with M_l = weight * I.
double contact_evaluation(const Eigen::VectorXd& distance_m, double weight);

}  // namespace graspd::engine
