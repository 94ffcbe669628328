#include "engine/grasp/planner.hpp"

#include "engine/grasp/wrench_margin.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace graspd::engine {
namespace {

/// Palm twist (v, w) at the palm origin from the dimensionless palm part of q.
Vec6 palm_twist_from_q(const Eigen::Ref<const Eigen::VectorXd>& dq_palm, double length_scale_m) {
  Vec6 twist;
  twist.head<3>() = dq_palm.head<3>() * length_scale_m;
  twist.tail<3>() = dq_palm.tail<3>();
  return twist;
}

/// Centres along a segment of `length` (centred on 0 along `axis`), spaced at most `spacing`.
void add_segment_spheres(int link, const Pose& link_T_geometry, const Vec3& axis, double length, double radius,
                         double spacing, std::vector<ClearanceSphere>& out) {
  const int n = std::max(1, static_cast<int>(std::ceil(length / spacing)) + 1);
  for (int i = 0; i < n; ++i) {
    const double u = n == 1 ? 0.0 : -0.5 * length + length * i / (n - 1);
    ClearanceSphere s;
    s.link = link;
    s.centre_link_m = link_T_geometry * Vec3(axis * u);
    s.radius_m = radius;
    out.push_back(s);
  }
}

}  // namespace

std::vector<ClearanceSphere> hand_clearance_spheres(const Model& model, bool keep_pad_spheres) {
  const RobotModel& robot = model.robot;
  std::vector<int> links{model.hand.palm_link};
  for (int j : model.hand.subtree_joints) links.push_back(robot.joints[j].child_link);
  std::vector<ClearanceSphere> out;
  for (int link : links) {
    // A pad's link is the contact term's business, the whole link: a finger that touches the
    // object beside its pad (a rounded fingertip, a phalanx lying along a face) touches where the
    // pad's sensor feels it, and rows that pushed the rest of the link off held the pad back and
    // took the rows the other links need (docs/grasp-math.md 7e).
    const bool carries_pad = std::any_of(model.hand.pads.begin(), model.hand.pads.end(),
                                         [link](const PadModel& pad) { return pad.link == link; });
    if (carries_pad && !keep_pad_spheres) continue;
    for (const LinkGeometry& g : robot.links[static_cast<size_t>(link)].collisions) {
      const Pose& T = g.link_T_geometry;
      if (const auto* sphere = std::get_if<Sphere>(&g.shape)) {
        add_segment_spheres(link, T, Vec3::UnitZ(), 0.0, sphere->radius_m, 1.0, out);
      } else if (const auto* cyl = std::get_if<Cylinder>(&g.shape)) {
        add_segment_spheres(link, T, Vec3::UnitZ(), 2.0 * cyl->half_length_m, cyl->radius_m, cyl->radius_m, out);
      } else if (const auto* cap = std::get_if<Capsule>(&g.shape)) {
        add_segment_spheres(link, T, Vec3::UnitZ(), 2.0 * cap->half_length_m, cap->radius_m, cap->radius_m, out);
      } else if (const auto* box = std::get_if<Box>(&g.shape)) {
        // Spheres of the thinnest half extent on a grid over the box's mid-plane.
        Eigen::Index thin = 0;
        box->half_extents_m.minCoeff(&thin);
        const double r = box->half_extents_m[thin];
        const int a = static_cast<int>((thin + 1) % 3), b = static_cast<int>((thin + 2) % 3);
        const double ha = box->half_extents_m[a] - r, hb = box->half_extents_m[b] - r;
        const int na = std::max(1, static_cast<int>(std::ceil(2.0 * ha / r)) + 1);
        const int nb = std::max(1, static_cast<int>(std::ceil(2.0 * hb / r)) + 1);
        for (int i = 0; i < na; ++i)
          for (int k = 0; k < nb; ++k) {
            Vec3 c = Vec3::Zero();
            c[a] = na == 1 ? 0.0 : -ha + 2.0 * ha * i / (na - 1);
            c[b] = nb == 1 ? 0.0 : -hb + 2.0 * hb * k / (nb - 1);
            ClearanceSphere s;
            s.link = link;
            s.centre_link_m = T * c;
            s.radius_m = r;
            out.push_back(s);
          }
      }
      // Other shapes (meshes, ellipsoids) on hand links are not covered.
    }
  }
  return out;
}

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
  resize_contacts(model, data.object_contacts);
  data.reported_distance_m.setZero(m_c);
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
  data.column_subtree.assign(static_cast<size_t>(model.finger_dof_count()), 0u);
  for (int j = 0; j < model.finger_dof_count(); ++j)
    for (int d = 0; d < model.finger_dof_count(); ++d) {
      const int joint_d = robot.dof_joints[model.hand.finger_dofs[d]];
      const auto& below = data.joints_below_theta[static_cast<size_t>(j)];
      if (std::find(below.begin(), below.end(), joint_d) != below.end()) data.column_subtree[static_cast<size_t>(j)] |= 1u << d;
    }
  data.surface_jacobian.setZero(3, 9 * m_c);
  data.gradient_x.setZero(3, m_c);
  data.pad_normal_partial.setZero(3, m_c);
  data.pending_object_twist.setZero();
  if (n > kMaxPlannerColumns) throw std::invalid_argument("planner: more hand columns than kMaxPlannerColumns");
  data.clearance_spheres = hand_clearance_spheres(model);
  data.approach_spheres = hand_clearance_spheres(model, true);
  for (const PadModel& pad : model.hand.pads) {
    ClearanceSphere s;
    s.link = pad.link;
    s.centre_link_m = pad.position_link_m;
    data.approach_spheres.push_back(s);
  }
  for (auto* spheres : {&data.clearance_spheres, &data.approach_spheres})
    for (ClearanceSphere& s : *spheres) {
      s.columns = 0;
      for (int c = 0; c < model.finger_dof_count(); ++c)
        for (int j : data.joints_below_theta[static_cast<size_t>(c)])
          if (robot.joints[j].child_link == s.link) s.columns |= 1u << c;
    }
  data.clearance_J.setZero(kMaxClearanceRows, n);
  data.clearance_rhs.setZero(kMaxClearanceRows);
  data.clearance_gap.setZero(kMaxClearanceRows);
  data.clearance_JJt.setZero(kMaxClearanceRows, kMaxClearanceRows);
  data.clearance_fix.setZero(n);
  data.clearance_rows = 0;
  data.previous_null_direction.setZero(n);
  reset_planner_state(data);
}

