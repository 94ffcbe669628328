#include "engine/grasp/evaluation.hpp"

#include <algorithm>
#include <cmath>

namespace graspd::engine {
namespace {

/// Eigen evaluates a dynamic-size product coefficient by coefficient (a lazy product) when
/// rows + cols + depth is under this (its EIGEN_GEMM_TO_COEFFBASED_THRESHOLD default), else by
/// its blocked GEMM. The two sum in different orders.
constexpr Eigen::Index kCoeffBasedProductBelow = 20;

/// Eigenvalues (ascending) of an n x n Gram matrix, n <= 3, in closed form; reads only its lower
/// triangle.
template <class Gram>
void closed_form_eigenvalues(const Gram& g, Eigen::Index n, Eigen::VectorXd& values) {
  if (n == 1) {
    values[0] = g(0, 0);
  } else if (n == 2) {
    const double mean = 0.5 * (g(0, 0) + g(1, 1));
    const double half_diff = 0.5 * (g(0, 0) - g(1, 1));
    const double radius = std::sqrt(half_diff * half_diff + g(1, 0) * g(1, 0));
    values[0] = mean - radius;
    values[1] = mean + radius;
  } else {
    Eigen::SelfAdjointEigenSolver<Mat3> direct;
    direct.computeDirect(Mat3(g.template topLeftCorner<3, 3>()), Eigen::EigenvaluesOnly);  // reads the lower triangle
    values = direct.eigenvalues();
  }
}

/// Eigenvalues (ascending) of the smaller Gram matrix of M: M^T M when cols <= rows, else M M^T.
/// Sizes up to 3 use the closed form; larger ones the (preallocated) iterative solver.
const Eigen::VectorXd& gram_eigenvalues(const Eigen::MatrixXd& M, Eigen::MatrixXd& gram,
                                        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>& solver,
                                        Eigen::VectorXd& values) {
  if (const Eigen::Index c = M.cols(); c <= 3 && c <= M.rows() && 2 * c + M.rows() < kCoeffBasedProductBelow) {
    // M^T M of at most 3 columns, which Eigen would compute as a lazy product: the same lazy
    // product, for the lower triangle only (all that the closed forms read), into a fixed 3x3
    // (the same sums in the same order, so the same values; 3 of 9 sums fewer, no copy).
    Mat3 g;
    g.topLeftCorner(c, c).triangularView<Eigen::Lower>() = M.transpose().lazyProduct(M);
    closed_form_eigenvalues(g, c, values);
    return values;
  }
  if (M.cols() <= M.rows()) gram.noalias() = M.transpose() * M;
  else gram.noalias() = M * M.transpose();
  const Eigen::Index r = gram.rows();
  if (r <= 3) {
    closed_form_eigenvalues(gram, r, values);
  } else if (r == 6) {
    // Six contacts: the same algorithm on a fixed-size matrix, which Eigen unrolls (no
    // dynamic-size loops).
    Eigen::SelfAdjointEigenSolver<Mat6> fixed;
    fixed.compute(Mat6(gram), Eigen::EigenvaluesOnly);
    values = fixed.eigenvalues();
  } else {
    solver.compute(gram, Eigen::EigenvaluesOnly);
    values = solver.eigenvalues();
  }
  return values;
}

/// Infimum of a u + b/(u + delta) over u >= 0, the floor of one velocity/force-type pair.
double pair_floor(double a, double b, double delta) {
  if (a <= 0.0 || b <= 0.0) return 0.0;
  const double u = std::sqrt(b / a) - delta;
  if (u <= 0.0) return b / delta;
  return a * u + b / (u + delta);
}

/// The scalar measures of one map: {s_1^2, tr/m_c, 1/(s_r^2 + delta), tr(inv)/m_c, s_r^2, m_c/tr(inv)}.
struct MapMeasures {
  double s1_sq, trace_mean, inv_sr_sq, inv_trace_mean, sr_sq, harmonic;
  double rank_share;  ///< r / m_c
};

MapMeasures measures(const Eigen::VectorXd& lambda, double m_c, double delta) {
  MapMeasures m{};
  const Eigen::Index r = lambda.size();
  const double sr_sq = std::max(lambda[0], 0.0);
  const double s1_sq = std::max(lambda[r - 1], 0.0);
  double trace = 0.0, inv_trace = 0.0;
  for (Eigen::Index i = 0; i < r; ++i) {
    const double l = std::max(lambda[i], 0.0);
    trace += l;
    inv_trace += 1.0 / (l + delta);
  }
  m.s1_sq = s1_sq;
  m.trace_mean = trace / m_c;
  m.inv_sr_sq = 1.0 / (sr_sq + delta);
  m.inv_trace_mean = inv_trace / m_c;
  m.sr_sq = sr_sq;
  m.harmonic = m_c / inv_trace;
  m.rank_share = static_cast<double>(r) / m_c;
  return m;
}

double barrier(double excess) { return excess > 0.0 ? excess * excess : 0.0; }

}  // namespace

void resize_evaluation(const Model& model, EvaluationWorkspace& ws) {
  const int m_c = model.pad_count();
  const int m_theta = model.finger_dof_count();
  ws.W.setZero(6, m_c);
  ws.K.setZero(m_theta, m_c);
  const int rw = std::min(6, m_c), rk = std::min(m_theta, m_c);
  ws.gram_W.setZero(rw, rw);
  ws.gram_K.setZero(rk, rk);
  ws.lambda_W.setZero(rw);
  ws.lambda_K.setZero(rk);
  ws.eig_W = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(rw);
  ws.eig_K = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(rk);
}

void grasp_maps(const ContactState& contacts, const Vec3& object_origin_world_m, double rho_m,
                double finger_length_m, EvaluationWorkspace& ws) {
  const Eigen::Index m_c = contacts.distance_m.size();
  for (Eigen::Index k = 0; k < m_c; ++k) {
    const Vec3 n = contacts.object_normal_world.col(k);
    const Vec3 r = contacts.object_point_world_m.col(k) - object_origin_world_m;
    ws.W.block<3, 1>(0, k) = n;
    ws.W.block<3, 1>(3, k) = r.cross(n) / rho_m;
    const Vec3 n_per_length = n / finger_length_m;  // scaled first: the product then needs no temporary
    ws.K.col(k).noalias() = contacts.pad_jacobian.middleRows<3>(3 * k).transpose() * n_per_length;
  }
}

double contact_evaluation(const Eigen::VectorXd& distance_m, double weight) {
  return weight * distance_m.squaredNorm() / (2.0 * static_cast<double>(distance_m.size()));
}

Evaluation evaluate(const Model& model, const Params& params, const ContactState& contacts,
                    const ObjectModel& object, const Pose& world_T_object, const Eigen::VectorXd& theta_rad,
                    EvaluationWorkspace& ws) {
  const double m_c = static_cast<double>(contacts.distance_m.size());
  const double delta = params.eval_delta;
  grasp_maps(contacts, world_T_object.translation_m, object.rho_m, params.finger_length_scale_m, ws);
  const MapMeasures w = measures(gram_eigenvalues(ws.W, ws.gram_W, ws.eig_W, ws.lambda_W), m_c, delta);
  const MapMeasures k = measures(gram_eigenvalues(ws.K, ws.gram_K, ws.eig_K, ws.lambda_K), m_c, delta);

  Evaluation e;
  double* c = e.components;
  c[0] = w.s1_sq;           // velocity_1
  c[1] = w.trace_mean;      // velocity_2
  c[2] = w.inv_sr_sq;       // force_1
  c[3] = w.inv_trace_mean;  // force_2
  c[4] = k.s1_sq;           // passive_1
  c[5] = k.trace_mean;      // passive_2
  c[6] = k.sr_sq;           // active_1 (maximised)
  c[7] = k.harmonic;        // active_2 (maximised)

  const Params& p = params;
  // Maximised measures enter as inverses: 1/(s_r^2 + delta) and tr((K^T K + delta I)^-1) / m_c.
  const double quality = p.weight_velocity_1 * c[0] + p.weight_velocity_2 * c[1] + p.weight_force_1 * c[2] +
                         p.weight_force_2 * c[3] + p.weight_passive_1 * c[4] + p.weight_passive_2 * c[5] +
                         p.weight_active_1 / (c[6] + delta) + p.weight_active_2 * k.inv_trace_mean;
  e.floor = pair_floor(p.weight_velocity_1, p.weight_force_1, delta) +
            w.rank_share * pair_floor(p.weight_velocity_2, p.weight_force_2, delta) +
            pair_floor(p.weight_passive_1, p.weight_active_1, delta) +
            k.rank_share * pair_floor(p.weight_passive_2, p.weight_active_2, delta);

  // Joint-limit barrier on the finger joints.
  const auto& hand = model.hand;
  double joint_limit = 0.0;
  for (size_t i = 0; i < hand.finger_dofs.size(); ++i) {
    const JointModel& joint = model.robot.joints[model.robot.dof_joints[hand.finger_dofs[i]]];
    const double margin = p.joint_limit_margin_rad;
    joint_limit += barrier((margin - (theta_rad[static_cast<Eigen::Index>(i)] - joint.lower_rad)) / margin);
    joint_limit += barrier((margin - (joint.upper_rad - theta_rad[static_cast<Eigen::Index>(i)])) / margin);
  }
  // Self-collision barrier between pads of different fingers.
  double self_collision = 0.0;
  if (p.self_collision_distance_m > 0.0) {
    for (int a = 0; a < model.pad_count(); ++a)
      for (int b = a + 1; b < model.pad_count(); ++b) {
        if (hand.pads[a].finger == hand.pads[b].finger) continue;
        const double d = (contacts.pad_point_world_m.col(a) - contacts.pad_point_world_m.col(b)).norm();
        self_collision += barrier((p.self_collision_distance_m - d) / p.self_collision_distance_m);
      }
  }
  // Pads should face the surface they touch: pad normal against the object normal.
  double alignment = 0.0;
  for (Eigen::Index i = 0; i < contacts.distance_m.size(); ++i)
    alignment += 0.5 * (1.0 + contacts.pad_normal_world.col(i).dot(contacts.object_normal_world.col(i)));
  alignment /= m_c;
  // Equal grip forces must balance across the palm: the normals should sum along the palm normal.
  Vec3 normal_sum = Vec3::Zero();
  for (Eigen::Index i = 0; i < contacts.distance_m.size(); ++i) normal_sum += contacts.object_normal_world.col(i);
  const Vec3& axis = contacts.palm_normal_world;
  const Vec3 across = normal_sum - normal_sum.dot(axis) * axis;
  e.grip_balance = p.grip_balance_weight * across.squaredNorm() / (m_c * m_c);

  e.joint_limit_barrier = p.joint_limit_weight * joint_limit;
  e.self_collision_barrier = p.self_collision_weight * self_collision;
  e.pad_alignment = p.pad_alignment_weight * alignment;
  e.grasp = quality - e.floor + e.joint_limit_barrier + e.self_collision_barrier + e.pad_alignment + e.grip_balance;
  e.contact = contact_evaluation(contacts.distance_m, p.contact_weight);
  return e;
}

}  // namespace graspd::engine
