#include "engine/grasp/feasibility.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <type_traits>

#include "engine/kinematics/kinematics.hpp"
#include "engine/model/posture.hpp"

namespace graspd::engine {
namespace {

/// Samples per finger joint over its range (the joints of one finger vary together, the other
/// fingers stay at home): 4^4 = 256 postures for a finger of four joints.
constexpr int kSamplesPerJoint = 4;
/// Horizontal directions over half a turn for the object's narrowest width.
constexpr int kWidthDirections = 72;

/// h(u) = max over the shape of x . u, in the shape's frame.
double support_m(const Shape& shape, const Vec3& u) {
  return std::visit(
      [&u](const auto& s) -> double {
        using T = std::decay_t<decltype(s)>;
        if constexpr (std::is_same_v<T, Sphere>) {
          return s.radius_m;
        } else if constexpr (std::is_same_v<T, Box>) {
          return s.half_extents_m.cwiseProduct(u.cwiseAbs()).sum();
        } else if constexpr (std::is_same_v<T, Cylinder>) {
          return s.radius_m * std::hypot(u.x(), u.y()) + s.half_length_m * std::abs(u.z());
        } else if constexpr (std::is_same_v<T, Capsule>) {
          return s.radius_m + s.half_length_m * std::abs(u.z());
        } else if constexpr (std::is_same_v<T, Ellipsoid>) {
          return s.radii_m.cwiseProduct(u).norm();
        } else {
          const ConvexHull* hull = nullptr;
          if constexpr (std::is_same_v<T, ConvexHull>) hull = &s;
          else hull = &s.hull;
          double h = -std::numeric_limits<double>::infinity();
          for (const Vec3& v : hull->vertices_m) h = std::max(h, v.dot(u));
          return std::isfinite(h) ? h : 0.0;
        }
      },
      shape);
}

/// Pad points (palm frame) of the pads on finger `f`, over a grid of the finger's joint ranges.
std::vector<std::vector<Vec3>> finger_pad_samples(const Model& model, int f, KinematicsData& kin) {
  const HandModel& hand = model.hand;
  const FingerModel& finger = hand.fingers[static_cast<std::size_t>(f)];
  std::vector<int> pads;
  for (int k = 0; k < model.pad_count(); ++k)
    if (hand.pads[static_cast<std::size_t>(k)].finger == f) pads.push_back(k);
  std::vector<std::vector<Vec3>> out(pads.size());
  if (pads.empty()) return out;
  Eigen::VectorXd theta = Eigen::Map<const Eigen::VectorXd>(hand.home_finger_rad.data(),
                                                            static_cast<Eigen::Index>(hand.home_finger_rad.size()));
  const auto n = static_cast<int>(finger.dofs.size());
  int combos = 1;
  for (int i = 0; i < n; ++i) combos *= kSamplesPerJoint;
  for (int c = 0; c < combos; ++c) {
    int rest = c;
    for (int i = 0; i < n; ++i) {
      const int dof = finger.dofs[static_cast<std::size_t>(i)];
      const JointModel& j = model.robot.joints[static_cast<std::size_t>(model.robot.dof_joints[static_cast<std::size_t>(dof)])];
      const double u = static_cast<double>(rest % kSamplesPerJoint) / (kSamplesPerJoint - 1);
      rest /= kSamplesPerJoint;
      theta[hand.finger_index_of_dof(dof)] = j.lower_rad + u * (j.upper_rad - j.lower_rad);
    }
    hand_forward_kinematics(model, Pose{}, theta, kin);
    for (std::size_t p = 0; p < pads.size(); ++p) out[p].push_back(pad_point_world(model, kin, pads[p]));
  }
  return out;
}

/// The normal force pad k can press with at home: the set point, or less where a joint of its
/// chain runs out of effort (tau_j = (J^T n)_j F <= effort_j).
double pad_force_N(const Model& model, const Params& params, const KinematicsData& kin, int k) {
  Eigen::MatrixXd jacobian = Eigen::MatrixXd::Zero(3, model.finger_dof_count());
  pad_jacobian(model, kin, k, jacobian, 0);
  const Eigen::VectorXd axis = jacobian.transpose() * pad_normal_world(model, kin, k);
  double force = params.grip_force_N;
  for (int i = 0; i < axis.size(); ++i) {
    const int dof = model.hand.finger_dofs[static_cast<std::size_t>(i)];
    const JointModel& j = model.robot.joints[static_cast<std::size_t>(model.robot.dof_joints[static_cast<std::size_t>(dof)])];
    if (j.effort_limit > 0 && std::abs(axis[i]) > 1e-9) force = std::min(force, j.effort_limit / std::abs(axis[i]));
  }
  return force;
}

/// The arm stretched: from the first arm joint through every arm joint origin to the grasp centre.
double arm_reach_m(const Model& model, const KinematicsData& kin) {
  const HandModel& hand = model.hand;
  if (hand.arm_joints.empty() || hand.arm_dofs.empty()) return 0.0;
  double reach = 0.0;
  Vec3 last = kin.joint_origin_world_m[static_cast<std::size_t>(hand.arm_joints.front())];
  for (int j : hand.arm_joints) {
    reach += (kin.joint_origin_world_m[static_cast<std::size_t>(j)] - last).norm();
    last = kin.joint_origin_world_m[static_cast<std::size_t>(j)];
  }
  const Vec3 centre = kin.world_T_link[static_cast<std::size_t>(hand.palm_link)] * hand.grasp_centre_palm_m;
  return reach + (centre - last).norm();
}

std::string cm(double m) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f cm", m * 100.0);
  return buf;
}

void refuse(GraspFeasibility& f, const char* code, std::string reason) {
  if (!f.feasible) return;  // the first reason stands
  f.feasible = false;
  f.code = code;
  f.reason = std::move(reason);
}

}  // namespace