void reset_planner_state(PlannerData& data) {
  data.pending_object_twist.setZero();
  data.distance_target_m.setZero();
  data.null_step_scale = 1.0;
  data.previous_null_direction.setZero();
  data.eval_ws.margin_direction_object.setZero();
  data.eval_ws.margin_explorers_object.setZero();
  data.eval_ws.margin_track_tick = 0;
}

Evaluation evaluate_configuration(const Model& model, const Params& params, const HandConfiguration& q,
                                  const ObjectModel& object, const Pose& world_T_object, KinematicsData& kin,
                                  ContactState& contacts, EvaluationWorkspace& ws) {
  hand_forward_kinematics(model, q.world_T_palm, q.theta_rad, kin);
  set_patch_radii(model, params.normal_patch, contacts);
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

/// A cheap lower bound of the signed distance of object-frame points to a shape whose exact
/// query costs (a hull: two passes over its planes; an ellipsoid: an iterative root): the
/// distance to its axis-aligned box and to its bounding sphere. The other shapes' exact queries
/// cost about as much as the bound.
struct DistanceBound {
  bool useful = false;
  double radius_m = 0.0;  ///< bounding_radius_m of the shape (the same value)
  Vec3 lo = Vec3::Zero(), hi = Vec3::Zero();

  explicit DistanceBound(const Shape& shape) {
    if (const auto* hull = std::get_if<ConvexHull>(&shape); hull && !hull->vertices_m.empty()) {
      // bounding_radius_m's loop (the same r2, so the same radius), with the box.
      double r2 = 0.0;
      lo = hi = hull->vertices_m.front();
      for (const Vec3& v : hull->vertices_m) {
        r2 = std::max(r2, v.squaredNorm());
        lo = lo.cwiseMin(v);
        hi = hi.cwiseMax(v);
      }
      radius_m = std::sqrt(r2);
      useful = true;
    } else if (const auto* el = std::get_if<Ellipsoid>(&shape)) {
      radius_m = bounding_radius_m(shape);
      hi = el->radii_m;
      lo = -hi;
      useful = true;
    } else {
      radius_m = bounding_radius_m(shape);
    }
  }
  /// At most the signed distance of x (less a rounding slack of 1e-9 m); -inf when not useful.
  double lower(const Vec3& x) const {
    if (!useful) return -std::numeric_limits<double>::infinity();
    const double box = (x - x.cwiseMax(lo).cwiseMin(hi)).norm();
    return std::max(box, x.norm() - radius_m) - 1e-9;
  }
};

constexpr double kClearanceZone_m = 0.005;  // rows start this far above their margin
constexpr double kClearanceDamping = 1e-2;  // of J J^T: rows of neighbouring spheres are alike
using ClearanceRow = Eigen::Matrix<double, 1, Eigen::Dynamic, Eigen::RowMajor, 1, kMaxPlannerColumns>;

/// Where the clearance task looks: the object, its distance bound and how far from it a sphere
/// can need a row.
struct ClearanceReach {
  const Pose& world_T_object;
  Pose object_T_world;
  const DistanceBound& bound;
  double reach_m;

  Vec3 centre(const PlannerData& data, const ClearanceSphere& sphere) const {
    return Vec3(data.kin.world_T_link[static_cast<size_t>(sphere.link)] * sphere.centre_link_m);
  }
  bool in_reach(const ClearanceSphere& sphere, const Vec3& centre) const {
    return (centre - world_T_object.translation_m).norm() <= reach_m + sphere.radius_m;
  }
};

/// The exact query is skipped for a sphere whose gap bound leaves it above its zone and above
/// the smallest gap so far (so clearance_min_gap_m stays exact). The smallest gap is seeded by
/// the non-pad sphere of the smallest bound, whose query is kept (`seed_sp`) for its turn in the
/// loop. Returns the seed's index (data.clearance_spheres.size(): none).
std::size_t seed_clearance_gap(const ObjectModel& object, const ClearanceReach& reach, PlannerData& data,
                               SurfacePoint& seed_sp) {
  std::size_t seed = data.clearance_spheres.size();
  data.clearance_min_gap_m = std::numeric_limits<double>::infinity();
  if (!reach.bound.useful) return seed;
  double seed_lower = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < data.clearance_spheres.size(); ++i) {
    const ClearanceSphere& sphere = data.clearance_spheres[i];
    const Vec3 centre = reach.centre(data, sphere);
    if (!reach.in_reach(sphere, centre)) continue;
    const double lower = reach.bound.lower(reach.object_T_world * centre) - sphere.radius_m;
    if (lower < seed_lower) {
      seed_lower = lower;
      seed = i;
    }
  }
  if (seed < data.clearance_spheres.size()) {
    const ClearanceSphere& sphere = data.clearance_spheres[seed];
    seed_sp = nearest_surface_point(object.shape, reach.object_T_world * reach.centre(data, sphere));
    data.clearance_min_gap_m = seed_sp.signed_distance_m - sphere.radius_m;
  }
  return seed;
}

