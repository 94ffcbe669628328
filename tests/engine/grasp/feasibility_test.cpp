// Grasp feasibility (engine/grasp/feasibility): the object's extent against closed forms, the
// hands' spans from their kinematics, and the refusals with their reasons: a 30 cm sphere is too
// wide for every test hand, a 2 mm plate too flat, an object too heavy for a weak grip. (A refused
// lift is not attempted: tests/engine/scenario/test_hands_test.cpp.)
#include <gtest/gtest.h>

#include <cmath>

#include "engine/grasp/feasibility.hpp"
#include "support/test_support.hpp"

namespace graspd::engine {
namespace {

constexpr const char* kHands[] = {"config/pinch2.json", "config/quad3.json", "config/five_light.json",
                                  "config/default_hand_test_objects.json"};
constexpr const char* kBuiltIn[] = {"sphere", "box", "cylinder", "capsule", "ellipsoid", "bottle", "mug", "rock"};

/// The object where the scene puts it, its lowest point on the table.
Pose resting(const Model& model, int object) {
  Pose p = model.world_T_object_start;
  const Shape& shape = model.objects[static_cast<std::size_t>(object)].shape;
  p.translation_m.z() = model.table.height_m + 0.5 * extent_along_m(shape, p, Vec3::UnitZ());
  return p;
}

TEST(Feasibility, ExtentsMatchClosedForms) {
  const Pose identity;
  EXPECT_NEAR(extent_along_m(Box{Vec3(0.01, 0.02, 0.03)}, identity, Vec3::UnitX()), 0.02, 1e-12);
  EXPECT_NEAR(extent_along_m(Box{Vec3(0.01, 0.02, 0.03)}, identity, Vec3(1, 1, 0).normalized()), 0.03 * std::sqrt(2.0),
              1e-12);
  EXPECT_NEAR(extent_along_m(Cylinder{0.02, 0.05}, identity, Vec3::UnitZ()), 0.1, 1e-12);
  EXPECT_NEAR(extent_along_m(Cylinder{0.02, 0.05}, identity, Vec3::UnitY()), 0.04, 1e-12);
  EXPECT_NEAR(extent_along_m(Capsule{0.02, 0.03}, identity, Vec3::UnitZ()), 0.1, 1e-12);
  EXPECT_NEAR(extent_along_m(Ellipsoid{Vec3(0.04, 0.03, 0.02)}, identity, Vec3::UnitY()), 0.06, 1e-12);
  // A box turned a quarter about z: its x extent is its y size.
  Pose turned;
  turned.rotation = Eigen::AngleAxisd(M_PI / 2, Vec3::UnitZ()).toRotationMatrix();
  EXPECT_NEAR(extent_along_m(Box{Vec3(0.01, 0.02, 0.03)}, turned, Vec3::UnitX()), 0.04, 1e-12);
}

TEST(Feasibility, EveryTestHandGraspsTheBuiltInObjects) {
  for (const char* config : kHands) {
    auto model = load_model(test::data_path(config));
    const HandReach reach = hand_reach(*model, model->defaults);
    EXPECT_GE(reach.fingers_with_pads, 2) << config;
    EXPECT_GT(reach.span_max_m, 0.06) << config;
    EXPECT_LT(reach.span_min_m, reach.span_max_m) << config;
    EXPECT_GT(reach.arm_reach_m, 0.3) << config;
    for (const char* name : kBuiltIn) {
      const int o = model->object_index(name);
      const GraspFeasibility f = grasp_feasibility(*model, model->defaults, o, resting(*model, o));
      EXPECT_TRUE(f.feasible) << config << " " << name << ": " << f.reason;
      EXPECT_TRUE(f.reason.empty());
    }
  }
}

TEST(Feasibility, RefusesWhatNoTestHandCanHoldWithAReason) {
  for (const char* config : kHands) {
    auto model = load_model(test::data_path(config));
    const int big = model->object_index("big_sphere");
    const GraspFeasibility wide = grasp_feasibility(*model, model->defaults, big, resting(*model, big));
    EXPECT_FALSE(wide.feasible) << config;
    EXPECT_EQ(wide.code, "too_wide") << config;
    EXPECT_NE(wide.reason.find("the object is 30.0 cm wide; this hand spans at most"), std::string::npos) << wide.reason;
    const int plate = model->object_index("plate");
    const GraspFeasibility flat = grasp_feasibility(*model, model->defaults, plate, resting(*model, plate));
    EXPECT_FALSE(flat.feasible) << config;
    EXPECT_EQ(flat.code, "too_flat") << config << " " << flat.reason;
    // The bar is long but narrow: it is grasped across.
    const int bar = model->object_index("bar");
    const GraspFeasibility across = grasp_feasibility(*model, model->defaults, bar, resting(*model, bar));
    EXPECT_NEAR(across.object_width_m, 0.025, 1e-9);
  }
}

TEST(Feasibility, AWeakGripRefusesAHeavyObject) {
  auto model = load_model(test::data_path("config/default_hand_test_objects.json"));
  Params weak = model->defaults;
  weak.grip_force_N = 0.1;  // 3 pads x 0.1 N x friction 1 against the rock's 1.96 N
  const int rock = model->object_index("rock");
  const GraspFeasibility f = grasp_feasibility(*model, weak, rock, resting(*model, rock));
  EXPECT_FALSE(f.feasible);
  EXPECT_EQ(f.code, "too_heavy");
  EXPECT_NEAR(f.weight_N, 0.2 * weak.gravity_m_s2, 1e-9);
  EXPECT_LT(f.hold_capacity_N, f.weight_N);
  EXPECT_NE(f.reason.find("weighs 1.96 N"), std::string::npos) << f.reason;
}

}  // namespace
}  // namespace graspd::engine
