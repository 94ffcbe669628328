// The grasp eps_grasp optimises is a good grasp: headless fig12 on every built-in object with the
// default hand and the 2- and 4-finger test hands ends in force closure, with a Ferrari-Canny
// epsilon higher than the contact term alone (planner.gamma_g = 0) gives. Prints the table of
// docs/grasp-math.md (final eps_grasp, epsilon, force closure, net-wrench residual, each with and
// without the null-space term).
#include <gtest/gtest.h>

#include <cstdio>

#include "engine/grasp/quality.hpp"
#include "engine/scenario/scenario.hpp"
#include "support/test_support.hpp"

namespace graspd::engine {
namespace {

struct Fig12Quality {
  double eps_grasp = 0;
  GraspQuality quality;
  Vec3 normal_sum = Vec3::Zero();
};

Fig12Quality run_fig12(const Model& model, int object, const Params& params) {
  const SessionSetup setup = make_setup(model, "fig12", params, object, 1, 6.0);
  auto session = make_session(model, setup);
  run_to_end(model, *session);
  const SessionData& d = *session;
  Fig12Quality r;
  r.eps_grasp = d.planner.evaluation.grasp;
  const FrictionModel friction{params.quality_friction, static_cast<int>(params.quality_cone_edges), params.quality_torsion_m,
                               false};
  r.quality = grasp_quality(d.planner.contacts, d.grasp_target.translation_m,
                            model.objects[static_cast<size_t>(object)].rho_m, friction);
  r.normal_sum = d.planner.contacts.object_normal_world.rowwise().sum();
  return r;
}

struct Hand {
  const char* name;
  std::string config;
};

// Issue 14's target: fig12's null-space optimum is a force-closure grasp for every built-in object
// and the three hands, with a Ferrari-Canny epsilon higher than the contact term alone gives, and
// the three pads' unit normals on the sphere sum to less than 0.1 (docs/grasp-math.md 10e: it
// holds since the patch normal stopped counting samples inside the object). eps_grasp itself is
// not asserted lower: the two descents can end in different basins. The two-finger rows are near
// ties at the soft-finger torsion's cap (0.03333 against 0.03332 on the sphere); the runs are
// deterministic, so the test is too.
TEST(GraspQuality, Fig12EndsInForceClosureBetterThanWithoutTheNullSpace) {
  const Hand hands[] = {{"default", test::default_config()},
                        {"two_finger", test::data_path("config/two_finger.json")},
                        {"four_finger", test::data_path("config/four_finger.json")}};
  std::printf("| hand | object | eps_grasp | epsilon | force closure | residual | eps_grasp (gamma_g=0) | epsilon | force closure | residual |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  for (const Hand& hand : hands) {
    auto model = load_model(hand.config);
    for (int o = 0; o < static_cast<int>(model->objects.size()); ++o) {
      Params contact_only = model->defaults;
      contact_only.gamma_g = 0.0;
      const Fig12Quality with = run_fig12(*model, o, model->defaults);
      const Fig12Quality without = run_fig12(*model, o, contact_only);
      const std::string& object = model->objects[static_cast<size_t>(o)].name;
      std::printf("| %s | %s | %.4g | %.4g | %s | %.3g | %.4g | %.4g | %s | %.3g |\n", hand.name, object.c_str(),
                  with.eps_grasp, with.quality.epsilon_l1, with.quality.force_closure ? "yes" : "no",
                  with.quality.net_wrench_residual, without.eps_grasp, without.quality.epsilon_l1,
                  without.quality.force_closure ? "yes" : "no", without.quality.net_wrench_residual);
      EXPECT_TRUE(with.quality.force_closure) << hand.name << " " << object;
      EXPECT_GT(with.quality.epsilon_l1, without.quality.epsilon_l1) << hand.name << " " << object;
      if (std::string(hand.name) == "default" && object == "sphere")
        EXPECT_LT(with.normal_sum.norm(), 0.1) << "three pads on the sphere: the unit normals balance";
    }
  }
}

}  // namespace
}  // namespace graspd::engine

#include "engine/grasp/profile.hpp"

namespace graspd::engine {
namespace {

// --profile paper in fig12 (headless) and lift (physical): the session runs with every departure
// at its paper value, read back from the running session's parameters and planner.
TEST(PaperProfile, Fig12AndLiftRunWithEveryDepartureOff) {
  auto model = load_model(test::default_config());
  Params paper = model->defaults;
  apply_profile(paper, "paper");
  for (const char* scenario : {"fig12", "lift"}) {
    const bool physics = std::string(scenario) == "lift";
    const SessionSetup setup = make_setup(*model, scenario, paper, model->object_index("sphere"), 1, 0.3, physics);
    auto session = make_session(*model, setup);
    run_to_end(*model, *session);
    const Params& p = session->params;
    for (const ProfileEntry& e : profile_entries("paper")) {
      const ParamSpec* spec = find_param(e.key);
      ASSERT_NE(spec, nullptr) << e.key;
      EXPECT_EQ(p.*(spec->member), e.value) << scenario << " " << e.key;
    }
    EXPECT_EQ(p.max_palm_rate_rad_s, model->defaults.max_palm_rate_rad_s) << scenario << ": no palm rate cap";
    EXPECT_FALSE(session->planner.null_space_scaled) << scenario;
    // eps_grasp is the sum of Eqn (18): no term of graspd's.
    const Evaluation& e = session->planner.evaluation;
    EXPECT_EQ(e.equilibrium + e.margin + e.pad_alignment + e.grip_balance + e.joint_limit_barrier + e.self_collision_barrier, 0.0)
        << scenario;
  }
}

}  // namespace
}  // namespace graspd::engine

namespace graspd::engine {
namespace {

// What of the target holds and runs in CI: with the default hand, fig12's null-space optimum is a
// force-closure grasp on every built-in object, with a small net-wrench residual, and the three
// pads on the sphere balance.
TEST(GraspQuality, Fig12EndsInForceClosureOnEveryBuiltInObject) {
  auto model = load_model(test::default_config());
  for (int o = 0; o < static_cast<int>(model->objects.size()); ++o) {
    const Fig12Quality with = run_fig12(*model, o, model->defaults);
    const std::string& object = model->objects[static_cast<size_t>(o)].name;
    EXPECT_TRUE(with.quality.force_closure) << object;
    EXPECT_GT(with.quality.epsilon_l1, 0.1) << object;
    EXPECT_LT(with.quality.net_wrench_residual, 0.05) << object;
    if (object == "sphere") EXPECT_LT(with.normal_sum.norm(), 0.1) << "three pads on the sphere: the unit normals balance";
  }
}

}  // namespace
}  // namespace graspd::engine