/// The row d(gap)/dq of a sphere at `centre` whose nearest object normal is `normal` (world):
/// its finger columns, then the palm's translation (scaled by L) and rotation.
void clearance_row(const Model& model, const ClearanceSphere& sphere, const Vec3& centre, const Vec3& normal,
                   const Vec3& palm, double L, int m_theta, const PlannerData& data, ClearanceRow& row) {
  const RobotModel& robot = model.robot;
  row.setZero();
  for (int c = 0; c < m_theta; ++c) {
    if (!(sphere.columns & (1u << c))) continue;
    const int j = robot.dof_joints[static_cast<size_t>(model.hand.finger_dofs[static_cast<size_t>(c)])];
    const Vec3& axis = data.kin.joint_axis_world[static_cast<size_t>(j)];
    row[c] = robot.joints[static_cast<size_t>(j)].type == JointType::Prismatic
                 ? normal.dot(axis)
                 : normal.dot(axis.cross(centre - data.kin.joint_origin_world_m[static_cast<size_t>(j)]));
  }
  row.segment<3>(m_theta) = normal * L;
  row.segment<3>(m_theta + 3) = (centre - palm).cross(normal);
}

/// Puts a row into the next free slot, or over the least urgent row when full (unless it is the
/// least urgent itself). `rows` counts the slots in use.
void add_clearance_row(const ClearanceRow& row, double wanted, double gap_over_margin, int n, int& rows,
                       PlannerData& data) {
  int slot = rows;
  if (rows == kMaxClearanceRows) {
    slot = 0;
    for (int r = 1; r < rows; ++r)
      if (data.clearance_gap[r] > data.clearance_gap[slot]) slot = r;
    if (data.clearance_gap[slot] <= gap_over_margin) return;
  }
  data.clearance_J.row(slot).head(n) = row;
  data.clearance_rhs[slot] = wanted;
  data.clearance_gap[slot] = gap_over_margin;
  if (slot == rows) ++rows;
}

