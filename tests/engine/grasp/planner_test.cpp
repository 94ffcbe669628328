#include "engine/grasp/planner.hpp"

#include <gtest/gtest.h>

#include "support/test_support.hpp"

namespace graspd::engine {
namespace {

HandConfiguration start_near(const Model& m, const Pose& world_T_object) {
  HandConfiguration q;
  q.theta_rad = Eigen::Map<const Eigen::VectorXd>(m.hand.home_finger_rad.data(), m.finger_dof_count());
  q.world_T_palm.rotation = Eigen::AngleAxisd(M_PI, Vec3::UnitX()).toRotationMatrix();
  q.world_T_palm.translation_m = world_T_object.translation_m - q.world_T_palm.rotation * m.hand.grasp_centre_palm_m +
                                 Vec3(0.01, -0.005, 0.01);
  return q;
}

// From a start near the object the contact distances close (eps_contact -> 0), and the null-space
// term ends with a lower eps_grasp than the contact term alone (gamma_g = 0), for every object shape.
TEST(Planner, ConvergesFromNearTheObject) {
  auto m = load_model(test::default_config());
  PlannerData data;
  resize_planner(*m, data);
  Pose object_pose;
  object_pose.translation_m = {0.5, 0.0, 0.8};
  Params contact_only = m->defaults;
  contact_only.gamma_g = 0.0;
  for (const ObjectModel& object : test::every_shape()) {
    HandConfiguration q = start_near(*m, object_pose);
    for (int i = 0; i < 3000; ++i) plan_step(*m, contact_only, object, object_pose, Vec6::Zero(), q, data);
    const double grasp_contact_only = data.evaluation.grasp;
    q = start_near(*m, object_pose);
    plan_step(*m, m->defaults, object, object_pose, Vec6::Zero(), q, data);
    const Evaluation first = data.evaluation;
    double grasp_at_1s = 0;
    for (int i = 0; i < 3000; ++i) {
      plan_step(*m, m->defaults, object, object_pose, Vec6::Zero(), q, data);
      if (i == 999) grasp_at_1s = data.evaluation.grasp;
    }
    EXPECT_LT(data.evaluation.contact, 1e-6) << object.name << " first " << first.contact;
    EXPECT_LT(data.evaluation.grasp, grasp_contact_only) << object.name;
    // No rise after the first second beyond a chatter of 2% (a hull's normals jump at its edges,
    // so its eps_grasp is not smooth).
    EXPECT_LE(data.evaluation.grasp, grasp_at_1s * 1.02 + 1e-9) << object.name;
  }
}

// The contact term alone closes l geometrically: l_{k+1} ~ (1 - dt gamma_c) l_k.
TEST(Planner, ContactTermDecaysAtGammaC) {
  auto m = load_model(test::default_config());
  PlannerData data;
  resize_planner(*m, data);
  Params p = m->defaults;
  p.gamma_g = 0.0;
  p.max_palm_speed_m_s = p.max_joint_speed_rad_s = p.max_palm_rate_rad_s = 100.0;
  Pose object_pose;
  object_pose.translation_m = {0.5, 0.0, 0.8};
  const ObjectModel object = test::every_shape()[0];
  HandConfiguration q = start_near(*m, object_pose);
  plan_step(*m, p, object, object_pose, Vec6::Zero(), q, data);
  const double l0 = data.contacts.distance_m.norm();
  const int steps = 20;  // each call evaluates at q, then steps: the last one sees q after `steps` steps
  for (int i = 0; i < steps; ++i) plan_step(*m, p, object, object_pose, Vec6::Zero(), q, data);
  const double expected = l0 * std::pow(1.0 - p.dt_s * p.gamma_c_per_s, steps - 1);
  EXPECT_NEAR(data.contacts.distance_m.norm(), expected, 0.05 * expected);
  EXPECT_LT(data.contacts.distance_m.norm(), 0.8 * l0);
}

// With the object moving, the compensation term carries the palm: contact distances stay put.
TEST(Planner, CompensationFollowsAMovingObject) {
  auto m = load_model(test::default_config());
  PlannerData data;
  resize_planner(*m, data);
  Params p = m->defaults;
  Pose object_pose;
  object_pose.translation_m = {0.5, 0.0, 0.8};
  const ObjectModel object = test::every_shape()[2];
  HandConfiguration q = start_near(*m, object_pose);
  for (int i = 0; i < 1500; ++i) plan_step(*m, p, object, object_pose, Vec6::Zero(), q, data);
  ASSERT_LT(data.evaluation.contact, 1e-6);
  Vec6 dc;
  dc << 0.0002, -0.0001, 0.0001, 0.0, 0.0, 0.002;  // 0.2 m/s and 2 rad/s, per 1 ms step
  double worst = 0;
  for (int i = 0; i < 200; ++i) {
    object_pose = displace(object_pose, dc);
    plan_step(*m, p, object, object_pose, dc, q, data);
    worst = std::max(worst, data.evaluation.contact);
  }
  EXPECT_LT(worst, 1e-5);
}

// A jump faster than the palm's cap (3 cm in one tick; the cap is 0.6 mm a tick): a free hand
// plans on a copy that trails the object by what the cap leaves pending, and reports its distances
// against the object; the copy catches up in 3 cm / 0.6 mm = 50 ticks and merges exactly. A solid
// hand (no free_hand) and planner.trail_object 0 plan on the jumped object at once.
TEST(Planner, AFreeHandGraspsACopyThatTrailsAJump) {
  auto m = load_model(test::default_config());
  const ObjectModel object = test::every_shape()[0];
  Pose object_pose;
  object_pose.translation_m = {0.5, 0.0, 0.8};
  const Vec3 jump(0.0, 0.03, 0.0);
  struct Outcome {
    double planned_contact_after_jump = 0, reported_contact_after_jump = 0;
    int ticks_to_merge = -1;
  };
  auto run = [&](bool free_hand, double trail) {
    Params p = m->defaults;
    p.trail_object = trail;
    PlannerData data;
    resize_planner(*m, data);
    data.free_hand = free_hand;
    HandConfiguration q = start_near(*m, object_pose);
    Pose pose = object_pose;
    for (int i = 0; i < 1500; ++i) plan_step(*m, p, object, pose, Vec6::Zero(), q, data);
    EXPECT_LT(data.evaluation.contact, 1e-6);
    Vec6 dc = Vec6::Zero();
    dc.head<3>() = jump;
    pose.translation_m += jump;
    plan_step(*m, p, object, pose, dc, q, data);
    Outcome o;
    o.reported_contact_after_jump = data.evaluation.contact;
    o.planned_contact_after_jump = contact_evaluation(data.contacts.distance_m, data.distance_target_m, p.contact_weight);
    for (int i = 1; i < 200 && o.ticks_to_merge < 0; ++i) {
      plan_step(*m, p, object, pose, Vec6::Zero(), q, data);
      if (data.pending_object_twist.isZero(0.0)) o.ticks_to_merge = i + 1;
    }
    EXPECT_EQ(data.reported_distance_m, data.contacts.distance_m) << "merged: the copy is the object";
    return o;
  };
  const Outcome trailing = run(true, 1.0);
  // The copy is where the hand can follow to: its contacts stay closed (the 0.6 mm of this tick),
  // while the distances to the object (reported) open by the jump.
  EXPECT_LT(trailing.planned_contact_after_jump, 1e-6);
  EXPECT_GT(trailing.reported_contact_after_jump, 1e-5);
  EXPECT_GE(trailing.ticks_to_merge, 50);
  EXPECT_LE(trailing.ticks_to_merge, 51);  // the last share may round to a remainder of 1e-19 m
  for (const auto& [free_hand, trail] : {std::pair{false, 1.0}, std::pair{true, 0.0}}) {
    const Outcome at_once = run(free_hand, trail);
    EXPECT_EQ(at_once.planned_contact_after_jump, at_once.reported_contact_after_jump) << free_hand << " " << trail;
    EXPECT_GT(at_once.planned_contact_after_jump, 1e-5);
  }
}

bool carries_pad(const Model& m, int link) {
  for (const PadModel& pad : m.hand.pads)
    if (pad.link == link) return true;
  return false;
}

// The clearance spheres cover the collision geometry of the palm and the finger links: every point
// on a link cylinder's axis lies within a sphere radius of a sphere of that link. The links that
// carry pads are the contact term's, whole: the link-clearance task has no sphere on them, the
// approach obstacle's set (keep_pad_spheres) covers them too.
TEST(Planner, ClearanceSpheresCoverTheHandLinks) {
  auto m = load_model(test::default_config());
  for (const bool keep_pad_spheres : {false, true}) {
    const std::vector<ClearanceSphere> spheres = hand_clearance_spheres(*m, keep_pad_spheres);
    ASSERT_FALSE(spheres.empty());
    std::vector<int> links{m->hand.palm_link};
    for (int j : m->hand.subtree_joints) links.push_back(m->robot.joints[static_cast<size_t>(j)].child_link);
    int checked = 0, pad_links = 0;
    for (int link : links) {
      const bool covered = keep_pad_spheres || !carries_pad(*m, link);
      pad_links += carries_pad(*m, link) ? 1 : 0;
      for (const LinkGeometry& g : m->robot.links[static_cast<size_t>(link)].collisions) {
        const auto* cyl = std::get_if<Cylinder>(&g.shape);
        if (!cyl) continue;
        for (int i = 0; i <= 20; ++i) {
          const Vec3 x = g.link_T_geometry * Vec3(0, 0, cyl->half_length_m * (-1.0 + 0.1 * i));
          double nearest = 1.0;
          for (const ClearanceSphere& s : spheres)
            if (s.link == link) nearest = std::min(nearest, (s.centre_link_m - x).norm() - s.radius_m);
          if (covered) {
            EXPECT_LE(nearest, 1e-9) << m->robot.links[static_cast<size_t>(link)].name << " point " << i;
          } else {
            EXPECT_EQ(nearest, 1.0) << m->robot.links[static_cast<size_t>(link)].name << " has a sphere";
          }
          ++checked;
        }
      }
    }
    EXPECT_GT(checked, 100);
    EXPECT_EQ(pad_links, 3) << "the default hand's three distal phalanges";
    for (const ClearanceSphere& s : spheres) EXPECT_GT(s.radius_m, 0.0);
  }
}

// Smallest gap between the object and a clearance sphere (on a link without a pad).
double min_link_gap_m(const Model& m, const PlannerData& data, const ObjectModel& object, const Pose& world_T_object) {
  double gap = 1.0;
  for (const ClearanceSphere& s : hand_clearance_spheres(m)) {
    const Vec3 centre = data.kin.world_T_link[static_cast<size_t>(s.link)] * s.centre_link_m;
    gap = std::min(gap, nearest_surface_point(object.shape, world_T_object.inverse() * centre).signed_distance_m -
                            s.radius_m);
  }
  return gap;
}

// The paper's free-floating hand ends with links inside a big object; with the link-clearance task
// (physical sessions) the same start ends with every link outside it, the pads still closing in.
TEST(Planner, LinkClearanceKeepsTheLinksOutOfTheObject) {
  auto m = load_model(test::default_config());
  Pose object_pose;
  object_pose.translation_m = {0.5, 0.0, 0.8};
  ObjectModel object = test::every_shape()[0];
  object.shape = Box{Vec3(0.045, 0.045, 0.04)};
  double gap_without = 0, gap_with = 0, contact_with = 0, contact_first = 0;
  int rows_seen = 0;
  for (const bool clearance : {false, true}) {
    PlannerData data;
    resize_planner(*m, data);
    data.link_clearance = clearance;
    HandConfiguration q = start_near(*m, object_pose);
    plan_step(*m, m->defaults, object, object_pose, Vec6::Zero(), q, data);
    contact_first = data.evaluation.contact;
    for (int i = 0; i < 3000; ++i) {
      plan_step(*m, m->defaults, object, object_pose, Vec6::Zero(), q, data);
      if (clearance) rows_seen = std::max(rows_seen, data.clearance_rows);
    }
    plan_step(*m, m->defaults, object, object_pose, Vec6::Zero(), q, data);  // FK at the final q
    (clearance ? gap_with : gap_without) = min_link_gap_m(*m, data, object, object_pose);
    if (clearance) contact_with = data.evaluation.contact;
  }
  EXPECT_LT(gap_without, -0.005) << "the free-floating hand was expected to pass through the box";
  EXPECT_GT(gap_with, -0.001);
  EXPECT_GT(rows_seen, 0);
  EXPECT_LE(rows_seen, kMaxClearanceRows);
  EXPECT_LT(contact_with, 0.1 * contact_first);
}

}  // namespace
}  // namespace graspd::engine
