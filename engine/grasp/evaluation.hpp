// The evaluation functions of grasp quality (docs/grasp-math.md sections 4-5) and of contact
// distance, Eqn (19), plus the terms graspd adds to eps_grasp (each behind its own weight).
#pragma once

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "engine/grasp/contact.hpp"
#include "engine/grasp/quality.hpp"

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
  double equilibrium = 0;   ///< eval.weight_equilibrium * net_wrench_residual^2
  double net_wrench_residual = 0;  ///< min ||W f|| over f >= 0, sum f = 1 (frictionless contact wrenches)
  double wrench_margin = 0;  ///< smooth smallest support of the friction cones' wrench hull (wrench_margin.hpp)
  double margin = 0;         ///< eval.weight_margin * exp(-wrench_margin / eval.margin_scale)
  int wrench_rank = 0;      ///< eigenvalues of the contact map's Gram matrix inside its informative subspace
  double floor = 0;     ///< the lower bound subtracted so that eps_grasp reaches 0 at the optimum
  double grasp = 0;     ///< eps_grasp
  double contact = 0;   ///< eps_contact = l^T M_l l / (2 m_c)
};

/// d eps_grasp with respect to the contact quantities it reads (world frame), for the analytic
/// gradient; sized by resize_evaluation.
struct EvaluationPartials {
  Eigen::Matrix3Xd object_normal;  ///< d/d n_k
  Eigen::Matrix3Xd object_point;   ///< d/d o_k
  Eigen::Matrix3Xd pad_point;      ///< d/d x_k
  Eigen::Matrix3Xd pad_normal;     ///< d/d pad normal k
  Eigen::MatrixXd pad_jacobian;    ///< d/d J (3 m_c x m_theta)
  Vec3 palm_normal = Vec3::Zero();
  Eigen::VectorXd theta;           ///< d/d theta (joint-limit barrier)
};

/// The largest min(finger dofs, pads) of a hand: the Gram matrix of K and its eigen solver have
/// this as their compile-time maximum, so that the eigenvectors' Householder scratch lives on the
/// stack (a dynamic matrix allocated it every tick).
inline constexpr int kMaxGramK = 32;
using GramK = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxGramK, kMaxGramK>;

/// Scratch for `evaluate`, sized once (no allocation afterwards).
struct EvaluationWorkspace {
  Eigen::MatrixXd W;       ///< 6 x m_c, dimensionless frictionless grasp map
  Eigen::MatrixXd K;       ///< m_theta x m_c, normal forces -> joint torques / L
  Mat6 gram_W = Mat6::Zero();  ///< the contact map's Gram matrix (6 x 6, friction-weighted)
  GramK gram_K;
  Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxGramK, 1> lambda_K;  ///< eigenvalues of gram_K, ascending
  Eigen::SelfAdjointEigenSolver<Mat6> eig_W;
  Eigen::SelfAdjointEigenSolver<GramK> eig_K;
  WrenchColumns normal_wrench;     ///< frictionless contact wrenches (equilibrium)
  SimplexWeights equilibrium_weights;
  /// The wrench margin's tracked direction of least support (object frame; zero until the
  /// planner tracks it): per-session state the planner moves each tick, a constant in `evaluate`.
  Vec6 margin_direction_object = Vec6::Zero();
  /// The tracker's explorers (object frame, zero columns: none yet): descents from other fixed
  /// directions that replace the tracked direction when they get below it (multi-start).
  Eigen::Matrix<double, 6, 3> margin_explorers_object = Eigen::Matrix<double, 6, 3>::Zero();
  int margin_track_tick = 0;  ///< ticks of the tracker since the session started (explorer restarts)
  Eigen::MatrixXd grad_K;          ///< scratch: d eps / d K
  EvaluationPartials partials;
};

void resize_evaluation(const Model& model, EvaluationWorkspace& ws);

/// Builds W = [n_k ; (o_k - c) x n_k / rho] and K = J^T N / L into ws.
void grasp_maps(const ContactState& contacts, const Vec3& object_origin_world_m, double rho_m,
                double finger_length_m, EvaluationWorkspace& ws);

/// All evaluation values for the current contacts (object origin = its centre of gravity). With
/// `partials`, also fills ws.partials (d eps_grasp by the contact quantities).
Evaluation evaluate(const Model& model, const Params& params, const ContactState& contacts,
                    const ObjectModel& object, const Pose& world_T_object, const Eigen::VectorXd& theta_rad,
                    EvaluationWorkspace& ws, bool partials = false);

/// eps_contact = l^T M_l l / (2 m_c) with M_l = weight * I.
double contact_evaluation(const Eigen::VectorXd& distance_m, double weight);

/// eps_contact against distance targets: (l - l*)^T M_l (l - l*) / (2 m_c) (the planner drives l
/// to l*: 0 headless; the closing and grip distances in physical sessions). No allocation.
double contact_evaluation(const Eigen::VectorXd& distance_m, const Eigen::VectorXd& target_m, double weight);

}  // namespace graspd::engine
