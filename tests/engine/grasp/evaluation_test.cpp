#include "engine/grasp/evaluation.hpp"

#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <random>

#include "engine/grasp/planner.hpp"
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

/// The definitions of grasp-math.md section 4, straight from the SVD of W and K.
Reference reference(const ContactState& c, const Pose& world_T_object, double rho, double L, double delta) {
  const int m_c = static_cast<int>(c.distance_m.size());
  Eigen::MatrixXd W(6, m_c), K(c.pad_jacobian.cols(), m_c);
  for (int k = 0; k < m_c; ++k) {
    const Vec3 n = c.object_normal_world.col(k);
    W.block<3, 1>(0, k) = n;
    W.block<3, 1>(3, k) = (c.object_point_world_m.col(k) - world_T_object.translation_m).cross(n) / rho;
    K.col(k) = c.pad_jacobian.middleRows<3>(3 * k).transpose() * n / L;
  }
  auto sv = [](const Eigen::MatrixXd& M) { return Eigen::JacobiSVD<Eigen::MatrixXd>(M).singularValues(); };
  const Eigen::VectorXd sw = sv(W), sk = sv(K);
  const int rw = std::min<int>(6, m_c), rk = std::min<int>(static_cast<int>(K.rows()), m_c);
  auto inv_trace = [&](const Eigen::MatrixXd& M, int r) {
    const Eigen::MatrixXd gram = (M.cols() <= M.rows()) ? Eigen::MatrixXd(M.transpose() * M) : Eigen::MatrixXd(M * M.transpose());
    return (gram + delta * Eigen::MatrixXd::Identity(r, r)).inverse().trace();
  };
  Reference r;
  r.v1 = sw[0] * sw[0];
  r.v2 = (W.transpose() * W).trace() / m_c;
  r.f1 = 1.0 / (sw[rw - 1] * sw[rw - 1] + delta);
  r.f2 = inv_trace(W, rw) / m_c;
  r.p1 = sk[0] * sk[0];
  r.p2 = (K.transpose() * K).trace() / m_c;
  r.a1 = sk[rk - 1] * sk[rk - 1];
  r.a2 = m_c / inv_trace(K, rk);
  return r;
}

void check_against_definitions(const Model& m, int trials, unsigned seed) {
  std::mt19937 rng(seed);
  PlannerData data;
  resize_planner(m, data);
  Params p = m.defaults;
  for (const ObjectModel& object : test::every_shape()) {
    for (int t = 0; t < trials; ++t) {
      const HandSetup s = random_setup(m, rng);
      const Evaluation e = evaluate_configuration(m, p, s.q, object, s.world_T_object, data.kin, data.contacts, data.eval_ws);
      const Reference r = reference(data.contacts, s.world_T_object, object.rho_m, p.finger_length_scale_m, p.eval_delta);
      const double expected[8] = {r.v1, r.v2, r.f1, r.f2, r.p1, r.p2, r.a1, r.a2};
      for (int i = 0; i < 8; ++i)
        EXPECT_NEAR(e.components[i], expected[i], 1e-9 * (1.0 + std::abs(expected[i])))
            << kEvaluationNames[i] << " " << object.name << " m_c " << m.pad_count();
      EXPECT_NEAR(e.contact, p.contact_weight * data.contacts.distance_m.squaredNorm() / (2.0 * m.pad_count()), 1e-15);
      // eps_grasp is the weighted sum (active terms inverted) minus its floor, plus the barriers.
      const double sum = p.weight_velocity_1 * r.v1 + p.weight_velocity_2 * r.v2 + p.weight_force_1 * r.f1 +
                         p.weight_force_2 * r.f2 + p.weight_passive_1 * r.p1 + p.weight_passive_2 * r.p2 +
                         p.weight_active_1 / (r.a1 + p.eval_delta) + p.weight_active_2 / r.a2;
      EXPECT_NEAR(e.grasp, sum - e.floor + e.joint_limit_barrier + e.self_collision_barrier + e.pad_alignment + e.grip_balance,
                  1e-9 * (1 + std::abs(sum)));
      // The floor is a lower bound: the quality part never goes below zero.
      EXPECT_GE(sum - e.floor, -1e-12);
    }
  }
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
                          "eval.weight_active_2", "planner.pad_alignment_weight", "planner.grip_balance_weight"}) {
    Params p = base;
    set_param(p, key, base.*(find_param(key)->member) + 0.5);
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
