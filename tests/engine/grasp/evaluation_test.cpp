#include "engine/grasp/evaluation.hpp"

#include <gtest/gtest.h>

#include <cstdio>

#include <Eigen/SVD>
#include <random>
#include <vector>

#include "engine/grasp/planner.hpp"
#include "engine/grasp/wrench_margin.hpp"
#include "support/test_support.hpp"

namespace graspd::engine {
namespace {

/// The default model, optionally with every finger link carrying extra pads (m_c > 6).
std::shared_ptr<const Model> model_with_pads(int extra_per_finger_link) {
  auto loaded = load_model(test::default_config());
  auto m = std::make_shared<Model>(*loaded);
  if (extra_per_finger_link > 0) {
    const std::vector<PadModel> base = m->hand.pads;
    for (const PadModel& p : base)
      for (int e = 0; e < extra_per_finger_link; ++e) {
        PadModel q = p;
        q.name = p.name + "_extra" + std::to_string(e);
        q.position_link_m.x() *= 0.4 + 0.3 * e;
        m->hand.pads.push_back(q);
      }
  }
  return m;
}

struct HandSetup {
  HandConfiguration q;
  Pose world_T_object;
};

HandSetup random_setup(const Model& m, std::mt19937& rng) {
  HandSetup s;
  std::uniform_real_distribution<double> u(-0.4, 0.8);
  s.q.theta_rad.resize(m.finger_dof_count());
  for (int i = 0; i < m.finger_dof_count(); ++i) {
    const JointModel& j = m.robot.joints[m.robot.dof_joints[m.hand.finger_dofs[i]]];
    s.q.theta_rad[i] = std::clamp(m.hand.home_finger_rad[i] + u(rng), j.lower_rad, j.upper_rad);
  }
  s.q.world_T_palm.rotation = rotation_from_rpy(M_PI + 0.1 * u(rng), 0.2 * u(rng), u(rng));
  s.q.world_T_palm.translation_m = {0.5, 0.0, 0.9};
  s.world_T_object.rotation = rotation_from_rpy(u(rng), u(rng), u(rng));
  s.world_T_object.translation_m = s.q.world_T_palm * m.hand.grasp_centre_palm_m + 0.01 * Vec3(u(rng), u(rng), u(rng));
  return s;
}

struct Reference {
  double v1, v2, f1, f2, p1, p2, a1, a2;
};

/// The definitions of docs/grasp-math.md section 4: the velocity and force measures from the
/// eigenvalues of the mean outer product of the friction cones' edge wrenches (the frictionless
/// W W^T when eval.friction = 0), inside the span of the contacts; passive and active from the SVD of K.
Reference reference(const ContactState& c, const Pose& world_T_object, double rho, const Params& p) {
  const int m_c = static_cast<int>(c.distance_m.size());
  const double L = p.finger_length_scale_m, delta = p.eval_delta;
  Eigen::MatrixXd K(c.pad_jacobian.cols(), m_c);
  for (int k = 0; k < m_c; ++k)
    K.col(k) = c.pad_jacobian.middleRows<3>(3 * k).transpose() * c.object_normal_world.col(k) / L;
  const FrictionModel cones{p.eval_friction, 8, p.eval_torsion_m};
  const Eigen::Matrix<double, 6, Eigen::Dynamic> edges = friction_cone_wrenches(c, world_T_object.translation_m, rho, cones);
  const double per_contact = static_cast<double>(edges.cols()) / m_c;
  const Eigen::MatrixXd G = edges * edges.transpose() / per_contact;
  const Eigen::VectorXd lw = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(G).eigenvalues();
  std::vector<double> span;
  for (int i = 0; i < 6; ++i)
    if (lw[i] > p.eval_rank_tolerance * lw[5]) span.push_back(lw[i]);
  auto sv = [](const Eigen::MatrixXd& M) { return Eigen::JacobiSVD<Eigen::MatrixXd>(M).singularValues(); };
  const Eigen::VectorXd sk = sv(K);
  const int rk = std::min<int>(static_cast<int>(K.rows()), m_c);
  auto inv_trace = [&](const Eigen::MatrixXd& M, int r) {
    const Eigen::MatrixXd gram = (M.cols() <= M.rows()) ? Eigen::MatrixXd(M.transpose() * M) : Eigen::MatrixXd(M * M.transpose());
    return (gram + delta * Eigen::MatrixXd::Identity(r, r)).inverse().trace();
  };
  Reference r;
  r.v1 = lw[5];
  r.v2 = G.trace() / m_c;
  r.f1 = 1.0 / (span.front() + delta);
  r.f2 = 0.0;
  for (double l : span) r.f2 += 1.0 / (l + delta) / m_c;
  r.p1 = sk[0] * sk[0];
  r.p2 = (K.transpose() * K).trace() / m_c;
  r.a1 = sk[rk - 1] * sk[rk - 1];
  r.a2 = m_c / inv_trace(K, rk);
  return r;
}

void check_against_definitions(const Model& m, int trials, unsigned seed, const Params& p) {
  std::mt19937 rng(seed);
  PlannerData data;
  resize_planner(m, data);
  for (const ObjectModel& object : test::every_shape()) {
    for (int t = 0; t < trials; ++t) {
      const HandSetup s = random_setup(m, rng);
      const Evaluation e = evaluate_configuration(m, p, s.q, object, s.world_T_object, data.kin, data.contacts, data.eval_ws);
      const Reference r = reference(data.contacts, s.world_T_object, object.rho_m, p);
      const double expected[8] = {r.v1, r.v2, r.f1, r.f2, r.p1, r.p2, r.a1, r.a2};
      for (int i = 0; i < 8; ++i)
        EXPECT_NEAR(e.components[i], expected[i], 1e-9 * (1.0 + std::abs(expected[i])))
            << kEvaluationNames[i] << " " << object.name << " m_c " << m.pad_count();
      EXPECT_NEAR(e.contact, p.contact_weight * data.contacts.distance_m.squaredNorm() / (2.0 * m.pad_count()), 1e-15);
      // eps_grasp is the weighted sum (active terms inverted) minus its floor, plus graspd's terms.
      const double sum = p.weight_velocity_1 * r.v1 + p.weight_velocity_2 * r.v2 + p.weight_force_1 * r.f1 +
                         p.weight_force_2 * r.f2 + p.weight_passive_1 * r.p1 + p.weight_passive_2 * r.p2 +
                         p.weight_active_1 / (r.a1 + p.eval_delta) + p.weight_active_2 / r.a2;
      const double residual = net_wrench_residual(data.contacts, s.world_T_object.translation_m, object.rho_m);
      EXPECT_NEAR(e.net_wrench_residual, residual, 1e-12);
      const double margin =
          wrench_margin(data.contacts, s.world_T_object, object.rho_m, {p.eval_friction, p.eval_torsion_m, p.margin_softness},
                        data.eval_ws.margin_direction_object)
              .margin;
      EXPECT_NEAR(e.wrench_margin, margin, 1e-12);
      EXPECT_NEAR(e.grasp, sum - e.floor + e.joint_limit_barrier + e.self_collision_barrier + e.pad_alignment + e.grip_balance +
                               p.weight_equilibrium * residual * residual + p.weight_margin * std::exp(-margin / p.margin_scale),
                  1e-9 * (1 + std::abs(sum)));
      // The floor is a lower bound: the quality part never goes below zero.
      EXPECT_GE(sum - e.floor, -1e-12);
    }
  }
}

void check_against_definitions(const Model& m, int trials, unsigned seed) {
  check_against_definitions(m, trials, seed, m.defaults);
  Params frictionless = m.defaults;  // the paper's frictionless map
  frictionless.eval_friction = 0.0;
  frictionless.eval_torsion_m = 0.0;
  check_against_definitions(m, trials, seed + 100, frictionless);
}

TEST(Evaluation, MatchesSingularValueDefinitions) { check_against_definitions(*model_with_pads(0), 5, 1); }

TEST(Evaluation, MatchesDefinitionsWithMoreThanSixContacts) {
  auto m = model_with_pads(2);
  ASSERT_GT(m->pad_count(), 6);
  check_against_definitions(*m, 3, 2);
}

TEST(Evaluation, EveryWeightChangesEpsGrasp) {
  auto m = model_with_pads(0);
  std::mt19937 rng(3);
  PlannerData data;
  resize_planner(*m, data);
  const HandSetup s = random_setup(*m, rng);
  const ObjectModel object = test::every_shape()[1];
  const Params base = m->defaults;
  const double e0 = evaluate_configuration(*m, base, s.q, object, s.world_T_object, data.kin, data.contacts, data.eval_ws).grasp;
  for (const char* key : {"eval.weight_velocity_1", "eval.weight_velocity_2", "eval.weight_force_1", "eval.weight_force_2",
                          "eval.weight_passive_1", "eval.weight_passive_2", "eval.weight_active_1",
                          "eval.weight_active_2", "planner.pad_alignment_weight", "planner.grip_balance_weight",
                          "eval.friction", "eval.torsion_m"}) {
    Params p = base;
    set_param(p, key, base.*(find_param(key)->member) + (std::string(key) == "eval.torsion_m" ? 0.005 : 0.5));
    const double e1 = evaluate_configuration(*m, p, s.q, object, s.world_T_object, data.kin, data.contacts, data.eval_ws).grasp;
    EXPECT_NE(e0, e1) << key;
  }
}

TEST(Evaluation, JointLimitBarrierGrowsTowardsALimit) {
  auto m = model_with_pads(0);
  PlannerData data;
  resize_planner(*m, data);
  std::mt19937 rng(4);
  HandSetup s = random_setup(*m, rng);
  const ObjectModel object = test::every_shape()[0];
  const JointModel& j = m->robot.joints[m->robot.dof_joints[m->hand.finger_dofs[0]]];
  s.q.theta_rad[0] = 0.5 * (j.lower_rad + j.upper_rad);
  const double mid = evaluate_configuration(*m, m->defaults, s.q, object, s.world_T_object, data.kin, data.contacts, data.eval_ws).joint_limit_barrier;
  s.q.theta_rad[0] = j.upper_rad - 0.02;
  const double near = evaluate_configuration(*m, m->defaults, s.q, object, s.world_T_object, data.kin, data.contacts, data.eval_ws).joint_limit_barrier;
  EXPECT_GT(near, mid + 0.5 * m->defaults.joint_limit_weight);
}

// The central-difference gradient predicts the change of eps_grasp along random directions
// (finger joints in rad, palm translation in units of length_scale, palm rotation in rad).
TEST(Gradient, PredictsDirectionalChanges) {
  auto m = model_with_pads(0);
  PlannerData data;
  resize_planner(*m, data);
  std::mt19937 rng(8);
  std::normal_distribution<double> g(0.0, 1.0);
  Params p = m->defaults;
  for (const ObjectModel& object : test::every_shape()) {
    const HandSetup s = random_setup(*m, rng);
    grasp_gradient(*m, p, s.q, object, s.world_T_object, data);
    EXPECT_EQ(data.gradient_evaluations, 2 * (m->finger_dof_count() + 6));
    const int n = m->finger_dof_count() + 6;
    Eigen::VectorXd d(n);
    for (auto& v : d) v = g(rng);
    d.normalize();
    auto eps_along = [&](double t) {
      HandConfiguration q = s.q;
      q.theta_rad += t * d.head(m->finger_dof_count());
      Vec6 tw;
      tw.head<3>() = t * d.segment<3>(m->finger_dof_count()) * p.length_scale_m;
      tw.tail<3>() = t * d.tail<3>();
      q.world_T_palm = displace(s.q.world_T_palm, tw);
      KinematicsData kin = data.kin;
      ContactState c = data.contacts;
      EvaluationWorkspace ws = data.eval_ws;
      return evaluate_configuration(*m, p, q, object, s.world_T_object, kin, c, ws).grasp;
    };
    const double t = 1e-4;
    const double numeric = (eps_along(t) - eps_along(-t)) / (2 * t);
    EXPECT_NEAR(data.gradient.dot(d), numeric, 1e-3 * (1.0 + std::abs(numeric))) << object.name;
  }
}

}  // namespace
}  // namespace graspd::engine