/// step += J^+ (rhs - J step) over the clearance rows (damped least norm).
void solve_clearance(int rows, int n, PlannerData& data) {
  const auto J = data.clearance_J.topLeftCorner(rows, n);
  data.clearance_JJt.resize(rows, rows);
  data.clearance_JJt.noalias() = J * J.transpose();
  data.clearance_JJt.diagonal().array() += kClearanceDamping * kClearanceDamping;
  ClearanceVector residual = data.clearance_rhs.head(rows);
  residual.noalias() -= J * data.step;
  const Eigen::LLT<ClearanceSquare> llt(data.clearance_JJt);
  const ClearanceVector x = llt.solve(residual);
  data.clearance_fix.noalias() = J.transpose() * x;
  data.step += data.clearance_fix;
}

/// The row of a sphere at `centre`, `gap` above the object along `normal` (world), within its
/// zone: added when the gap is below `margin` or the step closes it faster than an exponential
/// approach at gamma_c.
void add_row_when_closing(const Model& model, const Params& params, const ClearanceSphere& sphere, const Vec3& centre,
                          const Vec3& normal, double gap, double margin, const Vec3& palm, PlannerData& data,
                          int& rows) {
  const int m_theta = model.finger_dof_count();
  const int n = m_theta + 6;
  ClearanceRow row(n);
  clearance_row(model, sphere, centre, normal, palm, params.length_scale_m, m_theta, data, row);
  const double wanted = params.gamma_c_per_s * (margin - gap) * params.dt_s;
  if (gap >= margin && row.dot(data.step.transpose()) >= wanted) return;  // not closing in too fast
  add_clearance_row(row, wanted, gap - margin, n, rows, data);
}

/// The rows of the approach obstacle (PlannerData::approach_obstacle): every clearance sphere and
/// every pad kApproachObstacleShare * approach.clearance_m off the real object, while the contact
/// term closes on the copy that comes down onto it.
void add_approach_obstacle_rows(const Model& model, const Params& params, const ObjectModel& object,
                                const DistanceBound& bound, const Vec3& palm, PlannerData& data, int& rows) {
  const double margin = kApproachObstacleShare * params.approach_clearance_m;
  const ClearanceReach reach{data.world_T_approach_obstacle, data.world_T_approach_obstacle.inverse(), bound,
                             bound.radius_m + kClearanceZone_m + margin};
  for (const ClearanceSphere& sphere : data.approach_spheres) {
    const Vec3 centre = reach.centre(data, sphere);
    if (!reach.in_reach(sphere, centre)) continue;
    const Vec3 x = reach.object_T_world * centre;
    if (bound.useful && bound.lower(x) - sphere.radius_m >= margin + kClearanceZone_m) continue;
    const SurfacePoint sp = nearest_surface_point(object.shape, x);
    const double gap = sp.signed_distance_m - sphere.radius_m;
    if (gap >= margin + kClearanceZone_m) continue;
    add_row_when_closing(model, params, sphere, centre, data.world_T_approach_obstacle.rotation * sp.normal, gap,
                         margin, palm, data, rows);
  }
}

/// The link-clearance task, above the contact and null-space terms: every clearance sphere whose
/// gap to the object is below its margin (or closing in on it faster than an exponential approach
/// at gamma_c) gets a row d(gap)/dq; the step is changed within the least norm so that each row
/// gets its gap change: step += J^+ (rhs - J step). The closest spheres win when there are more
/// than kMaxClearanceRows. The margin is params.link_clearance_m (the palm and the links without
/// pads: hand_clearance_spheres).
void apply_link_clearance(const Model& model, const Params& params, const ObjectModel& object,
                          const Pose& world_T_object, const HandConfiguration& q, PlannerData& data) {
  const auto m_theta = static_cast<int>(q.theta_rad.size());
  const int n = m_theta + 6;
  const DistanceBound bound(object.shape);
  const double margin = params.link_clearance_m;
  const double reach_m = bound.radius_m + kClearanceZone_m + margin;
  const ClearanceReach reach{world_T_object, world_T_object.inverse(), bound, reach_m};
  const Vec3& palm = q.world_T_palm.translation_m;
  SurfacePoint seed_sp;
  const std::size_t seed = seed_clearance_gap(object, reach, data, seed_sp);
  int rows = 0;
  for (std::size_t i = 0; i < data.clearance_spheres.size(); ++i) {
    const ClearanceSphere& sphere = data.clearance_spheres[i];
    const Vec3 centre = reach.centre(data, sphere);
    if (!reach.in_reach(sphere, centre)) continue;
    const Vec3 x = reach.object_T_world * centre;
    if (i != seed && bound.useful) {
      const double lower = bound.lower(x) - sphere.radius_m;
      if (lower >= margin + kClearanceZone_m && lower >= data.clearance_min_gap_m) continue;
    }
    const SurfacePoint sp = i == seed ? seed_sp : nearest_surface_point(object.shape, x);
    const double gap = sp.signed_distance_m - sphere.radius_m;
    data.clearance_min_gap_m = std::min(data.clearance_min_gap_m, gap);
    if (gap >= margin + kClearanceZone_m) continue;
    add_row_when_closing(model, params, sphere, centre, world_T_object.rotation * sp.normal, gap, margin, palm, data,
                         rows);
  }
  if (data.approach_obstacle) add_approach_obstacle_rows(model, params, object, bound, palm, data, rows);
  data.clearance_rows = rows;
  if (rows == 0) return;
  solve_clearance(rows, n, data);
}

}  // namespace

