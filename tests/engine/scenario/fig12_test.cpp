// fig12 (the paper's Fig. 12 in numbers): approach through the virtual object, converge, and
// re-converge after the object jump and after the new estimate.
#include <gtest/gtest.h>

#include "engine/scenario/scenario.hpp"
#include "support/test_support.hpp"

namespace graspd::engine {
namespace {

struct Fig12Run {
  std::unique_ptr<SessionData> session;
  ConvergenceReport report;
};

Fig12Run run_fig12(const Model& model, const std::string& object, const Params& params) {
  const SessionSetup setup = make_setup(model, "fig12", params, model.object_index(object), 1, 6.0);
  Fig12Run r;
  r.session = make_session(model, setup);
  run_to_end(model, *r.session);
  r.report = convergence_report(*r.session);
  return r;
}

void expect_fig12_converges(const Model& model, const std::string& object) {
  const Fig12Run r = run_fig12(model, object, model.defaults);
  const SessionData& d = *r.session;
  // The hand started at least 20 cm away from the object.
  const Vec3 start_grasp_centre = d.setup.world_T_palm * model.hand.grasp_centre_palm_m;
  EXPECT_GE((start_grasp_centre - d.setup.world_T_object.translation_m).norm(), 0.2);
  EXPECT_GE(r.report.initial_convergence_s, 0.0) << object << ": never converged";
  EXPECT_LE(r.report.initial_convergence_s, 1.5) << object;
  ASSERT_EQ(r.report.recoveries.size(), 2u) << object;
  for (const auto& rec : r.report.recoveries) {
    // Both values spike after the jump; the 5 mm shift of the estimate moves eps_grasp, and
    // eps_contact unless it is nearly tangential to every contact face (the box held on its +-y
    // faces; the mug where the friction-cone eps_grasp places the pads: a peak of only 15 times
    // the value before, 1.1e-6) ...
    const bool tangential_shift = object == "box" || object == "mug";
    if (rec.event.type == EventType::ObjectJump || !tangential_shift) {
      EXPECT_GT(rec.eps_contact_peak, 100 * std::max(rec.eps_contact_before, 1e-9)) << object << " " << event_name(rec.event.type);
    }
    const double grasp_swing = std::max(rec.eps_grasp_peak - rec.eps_grasp_before, rec.eps_grasp_before - rec.eps_grasp_low);
    // The 3 cm jump is faster than the palm's cap: the planner grasps a copy that trails the
    // object (planner.trail_object), so the pads keep the side of the surface they were on and
    // the grasp stays as good (without the copy, eps_grasp peaks at 1.5e4 on the mug: a pad lands
    // inside the cup, Fig12.WithoutTheTrailingCopy...).
    if (rec.event.type == EventType::ObjectJump) {
      EXPECT_LT(rec.eps_grasp_peak, rec.eps_grasp_before * 10) << object << ": the grasp is kept through the jump";
      EXPECT_LT(r.report.recoveries[1].eps_grasp_before, rec.eps_grasp_before * 1.25) << object << ": and as good after it";
    } else
      EXPECT_GT(grasp_swing, 1e-4 * rec.eps_grasp_before) << object << ": eps_grasp must react to the new estimate";
    // ... and eps_contact is below 1e-6 again within 0.5 s.
    EXPECT_GE(rec.recovery_s, 0.0) << object << " " << event_name(rec.event.type);
    EXPECT_LE(rec.recovery_s, 0.5) << object << " " << event_name(rec.event.type);
  }
  EXPECT_EQ(d.events_dropped, 0u);
}

class Fig12EveryObject : public ::testing::TestWithParam<std::string> {};

TEST_P(Fig12EveryObject, ConvergesAndRecovers) {
  static auto model = load_model(test::default_config());
  expect_fig12_converges(*model, GetParam());
}

INSTANTIATE_TEST_SUITE_P(BuiltIn, Fig12EveryObject,
                         ::testing::Values("sphere", "box", "cylinder", "capsule", "ellipsoid", "bottle", "mug", "rock"));

TEST(Fig12, MeshFileGivenByPath) {
  auto model = load_model_with_object(test::default_config(), test::source_path("assets/objects/meshes/cube.gltf"));
  expect_fig12_converges(*model, model->default_object);
}

// The paper's planner (planner.trail_object 0) plans on the jumped object at once: eps_grasp rises
// after the jump, and on the mug a pad that was on the outer wall lands inside the cup (the jump
// of 3 cm is longer than the 5 mm wall is thick): eps_grasp peaks at 1.5e4, against 5.1 with the
// trailing copy, which keeps the pads on the side they were on. Since the patch normals stopped
// counting samples inside the object (docs/grasp-math.md 5c), the grasp without the copy recovers
// from it and also ends in force closure (residual 0.004; it ended out of closure before).
TEST(Fig12, WithoutTheTrailingCopyAJumpCanPutAPadThroughAThinWall) {
  auto model = load_model(test::default_config());
  Params paper = model->defaults;
  paper.trail_object = 0.0;
  for (const char* object : {"sphere", "box"}) {
    const Fig12Run r = run_fig12(*model, object, paper);
    ASSERT_EQ(r.report.recoveries.size(), 2u) << object;
    const auto& jump = r.report.recoveries[0];
    EXPECT_EQ(jump.event.type, EventType::ObjectJump);
    EXPECT_GT(jump.eps_grasp_peak, jump.eps_grasp_before * 1.01) << object << ": eps_grasp rises after the jump";
  }
  const Fig12Run trailing = run_fig12(*model, "mug", model->defaults);
  const Fig12Run at_once = run_fig12(*model, "mug", paper);
  ASSERT_EQ(trailing.report.recoveries.size(), 2u);
  ASSERT_EQ(at_once.report.recoveries.size(), 2u);
  const auto& kept = trailing.report.recoveries[0];
  const auto& crossed = at_once.report.recoveries[0];
  EXPECT_LT(kept.eps_grasp_peak, 2.0 * kept.eps_grasp_before) << "the mug with the trailing copy";
  EXPECT_GT(crossed.eps_grasp_peak, 100.0 * crossed.eps_grasp_before) << "the mug without the copy: a pad across the wall";
  const nlohmann::json quality = run_summary(*model, *trailing.session)["quality"];
  EXPECT_TRUE(quality["force_closure"].get<bool>()) << "the mug with the trailing copy";
  EXPECT_LT(quality["net_wrench_residual"].get<double>(), 0.05);
}

// The null-space term works: without it (gamma_g = 0) the final eps_grasp is higher.
TEST(Fig12, NullSpaceTermLowersEpsGrasp) {
  auto model = load_model(test::default_config());
  for (const char* object : {"sphere", "box", "cylinder"}) {
    const Fig12Run with = run_fig12(*model, object, model->defaults);
    Params off = model->defaults;
    off.gamma_g = 0.0;
    const Fig12Run without = run_fig12(*model, object, off);
    const auto& rec_with = with.session->recording;
    const auto& rec_without = without.session->recording;
    const double g_with = rec_with.at(rec_with.size() - 1, rec_with.column("eps_grasp"));
    const double g_without = rec_without.at(rec_without.size() - 1, rec_without.column("eps_grasp"));
    // (With the friction-cone form and the equilibrium term the gap is smaller than with the
    // frictionless Gram functions: sphere 3.33 against 3.38, box 2.45 against 3.01.)
    EXPECT_LT(g_with, 0.99 * g_without) << object << ": with " << g_with << ", without " << g_without;
    // Both still close the contact distances.
    EXPECT_LT(rec_without.at(rec_without.size() - 1, rec_without.column("eps_contact")), 1e-6) << object;
  }
}

TEST(Fig12, OtherHandsConverge) {
  for (const char* config : {"config/two_finger.json", "config/four_finger.json"}) {
    auto model = load_model(test::data_path(config));
    const Fig12Run r = run_fig12(*model, model->default_object, model->defaults);
    EXPECT_GE(r.report.initial_convergence_s, 0.0) << config;
    EXPECT_LE(r.report.initial_convergence_s, 1.5) << config;
    for (const auto& rec : r.report.recoveries) {
      EXPECT_GE(rec.recovery_s, 0.0) << config;
      EXPECT_LE(rec.recovery_s, 0.5) << config;
    }
  }
}

TEST(Fig12, SameSeedSameRecording) {
  auto model = load_model(test::default_config());
  const Fig12Run a = run_fig12(*model, "ellipsoid", model->defaults);
  const Fig12Run b = run_fig12(*model, "ellipsoid", model->defaults);
  ASSERT_EQ(a.session->recording.size(), b.session->recording.size());
  std::ostringstream ca, cb;
  a.session->recording.write_csv(ca);
  b.session->recording.write_csv(cb);
  EXPECT_EQ(ca.str(), cb.str());
}

TEST(Fig12, SummaryHoldsFinalValuesEventsAndConvergence) {
  auto model = load_model(test::default_config());
  const Fig12Run r = run_fig12(*model, "sphere", model->defaults);
  const nlohmann::json s = run_summary(*model, *r.session);
  EXPECT_TRUE(s["success"].get<bool>());
  EXPECT_LT(s["final"]["eps_contact"].get<double>(), 1e-6);
  bool jump = false, belief = false;
  for (const auto& e : s["events"]) {
    if (e["type"] == "object_jump") jump = std::abs(e["t"].get<double>() - 2.0) < 1e-9;
    if (e["type"] == "belief_shift") belief = std::abs(e["t"].get<double>() - 4.0) < 1e-9;
  }
  EXPECT_TRUE(jump);
  EXPECT_TRUE(belief);
  EXPECT_EQ(s["convergence"]["recoveries"].size(), 2u);
}

TEST(Scenario, UnknownScenarioNamesTheKnownOnes) {
  auto model = load_model(test::default_config());
  try {
    make_setup(*model, "fly", model->defaults, 0, 1, 1.0);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("fig12"), std::string::npos);
  }
}

}  // namespace
}  // namespace graspd::engine