namespace graspd::engine {
namespace {

/// Relative errors of the analytic gradient against central differences (Richardson-extrapolated
/// from h and h/2, error O(h^4)) over random setups: every shape, the default and the
/// frictionless map, the default hand and one with more pads than fingers.
std::vector<double> analytic_gradient_errors(double normal_patch) {
  std::vector<double> errors;
  for (int extra : {0, 1}) {
    auto m = model_with_pads(extra);
    PlannerData data;
    resize_planner(*m, data);
    std::mt19937 rng(11 + extra);
    Params with_patch = m->defaults;
    with_patch.normal_patch = normal_patch;
    Params frictionless = with_patch;
    frictionless.eval_friction = frictionless.eval_torsion_m = 0.0;
    frictionless.weight_force_1 = frictionless.weight_velocity_1 = 0.3;  // the extreme-eigenvalue terms too
    frictionless.weight_passive_1 = frictionless.weight_active_1 = 0.05;
    for (const Params& p : {with_patch, frictionless}) {
      for (const ObjectModel& object : test::every_shape()) {
        for (int trial = 0; trial < 3; ++trial) {
          const HandSetup s = random_setup(*m, rng);
          grasp_gradient(*m, p, s.q, object, s.world_T_object, data);
          const Eigen::VectorXd coarse = data.gradient;
          Params half = p;
          half.gradient_step = 0.5 * p.gradient_step;
          grasp_gradient(*m, half, s.q, object, s.world_T_object, data);
          const Eigen::VectorXd reference = (4.0 * data.gradient - coarse) / 3.0;
          grasp_gradient_analytic(*m, p, s.q, object, s.world_T_object, data);
          EXPECT_EQ(data.gradient_evaluations, 1);
          errors.push_back((data.gradient - reference).norm() / std::max(reference.norm(), 1e-3));
          if (errors.back() > 1e-6)
            std::printf("%s extra pads %d trial %d: relative error %.3g\n", object.name.c_str(), extra, trial, errors.back());
        }
      }
    }
  }
  return errors;
}

// With point normals (the paper's n_k), the analytic gradient (one evaluation, the chain rule
// through the kinematics and the surface) matches the central differences on every setup.
TEST(Gradient, AnalyticMatchesCentralDifferences) {
  for (double e : analytic_gradient_errors(0.0)) EXPECT_LE(e, 1e-6);
}

// With patch normals the chain rule also runs through d n_k / d (pad normal). The patch normal is
// continuous but not smooth where a ring sample crosses from a face's region into an edge's (the
// nearest point's normal has a kink there, and the samples lie 4 mm off the surface, where the
// kink is sharp), so a setup whose sample lies within a step of such a boundary differs by up to
// 1e-4 (measured: one of 72, on a cylinder's rim, 1.5e-5); every other matches to 1e-6.
TEST(Gradient, AnalyticMatchesCentralDifferencesWithPatchNormals) {
  std::vector<double> errors = analytic_gradient_errors(1.0);
  int above = 0;
  for (double e : errors) {
    EXPECT_LE(e, 1e-4);
    above += e > 1e-6 ? 1 : 0;
  }
  EXPECT_LE(above, static_cast<int>(errors.size()) / 50) << above << " of " << errors.size() << " above 1e-6";
}

}  // namespace
}  // namespace graspd::engine