void grasp_gradient(const Model& model, const Params& params, const HandConfiguration& q,
                    const ObjectModel& object, const Pose& world_T_object, PlannerData& data) {
  // The starting point of every probe.
  hand_forward_kinematics(model, q.world_T_palm, q.theta_rad, data.kin_at_q);
  data.probe_kin = data.kin_at_q;
  set_patch_radii(model, params.normal_patch, data.base_contacts);
  compute_contacts(model, data.probe_kin, object, world_T_object, data.base_contacts);
  grasp_gradient_at_base(model, params, q, object, world_T_object, data);
}


namespace {

/// d o_k / d x_k, d n_k / d x_k and d n_k / d (pad normal) (world frame) of every pad, by central
/// differences of the nearest-point query (and of the patch normal) along the object's axes, into
/// data.surface_jacobian. A point normal does not depend on the pad normal.
void surface_jacobians(const ObjectModel& object, const Pose& world_T_object, const ContactState& c, double h_m,
                       PlannerData& data) {
  const Mat3& R = world_T_object.rotation;
  for (Eigen::Index k = 0; k < c.distance_m.size(); ++k) {
    const Vec3 x = R.transpose() * (c.pad_point_world_m.col(k) - world_T_object.translation_m);
    const Vec3 pad_normal = R.transpose() * c.pad_normal_world.col(k);
    const double r = c.patch_radius_m[k];
    const bool patch = uses_patch_normal(object.shape, r);
    Mat3 Do, Dn, Dp = Mat3::Zero();
    for (int i = 0; i < 3; ++i) {
      const Vec3 e = h_m * Vec3::Unit(i);
      const SurfacePoint plus = nearest_surface_point(object.shape, x + e);
      const SurfacePoint minus = nearest_surface_point(object.shape, x - e);
      Do.col(i) = (plus.point_m - minus.point_m) / (2.0 * h_m);
      if (!patch) {
        Dn.col(i) = (plus.normal - minus.normal) / (2.0 * h_m);
        continue;
      }
      Dn.col(i) = (patch_normal(object.shape, x + e, pad_normal, r) - patch_normal(object.shape, x - e, pad_normal, r)) / (2.0 * h_m);
      Dp.col(i) = (patch_normal(object.shape, x, pad_normal + e, r) - patch_normal(object.shape, x, pad_normal - e, r)) / (2.0 * h_m);
    }
    data.surface_jacobian.block<3, 3>(0, 9 * k) = R * Do * R.transpose();
    data.surface_jacobian.block<3, 3>(0, 9 * k + 3) = R * Dn * R.transpose();
    data.surface_jacobian.block<3, 3>(0, 9 * k + 6) = R * Dp * R.transpose();
  }
}

/// The chain rule from the evaluation's partials (ws.partials at q) to d eps_grasp / dq.
void assemble_gradient(const Model& model, const Params& params, const HandConfiguration& q, PlannerData& data) {
  const EvaluationPartials& P = data.eval_ws.partials;
  const ContactState& c = data.contacts;
  const KinematicsData& kin = data.kin;
  const auto m_theta = static_cast<int>(q.theta_rad.size());
  const int m_c = model.pad_count();
  // Through o_k and n_k, every change of x_k: the total derivative by x_k.
  for (int k = 0; k < m_c; ++k) {
    data.gradient_x.col(k) = P.pad_point.col(k) + data.surface_jacobian.block<3, 3>(0, 9 * k).transpose() * P.object_point.col(k) +
                             data.surface_jacobian.block<3, 3>(0, 9 * k + 3).transpose() * P.object_normal.col(k);
    data.pad_normal_partial.col(k) = P.pad_normal.col(k) + data.surface_jacobian.block<3, 3>(0, 9 * k + 6).transpose() * P.object_normal.col(k);
  }
  const RobotModel& robot = model.robot;
  auto axis_of = [&](int col, bool& revolute) -> const Vec3& {
    const int j = robot.dof_joints[static_cast<size_t>(model.hand.finger_dofs[static_cast<size_t>(col)])];
    revolute = robot.joints[static_cast<size_t>(j)].type == JointType::Revolute;
    return kin.joint_axis_world[static_cast<size_t>(j)];
  };
  for (int d = 0; d < m_theta; ++d) {
    bool revolute_d = false;
    const Vec3& a_d = axis_of(d, revolute_d);
    double g = P.theta[d];
    for (int k : data.pads_below_theta[static_cast<size_t>(d)]) {
      const auto Jk = c.pad_jacobian.middleRows<3>(3 * k);
      g += data.gradient_x.col(k).dot(Jk.col(d));
      if (revolute_d) g += data.pad_normal_partial.col(k).dot(a_d.cross(Vec3(c.pad_normal_world.col(k))));
      // d J_k / d theta_d, column by column (the kinematic Hessian).
      for (int j = 0; j < m_theta; ++j) {
        Vec3 dJ = Vec3::Zero();
        if (data.column_subtree[static_cast<size_t>(j)] & (1u << d)) {  // j at or above d
          bool revolute_j = false;
          const Vec3& a_j = axis_of(j, revolute_j);
          if (revolute_j) dJ = a_j.cross(Vec3(Jk.col(d)));
        } else if ((data.column_subtree[static_cast<size_t>(d)] & (1u << j)) && revolute_d) {  // d above j
          dJ = a_d.cross(Vec3(Jk.col(j)));
        }
        g += P.pad_jacobian.block<3, 1>(3 * k, j).dot(dJ);
      }
    }
    data.gradient[d] = g;
  }
  // Palm translation (q in units of length_scale): every pad moves along.
  const Vec3 translation = data.gradient_x.rowwise().sum();
  data.gradient.segment<3>(m_theta) = translation * params.length_scale_m;
  // Palm rotation about the palm origin: g . (w x v) = w . (v x g) for every rotated vector v.
  const Vec3& palm = q.world_T_palm.translation_m;
  Vec3 rotation = c.palm_normal_world.cross(P.palm_normal);
  for (int k = 0; k < m_c; ++k) {
    rotation += Vec3(c.pad_point_world_m.col(k) - palm).cross(Vec3(data.gradient_x.col(k)));
    rotation += Vec3(c.pad_normal_world.col(k)).cross(Vec3(data.pad_normal_partial.col(k)));
    for (int j = 0; j < m_theta; ++j)
      rotation += Vec3(c.pad_jacobian.block<3, 1>(3 * k, j)).cross(Vec3(P.pad_jacobian.block<3, 1>(3 * k, j)));
  }
  data.gradient.tail<3>() = rotation;
  data.gradient_evaluations = 1;
}

}  // namespace

