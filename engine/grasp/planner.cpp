#include "engine/grasp/planner.hpp"

#include <algorithm>
#include <cmath>

namespace graspd::engine {
namespace {

/// Palm twist (v, w) at the palm origin from the dimensionless palm part of q.
Vec6 palm_twist_from_q(const Eigen::Ref<const Eigen::VectorXd>& dq_palm, double length_scale_m) {
  Vec6 twist;
  twist.head<3>() = dq_palm.head<3>() * length_scale_m;
  twist.tail<3>() = dq_palm.tail<3>();
  return twist;
}

}  // namespace

void resize_planner(const Model& model, PlannerData& data) {
  const int m_c = model.pad_count();
  const int n = model.finger_dof_count() + 6;
  resize_kinematics(model.robot, data.kin);
  resize_kinematics(model.robot, data.probe_kin);
  resize_kinematics(model.robot, data.kin_at_q);
  resize_contacts(model, data.contacts);
  resize_contacts(model, data.probe_contacts);
  resize_evaluation(model, data.eval_ws);
  data.G.setZero(m_c, n);
  data.GGt.setZero(m_c, m_c);
  data.llt = Eigen::LLT<Eigen::MatrixXd>(m_c);
  data.gradient.setZero(n);
  data.contact_step.setZero(n);
  data.null_step.setZero(n);
  data.step.setZero(n);
  data.tmp_mc.setZero(m_c);
  data.tmp_mc2.setZero(m_c);
  data.distance_target_m.setZero(m_c);
  data.probe_theta.setZero(model.finger_dof_count());
  resize_contacts(model, data.base_contacts);
  // Which joints and pads each finger joint moves (its subtree).
  const RobotModel& robot = model.robot;
  data.joints_below_theta.assign(static_cast<size_t>(model.finger_dof_count()), {});
  data.pads_below_theta.assign(static_cast<size_t>(model.finger_dof_count()), {});
  for (int c = 0; c < model.finger_dof_count(); ++c) {
    std::vector<bool> moved(robot.links.size(), false);
    const int joint_c = robot.dof_joints[model.hand.finger_dofs[c]];
    for (int j : model.hand.subtree_joints) {
      if (j == joint_c || moved[robot.joints[j].parent_link]) {
        moved[robot.joints[j].child_link] = true;
        data.joints_below_theta[c].push_back(j);
      }
    }
    for (int k = 0; k < model.pad_count(); ++k)
      if (moved[model.hand.pads[k].link]) data.pads_below_theta[c].push_back(k);
  }
  data.pending_object_twist.setZero();
}

Evaluation evaluate_configuration(const Model& model, const Params& params, const HandConfiguration& q,
                                  const ObjectModel& object, const Pose& world_T_object, KinematicsData& kin,
                                  ContactState& contacts, EvaluationWorkspace& ws) {
  hand_forward_kinematics(model, q.world_T_palm, q.theta_rad, kin);
  compute_contacts(model, kin, object, world_T_object, contacts);
  return evaluate(model, params, contacts, object, world_T_object, q.theta_rad, ws);
}

namespace {

/// The gradient probes, from probe_kin and base_contacts already at q.
void grasp_gradient_at_base(const Model& model, const Params& params, const HandConfiguration& q,
                            const ObjectModel& object, const Pose& world_T_object, PlannerData& data) {
  const Eigen::Index m_theta = q.theta_rad.size();
  const int m_c = model.pad_count();
  const double h = params.gradient_step;
  auto eps_of_probe = [&](const Eigen::VectorXd& theta) {
    return evaluate(model, params, data.probe_contacts, object, world_T_object, theta, data.eval_ws).grasp;
  };

  // Finger joints: only the links and pads below the joint move.
  data.probe_theta = q.theta_rad;
  KinematicsData& kin = data.probe_kin;
  const KinematicsData& base = data.kin_at_q;
  for (Eigen::Index i = 0; i < m_theta; ++i) {
    const auto& joints = data.joints_below_theta[static_cast<size_t>(i)];
    const auto& pads = data.pads_below_theta[static_cast<size_t>(i)];
    double eps[2];
    for (int side = 0; side < 2; ++side) {
      data.probe_theta[i] = q.theta_rad[i] + (side == 0 ? h : -h);
      hand_forward_kinematics_partial(model, data.probe_theta, joints, kin);
      data.probe_contacts = data.base_contacts;
      for (int k : pads) compute_pad_contact(model, kin, object, world_T_object, k, data.probe_contacts);
      eps[side] = eps_of_probe(data.probe_theta);
    }
    data.probe_theta[i] = q.theta_rad[i];
    // Back to q: the moved links as they were (a copy, where recomputing gave the same values).
    for (int j : joints) {
      kin.joint_origin_world_m[j] = base.joint_origin_world_m[j];
      kin.joint_axis_world[j] = base.joint_axis_world[j];
      const int child = model.robot.joints[j].child_link;
      kin.world_T_link[child] = base.world_T_link[child];
    }
    data.gradient[i] = (eps[0] - eps[1]) / (2.0 * h);
  }
  // Palm: the whole hand moves rigidly, so the pads are moved instead of recomputing the FK.
  const Vec3 palm = q.world_T_palm.translation_m;
  for (int i = 0; i < 6; ++i) {
    double eps[2];
    for (int side = 0; side < 2; ++side) {
      Vec6 dq = Vec6::Zero();
      dq[i] = side == 0 ? h : -h;
      const Vec6 twist = palm_twist_from_q(dq, params.length_scale_m);
      data.probe_contacts = data.base_contacts;
      if (i < 3) {  // a translation moves the pads; normals and Jacobians stay
        for (int k = 0; k < m_c; ++k) {
          data.probe_contacts.pad_point_world_m.col(k) += twist.head<3>();
          update_object_contact(object, world_T_object, k, data.probe_contacts);
        }
      } else {
        const Mat3 R = so3_exp(twist.tail<3>());
        data.probe_contacts.palm_normal_world = R * data.base_contacts.palm_normal_world;
        for (int k = 0; k < m_c; ++k) {
          data.probe_contacts.pad_point_world_m.col(k) = R * (data.base_contacts.pad_point_world_m.col(k) - palm) + palm;
          data.probe_contacts.pad_normal_world.col(k) = R * data.base_contacts.pad_normal_world.col(k);
          data.probe_contacts.pad_jacobian.middleRows<3>(3 * k).noalias() =
              R * data.base_contacts.pad_jacobian.middleRows<3>(3 * k);
          update_object_contact(object, world_T_object, k, data.probe_contacts);
        }
      }
      eps[side] = eps_of_probe(q.theta_rad);
    }
    data.gradient[m_theta + i] = (eps[0] - eps[1]) / (2.0 * h);
  }
  data.gradient_evaluations = static_cast<int>(2 * (m_theta + 6));
}

}  // namespace

void grasp_gradient(const Model& model, const Params& params, const HandConfiguration& q,
                    const ObjectModel& object, const Pose& world_T_object, PlannerData& data) {
  // The starting point of every probe.
  hand_forward_kinematics(model, q.world_T_palm, q.theta_rad, data.kin_at_q);
  data.probe_kin = data.kin_at_q;
  compute_contacts(model, data.probe_kin, object, world_T_object, data.base_contacts);
  grasp_gradient_at_base(model, params, q, object, world_T_object, data);
}

PlanStepInfo plan_step(const Model& model, const Params& params, const ObjectModel& object,
                       const Pose& world_T_object, const Vec6& object_twist, HandConfiguration& q,
                       PlannerData& data) {
  const Eigen::Index m_theta = q.theta_rad.size();
  const double dt = params.dt_s;
  const double L = params.length_scale_m;
  PlanStepInfo info;

  // Contacts, evaluation and G at the current q (dimensionless palm translation columns).
  data.evaluation = evaluate_configuration(model, params, q, object, world_T_object, data.kin, data.contacts,
                                           data.eval_ws);
  grasp_matrix_G(data.contacts, q.world_T_palm.translation_m, data.G);
  data.G.middleCols<3>(m_theta) *= L;

  // Damped inverse: G^+ y = G^T (G G^T + mu^2 I)^-1 y.
  data.GGt.noalias() = data.G * data.G.transpose();
  data.GGt.diagonal().array() += params.damping_mu * params.damping_mu;
  data.llt.compute(data.GGt);

  // Contact term: -gamma_c G^+ M_l (l - l_target), l_target = 0 but for gripping pads.
  data.tmp_mc = (data.contacts.distance_m - data.distance_target_m) * params.contact_weight;
  data.llt.solveInPlace(data.tmp_mc);
  data.contact_step.noalias() = data.G.transpose() * data.tmp_mc;
  data.contact_step *= -params.gamma_c_per_s;

  // Null-space term: -gamma_g (I - G^+ G) grad.
  if (params.gamma_g > 0.0) {
    // The probes start from the FK and contacts at q that evaluate_configuration just computed
    // (the same function of the same inputs: copies instead of a second computation).
    data.kin_at_q = data.kin;
    data.probe_kin = data.kin;
    data.base_contacts = data.contacts;
    grasp_gradient_at_base(model, params, q, object, world_T_object, data);
    data.tmp_mc2.noalias() = data.G * data.gradient;
    data.llt.solveInPlace(data.tmp_mc2);
    data.null_step = data.gradient;
    data.null_step.noalias() -= data.G.transpose() * data.tmp_mc2;
    data.null_step *= -params.gamma_g;
  } else {
    data.null_step.setZero();
  }
  data.step = (data.contact_step + data.null_step) * dt;  // beta = dt

  // Object-motion compensation V_c^q dc, applied unscaled, first in line for the palm's caps.
  data.pending_object_twist += object_twist;
  const Vec3 palm = q.world_T_palm.translation_m;
  Vec6 compensation = object_to_palm_twist(palm, world_T_object.translation_m) * data.pending_object_twist;
  const double lin_cap = params.max_palm_speed_m_s * dt;
  const double ang_cap = params.max_palm_rate_rad_s * dt;
  double share = 1.0;
  if (compensation.head<3>().norm() > lin_cap) share = std::min(share, lin_cap / compensation.head<3>().norm());
  if (compensation.tail<3>().norm() > ang_cap) share = std::min(share, ang_cap / compensation.tail<3>().norm());
  if (share < 1.0) info.capped = true;
  compensation *= share;
  data.pending_object_twist *= (1.0 - share);
  info.compensation_m = compensation.head<3>().norm();

  // Planned palm motion within what the compensation left of the caps.
  Vec6 planned = palm_twist_from_q(data.step.tail<6>(), L);
  const double lin_left = std::max(0.0, lin_cap - compensation.head<3>().norm());
  const double ang_left = std::max(0.0, ang_cap - compensation.tail<3>().norm());
  if (planned.head<3>().norm() > lin_left) {
    planned.head<3>() *= lin_left / planned.head<3>().norm();
    info.capped = true;
  }
  if (planned.tail<3>().norm() > ang_left) {
    planned.tail<3>() *= ang_left / planned.tail<3>().norm();
    info.capped = true;
  }
  q.world_T_palm = displace(q.world_T_palm, compensation + planned);

  // Finger joints: capped per joint, kept inside their limits.
  const double joint_cap = params.max_joint_speed_rad_s * dt;
  for (Eigen::Index i = 0; i < m_theta; ++i) {
    double d = data.step[i];
    if (std::abs(d) > joint_cap) {
      d = std::copysign(joint_cap, d);
      info.capped = true;
    }
    const JointModel& joint = model.robot.joints[model.robot.dof_joints[model.hand.finger_dofs[i]]];
    q.theta_rad[i] = std::clamp(q.theta_rad[i] + d, joint.lower_rad, joint.upper_rad);
  }
  return info;
}

}  // namespace graspd::engine
