#include "engine/model/model.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <filesystem>
#include <set>
#include <fstream>

#include "support/test_support.hpp"

namespace graspd::engine {
namespace {

std::string load_error(const std::string& path) {
  try {
    load_model(path);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "no error";
}

TEST(Model, DefaultSceneHasTheArmAndTheThreeFingerHand) {
  auto m = load_model(test::default_config());
  EXPECT_EQ(m->hand.arm_dofs.size(), 7u);
  EXPECT_EQ(m->finger_dof_count(), 8);
  ASSERT_EQ(m->hand.fingers.size(), 3u);
  std::vector<size_t> joints_per_finger;
  for (const FingerModel& f : m->hand.fingers) joints_per_finger.push_back(f.dofs.size());
  std::sort(joints_per_finger.begin(), joints_per_finger.end());
  EXPECT_EQ(joints_per_finger, (std::vector<size_t>{2, 3, 3}));
  EXPECT_GE(m->pad_count(), 3);
  for (const PadModel& pad : m->hand.pads) {
    EXPECT_GE(pad.finger, 0) << pad.name;
    EXPECT_FALSE(pad.chain.empty()) << pad.name;
    EXPECT_NEAR(pad.normal_link.norm(), 1.0, 1e-12);
  }
  for (const LinkModel& link : m->robot.links) {
    if (link.mass_kg == 0.0) continue;
    const Eigen::SelfAdjointEigenSolver<Mat3> eig(link.inertia_kg_m2);
    EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0) << link.name;
  }
  for (int dof : m->hand.finger_dofs) {
    const JointModel& j = m->robot.joints[m->robot.dof_joints[dof]];
    EXPECT_LT(j.lower_rad, j.upper_rad) << j.name;
    EXPECT_GT(j.effort_limit, 0.0) << j.name;
    EXPECT_GT(j.velocity_limit, 0.0) << j.name;
  }
  // Objects: every primitive kind and meshes, all with positive mass and inertia.
  std::set<std::string> kinds;
  for (const ObjectModel& o : m->objects) {
    kinds.insert(shape_kind(o.shape));
    EXPECT_GT(o.mass_kg, 0.0);
    EXPECT_GT(o.inertia_kg_m2.trace(), 0.0) << o.name;
    EXPECT_GT(o.rho_m, 0.005) << o.name;
  }
  for (const char* k : {"sphere", "box", "cylinder", "capsule", "ellipsoid", "mesh"}) EXPECT_TRUE(kinds.count(k)) << k;
  EXPECT_GE(m->object_index(m->default_object), 0);
}

TEST(Model, NonConvexMeshLoadsAsItsConvexPartsWithoutAHullWarning) {
  // The mug is not convex: it is decomposed (HACD) into convex parts, so neither the planner nor
  // ODE grasps its hull, and no "grasping uses its convex hull" warning is due.
  auto m = load_model(test::default_config());
  const int mug = m->object_index("mug");
  ASSERT_GE(mug, 0);
  const auto* parts = std::get_if<ConvexParts>(&m->objects[static_cast<std::size_t>(mug)].shape);
  ASSERT_NE(parts, nullptr) << "the mug must keep its shape as convex parts";
  EXPECT_GE(parts->parts.size(), 2u);
  for (const std::string& w : m->warnings) EXPECT_EQ(w.find("uses its convex hull"), std::string::npos) << w;
}

TEST(Model, ConvexMeshesStayTheirHull) {
  // The bottle and the rock are convex meshes: one hull each, no decomposition.
  auto m = load_model(test::default_config());
  for (const char* name : {"bottle", "rock"}) {
    const int i = m->object_index(name);
    ASSERT_GE(i, 0) << name;
    EXPECT_NE(std::get_if<ConvexHull>(&m->objects[static_cast<std::size_t>(i)].shape), nullptr) << name;
  }
}

TEST(Model, OtherHandsLoad) {
  for (const char* config : {"config/two_finger.json", "config/four_finger.json"}) {
    auto m = load_model(test::data_path(config));
    EXPECT_TRUE(m->hand.arm_dofs.empty()) << config;
    EXPECT_NE(m->hand.fingers.size(), 3u) << config;
    EXPECT_GE(m->pad_count(), 2) << config;
  }
}

TEST(Model, BadFilesNameTheFileAndTheProblem) {
  const std::string malformed = load_error(test::data_path("bad/malformed_urdf_scene.json"));
  EXPECT_NE(malformed.find("malformed.urdf"), std::string::npos) << malformed;
  EXPECT_NE(malformed.find("malformed URDF"), std::string::npos) << malformed;

  const std::string pad = load_error(test::data_path("bad/pad_on_missing_link_scene.json"));
  EXPECT_NE(pad.find("pad_on_missing_link.json"), std::string::npos) << pad;
  EXPECT_NE(pad.find("not in"), std::string::npos) << pad;

  const std::string nan = load_error(test::data_path("bad/nan_pose.json"));
  EXPECT_NE(nan.find("nan_pose.json"), std::string::npos) << nan;

  const std::string mesh = load_error(test::data_path("bad/missing_mesh_scene.json"));
  EXPECT_NE(mesh.find("missing_mesh.json"), std::string::npos) << mesh;

  const std::string missing = load_error(test::data_path("bad/does_not_exist.json"));
  EXPECT_NE(missing.find("does_not_exist.json"), std::string::npos) << missing;
  EXPECT_NE(missing.find("not found"), std::string::npos) << missing;
}

TEST(Model, UnknownObjectNameIsAnErrorListingTheKnownOnes) {
  try {
    load_model_with_object(test::default_config(), "teapot");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("teapot"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("sphere"), std::string::npos);
  }
}

TEST(Model, MeshPathBecomesTheDefaultObject) {
  auto m = load_model_with_object(test::default_config(), test::source_path("assets/objects/meshes/rock.ply"));
  EXPECT_EQ(m->default_object, "rock");
  EXPECT_EQ(std::string(shape_kind(m->objects[m->object_index("rock")].shape)), "mesh");
}

}  // namespace
}  // namespace graspd::engine