void grasp_gradient_analytic(const Model& model, const Params& params, const HandConfiguration& q,
                             const ObjectModel& object, const Pose& world_T_object, PlannerData& data) {
  hand_forward_kinematics(model, q.world_T_palm, q.theta_rad, data.kin);
  set_patch_radii(model, params.normal_patch, data.contacts);
  compute_contacts(model, data.kin, object, world_T_object, data.contacts);
  data.evaluation = evaluate(model, params, data.contacts, object, world_T_object, q.theta_rad, data.eval_ws, true);
  surface_jacobians(object, world_T_object, data.contacts, params.surface_jacobian_step_m, data);
  assemble_gradient(model, params, q, data);
}

namespace {

/// Contacts, evaluation (and, analytic, the gradient) and G at the current q (dimensionless palm
/// translation columns), and the damped inverse's factor G G^T + mu^2 I.
void evaluate_and_factor(const Model& model, const Params& params, const ObjectModel& object, const Pose& world_T_object,
                         const HandConfiguration& q, bool analytic, PlannerData& data) {
  const Eigen::Index m_theta = q.theta_rad.size();
  if (analytic)
    grasp_gradient_analytic(model, params, q, object, world_T_object, data);
  else
    data.evaluation = evaluate_configuration(model, params, q, object, world_T_object, data.kin, data.contacts,
                                             data.eval_ws);
  // eps_contact against the distances the contact term drives to (0 but for gripping pads).
  data.evaluation.contact = contact_evaluation(data.contacts.distance_m, data.distance_target_m, params.contact_weight);
  grasp_matrix_G(data.contacts, q.world_T_palm.translation_m, data.G);
  data.G.middleCols<3>(m_theta) *= params.length_scale_m;
  // Damped inverse: G^+ y = G^T (G G^T + mu^2 I)^-1 y.
  data.GGt.noalias() = data.G * data.G.transpose();
  data.GGt.diagonal().array() += params.damping_mu * params.damping_mu;
  data.llt.compute(data.GGt);
}

/// Contact term, Eqn (28): -gamma_c G^+ M_l (l - l_target), l_target = 0 but for gripping pads.
void contact_term(const Params& params, PlannerData& data) {
  data.tmp_mc = (data.contacts.distance_m - data.distance_target_m) * params.contact_weight;
  data.llt.solveInPlace(data.tmp_mc);
  data.contact_step.noalias() = data.G.transpose() * data.tmp_mc;
  data.contact_step *= -params.gamma_c_per_s;
}

/// The trust scale of the null-space step (docs/grasp-math.md section 7b). The step of this tick
/// reversing the last one (a negative dot product of the two projected directions) means that the
/// last step went past the minimum of eps_grasp along its line: a pad crossed a facet edge of a
/// mesh hull whose normals jump, or the step was too long for the curvature. The scale then
/// shrinks, so that the step decays near a stationary point instead of jumping across it every
/// tick; it grows back while the steps keep their direction. null_step_decay = 1: the fixed gain.
void adapt_null_step_scale(const Params& params, PlannerData& data) {
  if (params.null_step_decay >= 1.0) {
    data.null_step_scale = 1.0;
    return;
  }
  if (data.null_step.dot(data.previous_null_direction) < 0.0)
    data.null_step_scale = std::max(kMinNullStepScale, data.null_step_scale * params.null_step_decay);
  else
    data.null_step_scale = std::min(1.0, data.null_step_scale * params.null_step_recovery);
  data.previous_null_direction = data.null_step;
}

/// Null-space term, Eqn (28): -gamma_g (I - G^+ G) grad eps_grasp (zero when off).
void null_space_term(const Model& model, const Params& params, const ObjectModel& object, const Pose& world_T_object,
                     const HandConfiguration& q, bool null_space, bool analytic, PlannerData& data) {
  if (!null_space) {
    data.null_step.setZero();
    data.previous_null_direction.setZero();
    return;
  }
  if (!analytic) {
    // The probes start from the FK and contacts at q that evaluate_configuration just computed
    // (the same function of the same inputs: copies instead of a second computation).
    data.kin_at_q = data.kin;
    data.probe_kin = data.kin;
    data.base_contacts = data.contacts;
    grasp_gradient_at_base(model, params, q, object, world_T_object, data);
  }
  data.tmp_mc2.noalias() = data.G * data.gradient;
  data.llt.solveInPlace(data.tmp_mc2);
  data.null_step = data.gradient;
  data.null_step.noalias() -= data.G.transpose() * data.tmp_mc2;
  data.null_step *= -1.0;
  adapt_null_step_scale(params, data);
  data.null_step *= params.gamma_g * data.null_step_scale / (data.null_space_scaled ? std::max(1.0, data.evaluation.grasp) : 1.0);
}

/// The pose the contacts are planned on this tick (docs/grasp-math.md section 7c). For a free
/// hand with planner.trail_object, the object's motion that the palm's caps do not let the hand
/// follow this tick is taken back: the planner grasps a copy that trails the object at the hand's
/// speed, as the virtual object of the approach does, so that a jump of the object or of its
/// estimate moves the grasped surface no faster than the pads can follow (a pad never lands
/// across a thin wall). Otherwise the moved object itself.
Pose grasped_object_pose(const Params& params, const Pose& world_T_object, const PlannerData& data) {
  if (!data.free_hand || params.trail_object <= 0.5) return world_T_object;
  return displace(world_T_object, -data.pending_object_twist);
}

/// What the tick reports: the distances and eps_contact against the believed object, also while
/// the contacts are planned on a trailing copy (the paper's Fig. 12: eps_contact rises when the
/// object moves and falls as the hand follows); eps_grasp and the contacts are the copy's.
void report_against_object(const Model& model, const Params& params, const ObjectModel& object,
                           const Pose& world_T_object, const Pose& world_T_grasped, PlannerData& data) {
  if (world_T_grasped.translation_m == world_T_object.translation_m && world_T_grasped.rotation == world_T_object.rotation) {
    data.reported_distance_m = data.contacts.distance_m;
    return;
  }
  set_patch_radii(model, params.normal_patch, data.object_contacts);
  compute_contacts(model, data.kin, object, world_T_object, data.object_contacts);
  data.reported_distance_m = data.object_contacts.distance_m;
  data.evaluation.contact = contact_evaluation(data.reported_distance_m, data.distance_target_m, params.contact_weight);
}

/// The object-motion compensation of this tick, V_c^q dc: the pending object motion mapped to the
/// palm, within the palm's caps (it is first in line for them). What the caps leave stays pending.
Vec6 take_compensation(const Params& params, const Pose& world_T_object, const HandConfiguration& q,
                       PlannerData& data, PlanStepInfo& info) {
  const Vec3 palm = q.world_T_palm.translation_m;
  Vec6 compensation = object_to_palm_twist(palm, world_T_object.translation_m) * data.pending_object_twist;
  const double lin_cap = params.max_palm_speed_m_s * params.dt_s;
  const double ang_cap = params.max_palm_rate_rad_s * params.dt_s;
  double share = 1.0;
  if (compensation.head<3>().norm() > lin_cap) share = std::min(share, lin_cap / compensation.head<3>().norm());
  if (compensation.tail<3>().norm() > ang_cap) share = std::min(share, ang_cap / compensation.tail<3>().norm());
  if (share < 1.0) info.capped = true;
  compensation *= share;
  data.pending_object_twist *= (1.0 - share);
  info.compensation_m = compensation.head<3>().norm();
  return compensation;
}

/// The palm's motion: the compensation first, then the planned motion within what it left of
/// the caps.
void move_palm(const Params& params, const Vec6& compensation, HandConfiguration& q, const PlannerData& data,
               PlanStepInfo& info) {
  const double lin_cap = params.max_palm_speed_m_s * params.dt_s;
  const double ang_cap = params.max_palm_rate_rad_s * params.dt_s;
  Vec6 planned = palm_twist_from_q(data.step.tail<6>(), params.length_scale_m);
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
}

/// The finger joints: each step capped at max_joint_speed_rad_s, each joint kept inside its limits.
void move_fingers(const Model& model, const Params& params, HandConfiguration& q, const PlannerData& data,
                  PlanStepInfo& info) {
  const double joint_cap = params.max_joint_speed_rad_s * params.dt_s;
  for (Eigen::Index i = 0; i < q.theta_rad.size(); ++i) {
    double d = data.step[i];
    if (std::abs(d) > joint_cap) {
      d = std::copysign(joint_cap, d);
      info.capped = true;
    }
    const JointModel& joint = model.robot.joints[model.robot.dof_joints[model.hand.finger_dofs[i]]];
    q.theta_rad[i] = std::clamp(q.theta_rad[i] + d, joint.lower_rad, joint.upper_rad);
  }
}

}  // namespace

