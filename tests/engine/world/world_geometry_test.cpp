// Tests of the world's collision geometry beyond single shapes: a non-convex object as a
// compound of its convex parts, the floor under the table, and the lost-object check.
#include <gtest/gtest.h>

#include <cmath>

#include "engine/world/world.hpp"
#include "world_models.hpp"

namespace graspd::engine {
namespace {

/// A robot whose one link is a ball of `radius_m` on a vertical slider (no torque: it falls),
/// its root at `top_m`; the ball is a hand link, so it collides with the object.
std::shared_ptr<Model> ball_on_slider(double radius_m, const Vec3& top_m, const ObjectModel& object,
                                      const Pose& world_T_object) {
  RobotModel robot;
  robot.name = "ball";
  robot.links.push_back(test::make_link("root", 1.0, Vec3::Zero(), Mat3::Identity() * 0.01));
  const double mass = 0.01;
  LinkModel ball = test::make_link("ball", mass, Vec3::Zero(), Mat3::Identity() * (0.4 * mass * radius_m * radius_m));
  LinkGeometry g;
  g.shape = Sphere{radius_m};
  ball.collisions.push_back(g);
  test::attach(robot, 0, ball, JointType::Prismatic, Pose::from_translation(top_m), Vec3::UnitZ(), -1.0, 0.0);
  auto model = test::scene_around(std::move(robot));
  model->hand.palm_link = 0;
  model->objects = {object};
  model->default_object = object.name;
  model->world_T_object_start = world_T_object;
  return model;
}

ObjectModel bracket_object(std::vector<std::string>& warnings) {
  return object_from_mesh(test::data_path("meshes/bracket.obj"), 0.5, 1.0, warnings);
}

TEST(WorldGeometry, BracketIsItsConvexPartsWithoutAWarning) {
  std::vector<std::string> warnings;
  const ObjectModel bracket = bracket_object(warnings);
  EXPECT_TRUE(warnings.empty()) << warnings.front();
  const auto* parts = std::get_if<ConvexParts>(&bracket.shape);
  ASSERT_NE(parts, nullptr);
  EXPECT_GE(parts->parts.size(), 2u);
}

TEST(WorldGeometry, BallDroppedIntoTheBracketsCornerRestsInsideIt) {
  std::vector<std::string> warnings;
  const ObjectModel bracket = bracket_object(warnings);
  // The bracket's file frame: horizontal leg z in [0, 1 cm], vertical leg x in [0, 1 cm]; the
  // object frame is its centroid. It stands on the table with the file frame's z = 0 on the top.
  const double table_top = TableModel{}.height_m;
  const Vec3 offset = load_mesh(test::data_path("meshes/bracket.obj"), 1.0, true).centroid_offset_m;
  const Vec3 file_origin(0.5, 0.0, table_top + 1e-4);
  const Pose world_T_object = Pose::from_translation(file_origin + offset);
  // The ball falls at x = 2.5 cm (file frame) from 12 cm up: the hull's slanted face
  // (x + z = 7 cm) would stop it at about z = 5.5 cm; the real leg's top at z = 1 cm + r.
  const double r = 0.008;
  const Vec3 top = file_origin + Vec3(0.025, 0.0, 0.12);
  auto model = ball_on_slider(r, top, bracket, world_T_object);
  World world(model, 0, model->defaults);
  WorldState state;
  resize_world_state(*model, state);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(1);
  world.reset(q, world_T_object);
  for (int i = 0; i < 1500; ++i) world.step(0.001);
  world.read(state);
  ASSERT_TRUE(world.finite());
  const double ball_z_file = top.z() + state.joint_position_rad[0] - file_origin.z();
  EXPECT_NEAR(ball_z_file, 0.01 + r, 2.5e-3) << "the ball rests on the leg, inside the corner";
  EXPECT_LT(std::abs(state.joint_velocity_rad_s[0]), 0.05);
  // The bracket stayed where it stood.
  EXPECT_LT((state.world_T_object.translation_m - world_T_object.translation_m).norm(), 3e-3);
}

TEST(WorldGeometry, ObjectPushedOffTheTableLandsOnTheFloor) {
  auto model = test::scene_around(RobotModel{});
  model->robot.links.push_back(test::make_link("root", 1.0, Vec3::Zero(), Mat3::Identity() * 0.01));
  model->floor_height_m = 0.1;
  model->objects = {test::make_object("ball", Sphere{0.03})};
  const TableModel& t = model->table;
  const Pose start = Pose::from_translation({t.centre_xy_m.x() + t.half_extents_m.x() + 0.2, 0.0, 0.9});
  World world(model, 0, model->defaults);
  world.reset(Eigen::VectorXd::Zero(0), start);
  for (int i = 0; i < 2000; ++i) world.step(0.001);
  WorldState state;
  resize_world_state(*model, state);
  world.read(state);
  EXPECT_NEAR(state.world_T_object.translation_m.z(), 0.1 + 0.03, 2e-3);
  EXPECT_EQ(object_lost(*model, 0, state.world_T_object, false), ObjectLoss::BelowTable);
}

TEST(WorldGeometry, ObjectLostWhenOffTheTableAndOutOfTheHand) {
  auto model = test::scene_around(RobotModel{});
  model->objects = {test::make_object("ball", Sphere{0.03})};
  const TableModel& t = model->table;
  const Vec3 centre(t.centre_xy_m.x(), t.centre_xy_m.y(), t.height_m + 0.03);
  const auto at = [](const Vec3& p) { return Pose::from_translation(p); };
  EXPECT_EQ(object_lost(*model, 0, at(centre), false), ObjectLoss::None);
  EXPECT_EQ(object_lost(*model, 0, at(centre + Vec3(0, 0, 0.3)), false), ObjectLoss::None);  // lifted
  EXPECT_EQ(object_lost(*model, 0, at(centre - Vec3(0, 0, 0.059)), false), ObjectLoss::None);
  EXPECT_EQ(object_lost(*model, 0, at(centre - Vec3(0, 0, 0.061)), false), ObjectLoss::BelowTable);
  EXPECT_EQ(object_lost(*model, 0, at(centre - Vec3(0, 0, 0.061)), true), ObjectLoss::None);  // held
  const Vec3 off_edge = centre + Vec3(t.half_extents_m.x() + 0.031, 0, 0);
  EXPECT_EQ(object_lost(*model, 0, at(off_edge), false), ObjectLoss::OutsideWorkspace);
  EXPECT_EQ(object_lost(*model, 0, at(off_edge - Vec3(0.002, 0, 0)), false), ObjectLoss::None);
  EXPECT_EQ(object_lost(*model, 0, at(centre + Vec3(0, 0, kWorkspaceHeight_m + 0.01)), false),
            ObjectLoss::OutsideWorkspace);
  EXPECT_STREQ(object_loss_name(ObjectLoss::BelowTable), "below_table");
  EXPECT_STREQ(object_loss_name(ObjectLoss::OutsideWorkspace), "outside_workspace");
}

}  // namespace
}  // namespace graspd::engine
