#include "engine/grasp/evaluation.hpp"

#include "engine/grasp/wrench_margin.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <cmath>

namespace graspd::engine {
namespace {

/// Infimum of a u + b/(u + delta) over u >= 0, the floor of one velocity/force-type pair.
double pair_floor(double a, double b, double delta) {
  if (a <= 0.0 || b <= 0.0) return 0.0;
  const double u = std::sqrt(b / a) - delta;
  if (u <= 0.0) return b / delta;
  return a * u + b / (u + delta);
}

double barrier(double excess) { return excess > 0.0 ? excess * excess : 0.0; }

/// Weights of one map's four measures: a1 * s_1^2 + a2 * tr/m_c + b1 / (s_r^2 + delta) + b2 * tr(inv)/m_c.
struct SpectralWeights {
  double a1, a2, b1, b2;
};

/// The four measures of a Gram matrix from its eigenvalues (ascending), over the eigenvalues
/// `first`.. (the informative ones), and d(weighted sum)/d(Gram) when `D` is given.
struct Spectrum {
  double s1_sq = 0, trace_mean = 0, inv_sr_sq = 0, inv_trace_mean = 0, sr_sq = 0;
  int rank = 0;
};
template <class Values, class Vectors, class Dmat>
Spectrum spectrum(const Values& lambda, const Vectors& V, Eigen::Index first, double m_c, double delta,
                  const SpectralWeights& w, Dmat* D) {
  Spectrum s;
  const Eigen::Index n = lambda.size();
  s.rank = static_cast<int>(n - first);
  double trace = 0.0, inv_trace = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) trace += std::max(lambda[i], 0.0);
  for (Eigen::Index i = first; i < n; ++i) inv_trace += 1.0 / (std::max(lambda[i], 0.0) + delta);
  const double lo = n > first ? std::max(lambda[first], 0.0) : 0.0;
  s.s1_sq = n > 0 ? std::max(lambda[n - 1], 0.0) : 0.0;
  s.trace_mean = trace / m_c;
  s.sr_sq = lo;
  s.inv_sr_sq = 1.0 / (lo + delta);
  s.inv_trace_mean = inv_trace / m_c;
  if (D != nullptr && n > 0) {
    D->setIdentity();
    *D *= w.a2 / m_c;
    // Outer products written in place (noalias): no temporary, so no allocation in the tick.
    D->noalias() += w.a1 * V.col(n - 1) * V.col(n - 1).transpose();
    if (n > first) D->noalias() -= (w.b1 * s.inv_sr_sq * s.inv_sr_sq) * V.col(first) * V.col(first).transpose();
    for (Eigen::Index i = first; i < n; ++i) {
      const double inv = 1.0 / (std::max(lambda[i], 0.0) + delta);
      D->noalias() -= ((w.b2 / m_c) * inv * inv) * V.col(i) * V.col(i).transpose();
    }
  }
  return s;
}

/// The contact map's Gram matrix: sum_k B_k S_k B_k^T + (torsion/rho)^2 e_k e_k^T with
/// B_k = [I; [r_k]x], r_k = (o_k - c)/rho, S_k = n n^T + mu^2/2 (I - n n^T), e_k = [0; n_k]: the
/// mean outer product of the friction cone's edge wrenches (any regular pyramid of >= 3 edges
/// gives the same), and W W^T without friction.
void contact_gram(const ContactState& c, const Vec3& origin_m, double rho_m, double mu, double torsion_m, Mat6& G) {
  G.setZero();
  const double normal_share = 1.0 - 0.5 * mu * mu, tangent_share = 0.5 * mu * mu;
  const double twist_sq = (torsion_m / rho_m) * (torsion_m / rho_m);
  for (Eigen::Index k = 0; k < c.distance_m.size(); ++k) {
    const Vec3 n = c.object_normal_world.col(k);
    const Mat3 R = skew((c.object_point_world_m.col(k) - origin_m) / rho_m);
    const Mat3 S = normal_share * n * n.transpose() + tangent_share * Mat3::Identity();
    const Mat3 RS = R * S;
    G.topLeftCorner<3, 3>() += S;
    G.bottomLeftCorner<3, 3>() += RS;
    G.topRightCorner<3, 3>() += RS.transpose();
    G.bottomRightCorner<3, 3>() += RS * R.transpose() + twist_sq * n * n.transpose();
  }
}

/// The partials of tr(D G) by n_k and o_k, added into `partials`.
void contact_gram_partials(const ContactState& c, const Vec3& origin_m, double rho_m, double mu, double torsion_m,
                           const Mat6& D, EvaluationPartials& partials) {
  const double normal_share = 1.0 - 0.5 * mu * mu, tangent_share = 0.5 * mu * mu;
  const double twist_sq = (torsion_m / rho_m) * (torsion_m / rho_m);
  const Mat3 Dtl = D.topLeftCorner<3, 3>(), Dtr = D.topRightCorner<3, 3>(), Dbl = D.bottomLeftCorner<3, 3>(),
             Dbr = D.bottomRightCorner<3, 3>();
  for (Eigen::Index k = 0; k < c.distance_m.size(); ++k) {
    const Vec3 n = c.object_normal_world.col(k);
    const Mat3 R = skew((c.object_point_world_m.col(k) - origin_m) / rho_m);
    const Mat3 S = normal_share * n * n.transpose() + tangent_share * Mat3::Identity();
    const Mat3 BtDB = Dtl + R.transpose() * Dbl + Dtr * R + R.transpose() * Dbr * R;
    partials.object_normal.col(k) += 2.0 * normal_share * BtDB * n + 2.0 * twist_sq * Dbr * n;
    const Mat3 Q = (Dbl + Dbr * R) * S;
    const Mat3 A = Q - Q.transpose();
    partials.object_point.col(k) += 2.0 * Vec3(A(2, 1), A(0, 2), A(1, 0)) / rho_m;
  }
}

/// Eigenvalues and vectors (ascending) of the smaller Gram matrix of K, into ws.
void k_gram(EvaluationWorkspace& ws) {
  if (ws.K.cols() <= ws.K.rows()) ws.gram_K.noalias() = ws.K.transpose() * ws.K;
  else ws.gram_K.noalias() = ws.K * ws.K.transpose();
  ws.eig_K.compute(ws.gram_K, Eigen::ComputeEigenvectors);
  ws.lambda_K = ws.eig_K.eigenvalues();
}

/// The joint-limit and self-collision barriers, with their partials.
void barriers(const Model& model, const Params& p, const ContactState& contacts, const Eigen::VectorXd& theta,
              Evaluation& e, EvaluationPartials* partials) {
  const auto& hand = model.hand;
  double joint_limit = 0.0;
  const double margin = p.joint_limit_margin_rad;
  for (size_t i = 0; i < hand.finger_dofs.size(); ++i) {
    const auto ii = static_cast<Eigen::Index>(i);
    const JointModel& joint = model.robot.joints[model.robot.dof_joints[hand.finger_dofs[i]]];
    const double lo = (margin - (theta[ii] - joint.lower_rad)) / margin;
    const double hi = (margin - (joint.upper_rad - theta[ii])) / margin;
    joint_limit += barrier(lo) + barrier(hi);
    if (partials != nullptr)
      partials->theta[ii] = p.joint_limit_weight * ((lo > 0 ? -2.0 * lo : 0.0) + (hi > 0 ? 2.0 * hi : 0.0)) / margin;
  }
  double self_collision = 0.0;
  const double D = p.self_collision_distance_m;
  if (D > 0.0) {
    for (int a = 0; a < model.pad_count(); ++a)
      for (int b = a + 1; b < model.pad_count(); ++b) {
        if (hand.pads[a].finger == hand.pads[b].finger) continue;
        const Vec3 ab = contacts.pad_point_world_m.col(a) - contacts.pad_point_world_m.col(b);
        const double d = ab.norm();
        const double excess = (D - d) / D;
        self_collision += barrier(excess);
        if (partials != nullptr && excess > 0.0 && d > 0.0) {
          const Vec3 g = p.self_collision_weight * 2.0 * excess * (-1.0 / D) * ab / d;
          partials->pad_point.col(a) += g;
          partials->pad_point.col(b) -= g;
        }
      }
  }
  e.joint_limit_barrier = p.joint_limit_weight * joint_limit;
  e.self_collision_barrier = p.self_collision_weight * self_collision;
}

/// Pad alignment, grip balance and the equilibrium term, with their partials.
void grip_terms(const Params& p, const ContactState& c, const Vec3& origin_m, double rho_m, EvaluationWorkspace& ws,
                Evaluation& e, EvaluationPartials* partials) {
  const Eigen::Index m = c.distance_m.size();
  const double m_c = static_cast<double>(m);
  // Pads should face the surface they touch: pad normal against the object normal.
  double alignment = 0.0;
  for (Eigen::Index i = 0; i < m; ++i) alignment += 0.5 * (1.0 + c.pad_normal_world.col(i).dot(c.object_normal_world.col(i)));
  e.pad_alignment = p.pad_alignment_weight * alignment / m_c;
  // Equal grip forces must balance across the palm: the normals should sum along the palm normal.
  Vec3 sum = Vec3::Zero();
  for (Eigen::Index i = 0; i < m; ++i) sum += c.object_normal_world.col(i);
  const Vec3& axis = c.palm_normal_world;
  const Vec3 across = sum - sum.dot(axis) * axis;
  e.grip_balance = p.grip_balance_weight * across.squaredNorm() / (m_c * m_c);
  // Frictionless equilibrium: the nearest point of the contact wrenches' hull to the origin.
  normal_wrenches(c, origin_m, rho_m, ws.normal_wrench);
  e.net_wrench_residual = min_norm_point(ws.normal_wrench, ws.equilibrium_weights);
  e.equilibrium = p.weight_equilibrium * e.net_wrench_residual * e.net_wrench_residual;
  if (partials == nullptr) return;
  const Vec6 z = ws.normal_wrench * ws.equilibrium_weights;
  for (Eigen::Index k = 0; k < m; ++k) {
    const Vec3 n = c.object_normal_world.col(k);
    partials->pad_normal.col(k) += 0.5 * p.pad_alignment_weight / m_c * n;
    partials->object_normal.col(k) += 0.5 * p.pad_alignment_weight / m_c * c.pad_normal_world.col(k);
    partials->object_normal.col(k) += 2.0 * p.grip_balance_weight / (m_c * m_c) * across;
    const double f = 2.0 * p.weight_equilibrium * ws.equilibrium_weights[k];
    if (f == 0.0) continue;
    const Vec3 r = (c.object_point_world_m.col(k) - origin_m) / rho_m;
    partials->object_normal.col(k) += f * (-z.head<3>() - z.tail<3>().cross(r));
    partials->object_point.col(k) += f * -n.cross(Vec3(z.tail<3>())) / rho_m;
  }
  partials->palm_normal = -2.0 * p.grip_balance_weight / (m_c * m_c) * sum.dot(axis) * across;
}

/// The wrench-margin term, weight * exp(-margin / scale), with its partials (docs/grasp-math.md 5b).
void margin_term(const Params& p, const ContactState& c, const Pose& world_T_object, double rho_m,
                 const Vec6& tracked_object, Evaluation& e, EvaluationPartials* partials) {
  if (p.weight_margin <= 0.0) return;
  const MarginModel cones{p.eval_friction, p.eval_torsion_m, p.margin_softness};
  const double scale = p.margin_scale;
  // The term's value is needed for d term / d margin before the partials: compute the margin first.
  e.wrench_margin = wrench_margin(c, world_T_object, rho_m, cones, tracked_object).margin;
  e.margin = p.weight_margin * std::exp(-e.wrench_margin / scale);
  if (partials == nullptr) return;
  const MarginPartials into{&partials->object_normal, &partials->object_point, -e.margin / scale};
  wrench_margin(c, world_T_object, rho_m, cones, tracked_object, &into);
}

void clear_partials(EvaluationPartials& p) {
  p.object_normal.setZero();
  p.object_point.setZero();
  p.pad_point.setZero();
  p.pad_normal.setZero();
  p.pad_jacobian.setZero();
  p.palm_normal.setZero();
  p.theta.setZero();
}

}  // namespace