PlanStepInfo plan_step(const Model& model, const Params& params, const ObjectModel& object,
                       const Pose& world_T_object, const Vec6& object_twist, HandConfiguration& q,
                       PlannerData& data) {
  PlanStepInfo info;
  const bool null_space = params.gamma_g > 0.0 && data.null_space;
  const bool analytic = null_space && params.analytic_gradient > 0.5;
  data.pending_object_twist += object_twist;
  const Vec6 compensation = take_compensation(params, world_T_object, q, data, info);
  const Pose world_T_grasped = grasped_object_pose(params, world_T_object, data);
  evaluate_and_factor(model, params, object, world_T_grasped, q, analytic, data);
  report_against_object(model, params, object, world_T_object, world_T_grasped, data);
  if (params.weight_margin > 0.0)  // for the next tick's evaluations (a constant within this one's)
    track_margin_direction(data.contacts, world_T_grasped, object.rho_m,
                           {params.eval_friction, params.eval_torsion_m, params.margin_softness},
                           {static_cast<int>(params.margin_track_steps), static_cast<int>(params.margin_track_explorers)},
                           {data.eval_ws.margin_direction_object, data.eval_ws.margin_explorers_object,
                            data.eval_ws.margin_track_tick});
  contact_term(params, data);
  null_space_term(model, params, object, world_T_grasped, q, null_space, analytic, data);
  data.step = (data.contact_step + data.null_step) * params.dt_s;  // beta = dt
  data.clearance_rows = 0;
  if (data.link_clearance && params.link_clearance_m > 0.0) apply_link_clearance(model, params, object, world_T_grasped, q, data);
  move_palm(params, compensation, q, data, info);
  move_fingers(model, params, q, data, info);
  return info;
}

}  // namespace graspd::engine