double extent_along_m(const Shape& shape, const Pose& world_T_object, const Vec3& u_world) {
  const Vec3 u = world_T_object.rotation.transpose() * u_world;
  return support_m(shape, u) + support_m(shape, -u);
}

HandReach hand_reach(const Model& model, const Params& params) {
  HandReach r;
  KinematicsData kin;
  resize_kinematics(model.robot, kin);
  const auto fingers = static_cast<int>(model.hand.fingers.size());
  std::vector<std::vector<std::vector<Vec3>>> samples(static_cast<std::size_t>(fingers));
  for (int f = 0; f < fingers; ++f) {
    samples[static_cast<std::size_t>(f)] = finger_pad_samples(model, f, kin);
    r.fingers_with_pads += samples[static_cast<std::size_t>(f)].empty() ? 0 : 1;
  }
  r.span_min_m = std::numeric_limits<double>::infinity();
  for (int a = 0; a < fingers; ++a)
    for (int b = a + 1; b < fingers; ++b)
      for (const auto& pa : samples[static_cast<std::size_t>(a)])
        for (const auto& pb : samples[static_cast<std::size_t>(b)])
          for (const Vec3& x : pa)
            for (const Vec3& y : pb) {
              const double d = (x - y).norm();
              r.span_max_m = std::max(r.span_max_m, d);
              r.span_min_m = std::min(r.span_min_m, d);
            }
  if (!std::isfinite(r.span_min_m)) r.span_min_m = 0.0;
  r.pad_radius_min_m = std::numeric_limits<double>::infinity();
  for (const PadModel& p : model.hand.pads) r.pad_radius_min_m = std::min(r.pad_radius_min_m, p.radius_m);
  if (!std::isfinite(r.pad_radius_min_m)) r.pad_radius_min_m = 0.0;
  forward_kinematics(model.robot, model.world_T_robot_base, home_joint_positions_rad(model), kin);
  for (int k = 0; k < model.pad_count(); ++k) r.grip_force_max_N += pad_force_N(model, params, kin, k);
  r.arm_reach_m = arm_reach_m(model, kin);
  return r;
}

GraspFeasibility grasp_feasibility(const Model& model, const Params& params, int object, const Pose& world_T_object) {
  GraspFeasibility f;
  const ObjectModel& o = model.objects[static_cast<std::size_t>(object)];
  f.hand = hand_reach(model, params);
  f.object_width_m = std::numeric_limits<double>::infinity();
  for (int i = 0; i < kWidthDirections; ++i) {
    const double a = M_PI * i / kWidthDirections;
    f.object_width_m = std::min(f.object_width_m, extent_along_m(o.shape, world_T_object, Vec3(std::cos(a), std::sin(a), 0)));
  }
  f.object_height_m = extent_along_m(o.shape, world_T_object, Vec3::UnitZ());
  f.weight_N = o.mass_kg * params.gravity_m_s2;
  f.hold_capacity_N = params.friction * f.hand.grip_force_max_N;
  if (!model.hand.arm_joints.empty()) {
    KinematicsData kin;
    resize_kinematics(model.robot, kin);
    forward_kinematics(model.robot, model.world_T_robot_base, home_joint_positions_rad(model), kin);
    f.object_distance_m =
        (world_T_object.translation_m - kin.joint_origin_world_m[static_cast<std::size_t>(model.hand.arm_joints.front())]).norm();
  }
  if (f.hand.fingers_with_pads < 2)
    refuse(f, "no_opposition", "this hand has pads on " + std::to_string(f.hand.fingers_with_pads) +
                                   " finger(s); a grasp needs pads on two fingers at least");
  if (f.object_width_m > f.hand.span_max_m)
    refuse(f, "too_wide", "the object is " + cm(f.object_width_m) + " wide; this hand spans at most " + cm(f.hand.span_max_m));
  if (f.object_width_m < f.hand.span_min_m)
    refuse(f, "too_small", "the object is " + cm(f.object_width_m) + " wide; this hand's pads close to " +
                               cm(f.hand.span_min_m) + " apart at the least");
  if (f.object_height_m < 2.0 * f.hand.pad_radius_min_m)
    refuse(f, "too_flat", "the object stands " + cm(f.object_height_m) + " above the table; this hand's pads need " +
                              cm(2.0 * f.hand.pad_radius_min_m) + " to reach its sides");
  if (f.hand.arm_reach_m > 0.0 && f.object_distance_m > f.hand.arm_reach_m)
    refuse(f, "out_of_reach", "the object is " + cm(f.object_distance_m) + " from the arm's first joint; the arm reaches " +
                                  cm(f.hand.arm_reach_m));
  if (f.hold_capacity_N < params.feasibility_payload_margin * f.weight_N) {
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "the object weighs %.2f N; this hand's grip holds %.2f N (friction %.2g x %.2f N of grip force), "
                  "less than %.3g x its weight",
                  f.weight_N, f.hold_capacity_N, params.friction, f.hand.grip_force_max_N, params.feasibility_payload_margin);
    refuse(f, "too_heavy", buf);
  }
  return f;
}

}  // namespace graspd::engine