void resize_evaluation(const Model& model, EvaluationWorkspace& ws) {
  const int m_c = model.pad_count();
  const int m_theta = model.finger_dof_count();
  ws.W.setZero(6, m_c);
  ws.K.setZero(m_theta, m_c);
  const int rk = std::min(m_theta, m_c);
  if (rk > kMaxGramK)
    throw std::invalid_argument("the hand has " + std::to_string(m_theta) + " finger joints and " + std::to_string(m_c) +
                                " pads: the evaluation handles at most " + std::to_string(kMaxGramK) + " of the smaller");
  ws.gram_K.setZero(rk, rk);
  ws.lambda_K.setZero(rk);
  ws.eig_K = Eigen::SelfAdjointEigenSolver<GramK>(rk);
  ws.grad_K.setZero(m_theta, m_c);
  ws.normal_wrench.setZero(6, std::min(m_c, kMaxMinNormPoints));
  ws.equilibrium_weights.setZero(std::min(m_c, kMaxMinNormPoints));
  EvaluationPartials& p = ws.partials;
  p.object_normal.setZero(3, m_c);
  p.object_point.setZero(3, m_c);
  p.pad_point.setZero(3, m_c);
  p.pad_normal.setZero(3, m_c);
  p.pad_jacobian.setZero(3 * m_c, m_theta);
  p.theta.setZero(m_theta);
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

double contact_evaluation(const Eigen::VectorXd& distance_m, const Eigen::VectorXd& target_m, double weight) {
  return weight * (distance_m - target_m).squaredNorm() / (2.0 * static_cast<double>(distance_m.size()));
}

Evaluation evaluate(const Model& model, const Params& params, const ContactState& contacts,
                    const ObjectModel& object, const Pose& world_T_object, const Eigen::VectorXd& theta_rad,
                    EvaluationWorkspace& ws, bool want_partials) {
  const Params& p = params;
  const double m_c = static_cast<double>(contacts.distance_m.size());
  const double delta = p.eval_delta, rho = object.rho_m;
  const Vec3& origin = world_T_object.translation_m;
  EvaluationPartials* partials = want_partials ? &ws.partials : nullptr;
  if (partials != nullptr) clear_partials(*partials);
  grasp_maps(contacts, origin, rho, p.finger_length_scale_m, ws);

  // Velocity and force: the contact map's Gram matrix, in the subspace its contacts span (the
  // eigenvalues above eval.rank_tolerance times the largest; a sphere's normals have no torque).
  contact_gram(contacts, origin, rho, p.eval_friction, p.eval_torsion_m, ws.gram_W);
  ws.eig_W.compute(ws.gram_W, Eigen::ComputeEigenvectors);
  const Vec6& lw = ws.eig_W.eigenvalues();
  Eigen::Index first = 0;
  while (first < 6 && lw[first] <= p.eval_rank_tolerance * std::max(lw[5], 1e-300)) ++first;
  Mat6 DW;
  const Spectrum w = spectrum(lw, ws.eig_W.eigenvectors(), first, m_c, delta,
                              {p.weight_velocity_1, p.weight_velocity_2, p.weight_force_1, p.weight_force_2},
                              partials ? &DW : nullptr);
  // Passive and active: K = J^T N / L (damped: a finger that cannot press its pad is a real flaw).
  k_gram(ws);
  const SpectralWeights kw{p.weight_passive_1, p.weight_passive_2, p.weight_active_1, p.weight_active_2};
  GramK DK(ws.gram_K.rows(), ws.gram_K.cols());
  const Spectrum k = spectrum(ws.lambda_K, ws.eig_K.eigenvectors(), 0, m_c, delta, kw, partials ? &DK : nullptr);

  Evaluation e;
  e.wrench_rank = w.rank;
  double* c = e.components;
  c[0] = w.s1_sq;           // velocity_1
  c[1] = w.trace_mean;      // velocity_2
  c[2] = w.inv_sr_sq;       // force_1
  c[3] = w.inv_trace_mean;  // force_2
  c[4] = k.s1_sq;           // passive_1
  c[5] = k.trace_mean;      // passive_2
  c[6] = k.sr_sq;           // active_1 (maximised)
  c[7] = 1.0 / k.inv_trace_mean;  // active_2 = m_c / tr((K^T K + delta I)^-1) (maximised)
  // Maximised measures enter as inverses: 1/(s_r^2 + delta) and tr((K^T K + delta I)^-1) / m_c.
  const double quality = p.weight_velocity_1 * c[0] + p.weight_velocity_2 * c[1] + p.weight_force_1 * c[2] +
                         p.weight_force_2 * c[3] + p.weight_passive_1 * c[4] + p.weight_passive_2 * c[5] +
                         p.weight_active_1 / (c[6] + delta) + p.weight_active_2 * k.inv_trace_mean;
  e.floor = pair_floor(p.weight_velocity_1, p.weight_force_1, delta) +
            w.rank / m_c * pair_floor(p.weight_velocity_2, p.weight_force_2, delta) +
            pair_floor(p.weight_passive_1, p.weight_active_1, delta) +
            k.rank / m_c * pair_floor(p.weight_passive_2, p.weight_active_2, delta);

  barriers(model, p, contacts, theta_rad, e, partials);
  grip_terms(p, contacts, origin, rho, ws, e, partials);
  margin_term(p, contacts, world_T_object, rho, ws.margin_direction_object, e, partials);
  e.grasp = quality - e.floor + e.joint_limit_barrier + e.self_collision_barrier + e.pad_alignment + e.grip_balance +
            e.equilibrium + e.margin;
  e.contact = contact_evaluation(contacts.distance_m, p.contact_weight);
  if (partials != nullptr) {
    contact_gram_partials(contacts, origin, rho, p.eval_friction, p.eval_torsion_m, DW, *partials);
    // d eps / d K = 2 K D_K (Gram K^T K) or 2 D_K K (Gram K K^T); K col k = J_k^T n_k / L.
    if (ws.K.cols() <= ws.K.rows()) ws.grad_K.noalias() = 2.0 * ws.K * DK;
    else ws.grad_K.noalias() = 2.0 * DK * ws.K;
    const double L = p.finger_length_scale_m;
    for (Eigen::Index kk = 0; kk < contacts.distance_m.size(); ++kk) {
      const auto J = contacts.pad_jacobian.middleRows<3>(3 * kk);
      partials->object_normal.col(kk).noalias() += J * ws.grad_K.col(kk) / L;
      partials->pad_jacobian.middleRows<3>(3 * kk).noalias() +=
          contacts.object_normal_world.col(kk) * ws.grad_K.col(kk).transpose() / L;
    }
  }
  return e;
}

}  // namespace graspd::engine
