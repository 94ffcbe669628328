// The test hands and objects of tests/data (hands and objects unlike the default: 2-5 fingers,
// 2-3 phalanges, pads on middle phalanges, 5-15 g links, a 6-axis arm; a bracket, a torus, a 2 mm
// plate, a 30 cm sphere and bar, a 1 cm cube) load, and the headless fig12 runs on every pair.
#include <gtest/gtest.h>

#include <cmath>

#include "engine/scenario/scenario.hpp"
#include "support/test_support.hpp"

namespace graspd::engine {
namespace {

struct HandCase {
  const char* config;
  int fingers;
  int pads;
  int arm_dofs;
};

constexpr HandCase kHands[] = {
    {"config/pinch2.json", 2, 2, 6},
    {"config/quad3.json", 4, 8, 6},
    {"config/five_light.json", 5, 7, 7},
    {"config/default_hand_test_objects.json", 3, 3, 7},
};
constexpr const char* kObjects[] = {"sphere", "bracket", "torus", "plate", "big_sphere", "bar", "small_cube"};

TEST(TestHands, LoadWithTheirFingersPadsAndArms) {
  for (const HandCase& h : kHands) {
    auto model = load_model(test::data_path(h.config));
    EXPECT_EQ(static_cast<int>(model->hand.fingers.size()), h.fingers) << h.config;
    EXPECT_EQ(model->pad_count(), h.pads) << h.config;
    EXPECT_EQ(static_cast<int>(model->hand.arm_dofs.size()), h.arm_dofs) << h.config;
    for (const char* object : kObjects) EXPECT_GE(model->object_index(object), 0) << h.config << " " << object;
    // The non-convex test objects keep their shape (no hull warning for them).
    for (const std::string& w : model->warnings) {
      EXPECT_EQ(w.find("bracket"), std::string::npos) << w;
      EXPECT_EQ(w.find("torus"), std::string::npos) << w;
    }
  }
  // Light links: the five-finger hand's phalanges weigh 5-15 g; quad3's pads sit on middle phalanges.
  auto five = load_model(test::data_path("config/five_light.json"));
  for (int dof : five->hand.finger_dofs) {
    const JointModel& j = five->robot.joints[five->robot.dof_joints[dof]];
    const double m = five->robot.links[j.child_link].mass_kg;
    EXPECT_GE(m, 0.005 - 1e-12) << j.name;
    EXPECT_LE(m, 0.015 + 1e-12) << j.name;
  }
  auto quad = load_model(test::data_path("config/quad3.json"));
  int middle_pads = 0;
  for (const PadModel& p : quad->hand.pads)
    middle_pads += quad->robot.links[p.link].name.find("_middle") != std::string::npos ? 1 : 0;
  EXPECT_EQ(middle_pads, 4);
}

TEST(TestHands, HeadlessFig12RunsOnEveryHandAndObject) {
  for (const HandCase& h : kHands) {
    auto model = load_model(test::data_path(h.config));
    for (const char* object : kObjects) {
      const SessionSetup setup = make_setup(*model, "fig12", model->defaults, model->object_index(object), 1, 3.0);
      auto session = make_session(*model, setup);
      run_to_end(*model, *session);
      EXPECT_EQ(session->tick, 3000) << h.config << " " << object;
      const Recording& rec = session->recording;
      ASSERT_GT(rec.size(), 0u);
      const int c = rec.column("eps_contact");
      ASSERT_GE(c, 0);
      EXPECT_TRUE(std::isfinite(rec.at(rec.size() - 1, c))) << h.config << " " << object;
      const ConvergenceReport report = convergence_report(*session);
      std::printf("%-42s %-11s eps_contact %.3g initial convergence %.3f s\n", h.config, object,
                  rec.at(rec.size() - 1, c), report.initial_convergence_s);
    }
  }
}

}  // namespace
}  // namespace graspd::engine
