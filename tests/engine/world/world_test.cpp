#include "engine/world/world.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <thread>

#include "engine/kinematics/kinematics.hpp"
#include "world_models.hpp"

namespace graspd::engine {
namespace {

constexpr double kG = 9.81;
using Vec2 = Eigen::Vector2d;

/// Lowest z of a shape placed at `world_T_shape` (its support point along -z).
double lowest_point_z(const Shape& shape, const Pose& p) {
  const double zc = p.translation_m.z();
  const Vec3 down_in_shape = p.rotation.row(2).transpose();  // R^T e_z
  return std::visit(
      [&](const auto& s) -> double {
        using S = std::decay_t<decltype(s)>;
        if constexpr (std::is_same_v<S, Sphere>) {
          return zc - s.radius_m;
        } else if constexpr (std::is_same_v<S, Box>) {
          return zc - down_in_shape.cwiseAbs().dot(s.half_extents_m);
        } else if constexpr (std::is_same_v<S, Cylinder>) {
          const double uz = std::abs(down_in_shape.z());
          return zc - (s.half_length_m * uz + s.radius_m * std::sqrt(std::max(0.0, 1 - uz * uz)));
        } else if constexpr (std::is_same_v<S, Capsule>) {
          return zc - (s.half_length_m * std::abs(down_in_shape.z()) + s.radius_m);
        } else if constexpr (std::is_same_v<S, Ellipsoid>) {
          return zc - s.radii_m.cwiseProduct(down_in_shape).norm();
        } else if constexpr (std::is_same_v<S, ConvexParts>) {
          return lowest_point_z(Shape(s.hull), p);
        } else {
          double z = std::numeric_limits<double>::infinity();
          for (const Vec3& v : s.vertices_m) z = std::min(z, (p * v).z());
          return z;
        }
      },
      shape);
}

Eigen::VectorXd random_joints(const RobotModel& robot, std::mt19937& rng) {
  Eigen::VectorXd q(robot.dof_count());
  for (int d = 0; d < q.size(); ++d) {
    const JointModel& j = robot.joints[robot.dof_joints[d]];
    q[d] = std::uniform_real_distribution<double>(j.lower_rad, j.upper_rad)(rng);
  }
  return q;
}

Pose far_away_pose() { return Pose::from_translation({-1.0, -1.0, 2.0}); }

TEST(World, RejectsANullModelAndABadObjectIndex) {
  auto model = test::pendulum_model(0.5, 0.3, 1e-3);
  EXPECT_THROW(World(nullptr, 0, model->defaults), std::invalid_argument);
  EXPECT_THROW(World(model, -1, model->defaults), std::invalid_argument);
  EXPECT_THROW(World(model, static_cast<int>(model->objects.size()), model->defaults), std::invalid_argument);
  World world(model, 0, model->defaults);
  EXPECT_THROW(world.reset(Eigen::VectorXd::Zero(3), Pose{}), std::invalid_argument);
  EXPECT_THROW(world.set_joint_torques(Eigen::VectorXd::Zero(2)), std::invalid_argument);
  EXPECT_THROW(world.step(0.0), std::invalid_argument);
}

// Every body carries the URDF mass, centre of mass and inertia of its links (links on fixed
// joints merged into their parent's body, by the parallel-axis theorem), computed here in the
// world frame from the URDF and compared with what ODE holds.
void expect_bodies_match_links(const std::shared_ptr<const Model>& model, const Eigen::VectorXd& q) {
  World world(model, 0, model->defaults);
  world.reset(q, far_away_pose());
  const RobotModel& robot = model->robot;
  KinematicsData kin;
  resize_kinematics(robot, kin);
  forward_kinematics(robot, model->world_T_robot_base, q, kin);
  std::vector<int> carrier(robot.links.size());
  for (size_t l = 0; l < robot.links.size(); ++l) {
    const int pj = robot.links[l].parent_joint;
    carrier[l] = (pj >= 0 && robot.joints[pj].type == JointType::Fixed) ? carrier[robot.joints[pj].parent_link]
                                                                          : static_cast<int>(l);
  }
  int checked = 0;
  for (size_t c = 0; c < robot.links.size(); ++c) {
    if (carrier[c] != static_cast<int>(c)) continue;
    double mass = 0;
    Vec3 moment = Vec3::Zero();
    for (size_t l = 0; l < robot.links.size(); ++l)
      if (carrier[l] == static_cast<int>(c)) {
        mass += robot.links[l].mass_kg;
        moment += robot.links[l].mass_kg * (kin.world_T_link[l] * robot.links[l].link_T_com.translation_m);
      }
    const BodyMassProperties body = world.link_body_mass(static_cast<int>(c));
    if (mass == 0) {
      double lightest = std::numeric_limits<double>::infinity();
      for (const LinkModel& link : robot.links)
        if (link.mass_kg > 0) lightest = std::min(lightest, link.mass_kg);
      EXPECT_DOUBLE_EQ(body.mass_kg, std::max(1e-3, 0.1 * lightest)) << robot.links[c].name << ": a massless link gets a light body";
      continue;
    }
    const Vec3 com = moment / mass;
    Mat3 inertia = Mat3::Zero();
    for (size_t l = 0; l < robot.links.size(); ++l) {
      if (carrier[l] != static_cast<int>(c)) continue;
      const LinkModel& link = robot.links[l];
      const Pose world_T_com = kin.world_T_link[l] * link.link_T_com;
      const Vec3 d = world_T_com.translation_m - com;
      inertia += world_T_com.rotation * link.inertia_kg_m2 * world_T_com.rotation.transpose() +
                 link.mass_kg * (d.squaredNorm() * Mat3::Identity() - d * d.transpose());
    }
    EXPECT_NEAR(body.mass_kg, mass, 1e-12) << robot.links[c].name;
    EXPECT_LT((body.com_world_m - com).norm(), 1e-9) << robot.links[c].name;
    EXPECT_LT((body.inertia_world_kg_m2 - inertia).norm(), 1e-9 * std::max(1.0, inertia.norm())) << robot.links[c].name;
    ++checked;
  }
  EXPECT_GT(checked, 0);
  const ObjectModel& object = model->objects[0];
  const BodyMassProperties o = world.object_body_mass();
  EXPECT_DOUBLE_EQ(o.mass_kg, object.mass_kg);
  EXPECT_LT((o.inertia_world_kg_m2 - object.inertia_kg_m2).norm(), 1e-12);
}

TEST(World, BodyMassPropertiesEqualTheUrdf) {
  auto model = test::scene_model();
  std::mt19937 rng(5);
  expect_bodies_match_links(model, random_joints(model->robot, rng));
  auto chain = test::chain_model();
  expect_bodies_match_links(chain, random_joints(chain->robot, rng));
}

TEST(World, WristAndPalmShareOneBody) {
  auto model = test::scene_model();
  World world(model, 0, model->defaults);
  const int palm = model->hand.palm_link;
  const int wrist = model->robot.joints[model->robot.links[palm].parent_joint].parent_link;
  ASSERT_EQ(model->robot.joints[model->robot.links[palm].parent_joint].type, JointType::Fixed);
  EXPECT_NEAR(world.link_body_mass(palm).mass_kg, model->robot.links[palm].mass_kg + model->robot.links[wrist].mass_kg, 1e-12);
  // Bodies: one per movable joint, the root, and the object.
  EXPECT_EQ(world.body_count(), model->robot.dof_count() + 2);
}

void expect_read_equals_reset(const std::shared_ptr<const Model>& model, int trials) {
  World world(model, 0, model->defaults);
  WorldState state;
  resize_world_state(*model, state);
  KinematicsData kin;
  resize_kinematics(model->robot, kin);
  std::mt19937 rng(17);
  for (int t = 0; t < trials; ++t) {
    const Eigen::VectorXd q = random_joints(model->robot, rng);
    Pose object = far_away_pose();
    object.rotation = rotation_from_rpy(0.1 * t, 0.2, -0.3);
    world.reset(q, object);
    world.read(state);
    EXPECT_LT((state.joint_position_rad - q).cwiseAbs().maxCoeff(), 1e-9) << "trial " << t;
    EXPECT_LT(state.joint_velocity_rad_s.cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((state.world_T_object.translation_m - object.translation_m).norm(), 1e-12);
    EXPECT_LT((state.world_T_object.rotation - object.rotation).norm(), 1e-9);
    forward_kinematics(model->robot, model->world_T_robot_base, state.joint_position_rad, kin);
    for (size_t l = 0; l < model->robot.links.size(); ++l) {
      const Pose sim = world.world_T_link(static_cast<int>(l));
      EXPECT_LT((sim.translation_m - kin.world_T_link[l].translation_m).norm(), 1e-9) << model->robot.links[l].name;
      EXPECT_LT((sim.rotation - kin.world_T_link[l].rotation).norm(), 1e-9) << model->robot.links[l].name;
    }
  }
}

TEST(World, ReadJointPositionsEqualResetAndMatchForwardKinematics) {
  expect_read_equals_reset(test::scene_model(), 20);
  expect_read_equals_reset(test::chain_model(), 20);
}

TEST(World, JointPositionsStayConsistentWithTheBodiesWhileMoving) {
  // After steps, the angles ODE reports and the body poses must still agree through FK.
  auto model = test::chain_model();
  World world(model, 0, model->defaults);
  std::mt19937 rng(3);
  world.reset(random_joints(model->robot, rng), far_away_pose());
  WorldState state;
  resize_world_state(*model, state);
  KinematicsData kin;
  resize_kinematics(model->robot, kin);
  for (int i = 0; i < 300; ++i) world.step(0.001);
  world.read(state);
  EXPECT_GT(state.joint_velocity_rad_s.cwiseAbs().maxCoeff(), 0.1) << "the chain should be swinging";
  // What remains is dWorldQuickStep's joint error (tenths of a millimetre at most).
  forward_kinematics(model->robot, model->world_T_robot_base, state.joint_position_rad, kin);
  for (size_t l = 0; l < model->robot.links.size(); ++l)
    EXPECT_LT((world.world_T_link(static_cast<int>(l)).translation_m - kin.world_T_link[l].translation_m).norm(), 2e-4)
        << model->robot.links[l].name;
}

TEST(World, PositiveTorqueAndForceMoveTheirJointsPositively) {
  auto model = test::chain_model();
  Params params = model->defaults;
  params.gravity_m_s2 = 0;
  World world(model, 0, params);
  WorldState state;
  resize_world_state(*model, state);
  for (int d = 0; d < model->robot.dof_count(); ++d) {
    world.reset(Eigen::VectorXd::Zero(model->robot.dof_count()), far_away_pose());
    Eigen::VectorXd tau = Eigen::VectorXd::Zero(model->robot.dof_count());
    tau[d] = 0.01;
    world.set_joint_torques(tau);
    for (int i = 0; i < 20; ++i) world.step(0.001);
    world.read(state);
    EXPECT_GT(state.joint_position_rad[d], 1e-6) << "dof " << d;
    EXPECT_GT(state.joint_velocity_rad_s[d], 1e-5) << "dof " << d;
    EXPECT_DOUBLE_EQ(state.joint_torque_Nm[d], 0.01);
  }
}

TEST(World, TorquesAreClampedToTheEffortLimits) {
  auto model = test::scene_model();
  World world(model, 0, model->defaults);
  WorldState state;
  resize_world_state(*model, state);
  const Eigen::VectorXd tau = Eigen::VectorXd::Constant(model->robot.dof_count(), 1e6);
  world.set_joint_torques(tau);
  world.read(state);
  for (int d = 0; d < model->robot.dof_count(); ++d)
    EXPECT_DOUBLE_EQ(state.joint_torque_Nm[d], model->robot.joints[model->robot.dof_joints[d]].effort_limit);
  world.set_joint_torques(-tau);
  world.read(state);
  for (int d = 0; d < model->robot.dof_count(); ++d)
    EXPECT_DOUBLE_EQ(state.joint_torque_Nm[d], -model->robot.joints[model->robot.dof_joints[d]].effort_limit);
}

TEST(World, ContinuousHingeIsFollowedAcrossPi) {
  auto base = test::pendulum_model(0.5, 0.3, 1e-3);
  base->robot.joints[0].lower_rad = -4 * std::numbers::pi;
  base->robot.joints[0].upper_rad = 4 * std::numbers::pi;
  Params params = base->defaults;
  params.gravity_m_s2 = 0;
  World world(base, 0, params);
  Eigen::VectorXd q(1);
  q << 3.0;
  world.reset(q, far_away_pose());
  world.set_joint_torques(Eigen::VectorXd::Constant(1, 0.05));
  WorldState state;
  resize_world_state(*base, state);
  double previous = 3.0;
  for (int i = 0; i < 3000; ++i) {
    world.step(0.001);
    world.read(state);
    ASSERT_GT(state.joint_position_rad[0], previous - 1e-12) << "the angle must grow monotonically, step " << i;
    previous = state.joint_position_rad[0];
  }
  EXPECT_GT(previous, 2 * std::numbers::pi) << "the bob turned past pi and on";
  // Reset to an angle beyond pi reads back unwrapped.
  q << 5.0;
  world.reset(q, far_away_pose());
  world.read(state);
  EXPECT_NEAR(state.joint_position_rad[0], 5.0, 1e-9);
}

TEST(World, FreeFallMatchesTheAnalyticTrajectory) {
  auto model = test::pendulum_model(0.5, 0.3, 1e-3);
  World world(model, 0, model->defaults);
  WorldState state;
  resize_world_state(*model, state);
  const Pose start = Pose::from_translation({-1.0, 0.5, 1.5});  // off the table
  // dt = 1 ms: ODE's semi-implicit Euler, z_n = z0 - g dt^2 n (n + 1) / 2, exactly.
  world.reset(home_joint_positions_rad(*model), start);
  const double dt = 1e-3;
  for (int n = 1; n <= 200; ++n) {
    world.step(dt);
    world.read(state);
    ASSERT_NEAR(state.world_T_object.translation_m.z(), 1.5 - kG * dt * dt * n * (n + 1) / 2, 1e-9) << "step " << n;
  }
  EXPECT_NEAR(state.object_twist[2], -kG * 0.2, 1e-9);
  EXPECT_LT((state.world_T_object.translation_m.head<2>() - start.translation_m.head<2>()).norm(), 1e-12);
  EXPECT_EQ(state.contact_count, 0);
  // A small step converges to the continuous z0 - g t^2 / 2 (the error is g t dt / 2).
  world.reset(home_joint_positions_rad(*model), start);
  const double fine_dt = 5e-7;
  const int steps = static_cast<int>(std::lround(0.2 / fine_dt));
  double worst = 0;
  for (int n = 1; n <= steps; ++n) {
    world.step(fine_dt);
    if (n % 1000 == 0) {
      world.read(state);
      const double t = n * fine_dt;
      worst = std::max(worst, std::abs(state.world_T_object.translation_m.z() - (1.5 - kG * t * t / 2)));
    }
  }
  EXPECT_LT(worst, 1e-6);
}

TEST(World, PendulumSmallAnglePeriod) {
  const double m = 0.5, d = 0.3, i_com = 2e-3;
  auto model = test::pendulum_model(m, d, i_com);
  World world(model, 0, model->defaults);
  WorldState state;
  resize_world_state(*model, state);
  Eigen::VectorXd q(1);
  q << 0.05;
  world.reset(q, far_away_pose());
  const double dt = 1e-3;
  std::vector<double> crossings;  // downward zero crossings, interpolated
  double previous = 0.05;
  for (int n = 1; n <= 6000 && crossings.size() < 4; ++n) {
    world.step(dt);
    world.read(state);
    const double a = state.joint_position_rad[0];
    if (previous > 0 && a <= 0) crossings.push_back((n - 1 + previous / (previous - a)) * dt);
    previous = a;
  }
  ASSERT_EQ(crossings.size(), 4u);
  const double measured = (crossings.back() - crossings.front()) / 3;
  const double expected = 2 * std::numbers::pi * std::sqrt((i_com + m * d * d) / (m * kG * d));
  EXPECT_NEAR(measured, expected, 0.01 * expected) << "measured " << measured << " s, expected " << expected << " s";
}

struct DropCase {
  std::string name;
  ObjectModel object;
  Mat3 rotation;
  bool rolls;  ///< may keep rolling or rocking (ODE has no rolling resistance here)
};

std::vector<DropCase> drop_cases() {
  const auto shapes = test::every_shape();  // sphere, box, cylinder, capsule, ellipsoid, hull
  const double half_pi = std::numbers::pi / 2;
  std::vector<DropCase> cases = {
      {"sphere", shapes[0], Mat3::Identity(), false},
      {"box", shapes[1], Mat3::Identity(), false},
      {"box on its side", shapes[1], rotation_from_rpy(0, half_pi, 0), false},
      {"cylinder standing", shapes[2], Mat3::Identity(), false},
      {"cylinder lying", shapes[2], rotation_from_rpy(half_pi, 0, 0.3), true},
      {"capsule upright (topples)", shapes[3], rotation_from_rpy(0.05, 0, 0), true},
      {"capsule lying", shapes[3], rotation_from_rpy(half_pi, 0, 0), true},
      {"ellipsoid flat", shapes[4], Mat3::Identity(), true},
      {"ellipsoid tilted", shapes[4], rotation_from_rpy(0.3, 0.2, 0), true},
      {"hull", shapes[5], Mat3::Identity(), false},
      {"hull tilted", shapes[5], rotation_from_rpy(0.4, -0.3, 0.2), false}};
  std::vector<std::string> warnings;
  for (const auto& [mesh, scale] : {std::pair{"octahedron.ply", 0.03}, {"cube.obj", 0.02}, {"tetra.stl", 0.06}})
    cases.push_back({mesh, object_from_mesh(test::data_path(std::string("meshes/") + mesh), 0.15, scale, warnings),
                     rotation_from_rpy(0.2, 0.1, 0.0), false});
  return cases;
}

// Every object kind falls onto the table and comes to rest on it: its lowest point at the
// table top (within 1 mm), still (rolling shapes: no vertical motion), over the table.
TEST(World, EveryObjectKindComesToRestOnTheTable) {
  for (const DropCase& c : drop_cases()) {
    auto model = test::pendulum_model(0.5, 0.3, 1e-3);
    model->objects = {c.object};
    World world(model, 0, model->defaults);
    Pose start;
    start.rotation = c.rotation;
    start.translation_m = {0.5, 0.1, 0};
    start.translation_m.z() = model->table.height_m + 0.02 - lowest_point_z(c.object.shape, start);
    world.reset(home_joint_positions_rad(*model), start);
    WorldState state;
    resize_world_state(*model, state);
    for (int n = 0; n < 2000; ++n) world.step(0.001);
    world.read(state);
    const double lowest = lowest_point_z(c.object.shape, state.world_T_object);
    EXPECT_NEAR(lowest, model->table.height_m, 1e-3) << c.name;
    EXPECT_LT(std::abs(state.object_twist[2]), 5e-3) << c.name;
    if (!c.rolls) {
      EXPECT_LT(state.object_twist.head<3>().norm(), 5e-3) << c.name;
      EXPECT_LT(state.object_twist.tail<3>().norm(), 5e-2) << c.name;
    }
    EXPECT_TRUE(state.object_on_table) << c.name;
    EXPECT_GT(state.contact_count, 0) << c.name;
    EXPECT_LT((state.world_T_object.translation_m.head<2>() - start.translation_m.head<2>()).norm(), 0.1) << c.name;
    EXPECT_TRUE(world.finite()) << c.name;
  }
}

// The scene's own objects (primitives and meshes) each come to rest on the table (dropped 1 cm,
// clear of the hand).
TEST(World, EveryObjectOfTheSceneRestsOnTheTable) {
  auto scene = test::scene_model();
  ASSERT_FALSE(scene->objects.empty());
  for (int i = 0; i < static_cast<int>(scene->objects.size()); ++i) {
    const ObjectModel& object = scene->objects[i];
    World world(scene, i, scene->defaults);
    Pose start = scene->world_T_object_start;
    start.translation_m.head<2>() = Vec2(0.7, 0.25);
    if (std::holds_alternative<Capsule>(object.shape)) start.rotation = rotation_from_rpy(std::numbers::pi / 2, 0, 0);  // not on its tip
    start.translation_m.z() = scene->table.height_m + 0.01 - lowest_point_z(object.shape, Pose{start.rotation, Vec3::Zero()});
    world.reset(test::palm_down_joints(*scene), start);
    WorldState state;
    resize_world_state(*scene, state);
    Eigen::VectorXd tau(scene->robot.dof_count());
    const Eigen::VectorXd q = test::palm_down_joints(*scene);
    for (int n = 0; n < 2000; ++n) {
      world.read(state);
      test::pd_torques(*scene, state, q, tau);
      world.set_joint_torques(tau);
      world.step(0.001);
    }
    world.read(state);
    EXPECT_NEAR(lowest_point_z(object.shape, state.world_T_object), scene->table.height_m, 1e-3) << object.name;
    EXPECT_TRUE(state.object_on_table) << object.name;
    EXPECT_LT(std::abs(state.object_twist[2]), 5e-3) << object.name;
    EXPECT_TRUE(world.finite()) << object.name;
  }
}

TEST(World, SphereRestsAtTableHeightPlusRadius) {
  auto model = test::pendulum_model(0.5, 0.3, 1e-3);
  World world(model, 0, model->defaults);  // objects[0] is the sphere
  const double r = std::get<Sphere>(model->objects[0].shape).radius_m;
  world.reset(home_joint_positions_rad(*model), Pose::from_translation({0.5, 0.0, model->table.height_m + r + 0.05}));
  for (int n = 0; n < 1500; ++n) world.step(0.001);
  WorldState state;
  world.read(state);
  EXPECT_NEAR(state.world_T_object.translation_m.z(), model->table.height_m + r, 1e-3);
}

TEST(World, CylinderStandingAndLyingRestAtTheirHeights) {
  auto model = test::pendulum_model(0.5, 0.3, 1e-3);
  model->objects = {test::every_shape()[2]};
  const Cylinder c = std::get<Cylinder>(model->objects[0].shape);
  World world(model, 0, model->defaults);
  WorldState state;
  world.reset(home_joint_positions_rad(*model), Pose::from_translation({0.5, 0.0, model->table.height_m + c.half_length_m + 0.01}));
  for (int n = 0; n < 1500; ++n) world.step(0.001);
  world.read(state);
  EXPECT_NEAR(state.world_T_object.translation_m.z(), model->table.height_m + c.half_length_m, 1e-3);
  EXPECT_GT(std::abs(state.world_T_object.rotation(2, 2)), 0.999) << "still standing";
  Pose lying;
  lying.rotation = rotation_from_rpy(std::numbers::pi / 2, 0, 0);
  lying.translation_m = {0.5, 0.0, model->table.height_m + c.radius_m + 0.01};
  world.reset(home_joint_positions_rad(*model), lying);
  for (int n = 0; n < 1500; ++n) world.step(0.001);
  world.read(state);
  EXPECT_NEAR(state.world_T_object.translation_m.z(), model->table.height_m + c.radius_m, 1e-3);
  EXPECT_LT(std::abs(state.world_T_object.rotation(2, 2)), 0.01) << "still lying";
}

// Every hand geom kind touches every object kind, and hand and arm geoms touch the table.
TEST(World, EveryGeomPairThatOccursCollides) {
  const std::vector<std::pair<std::string, Shape>> link_shapes = {
      {"phalanx cylinder (capsule)", Cylinder{0.009, 0.0225}},
      {"stubby cylinder", Cylinder{0.011, 0.009}},
      {"sphere", Sphere{0.009}},
      {"box", Box{Vec3(0.04, 0.04, 0.01)}},
      {"capsule", Capsule{0.01, 0.02}},
      {"mesh", test::every_shape()[5].shape}};
  const Vec3 link_origin(-1.0, -1.0, 1.5);  // in the air, away from the table
  for (const auto& [link_name, link_shape] : link_shapes) {
    // The top surface point of the link geom.
    const double top = -lowest_point_z(link_shape, Pose{rotation_from_rpy(std::numbers::pi, 0, 0), Vec3::Zero()});
    for (const ObjectModel& object : test::every_shape()) {
      auto model = test::single_geom_model(link_shape, true, link_origin);
      model->objects = {object};
      Params params = model->defaults;
      params.gravity_m_s2 = 0;
      World world(model, 0, params);
      // The object's lowest point 2 mm below the geom's top: a shallow overlap.
      const double below_centre = -lowest_point_z(object.shape, Pose{});
      world.reset(Eigen::VectorXd::Zero(1), Pose::from_translation(link_origin + Vec3(0, 0, top + below_centre - 0.002)));
      world.step(0.001);
      WorldState state;
      world.read(state);
      EXPECT_GT(state.contact_count, 0) << link_name << " vs " << object.name;
    }
    for (bool hand : {true, false}) {
      const double table_top = TableModel{}.height_m;
      auto model = test::single_geom_model(link_shape, hand, Vec3(0.5, 0.0, table_top + top - 0.002));
      Params params = model->defaults;
      params.gravity_m_s2 = 0;
      World world(model, 0, params);
      world.reset(Eigen::VectorXd::Zero(1), far_away_pose());
      world.step(0.001);
      WorldState state;
      world.read(state);
      EXPECT_GT(state.contact_count, 0) << link_name << (hand ? " (hand)" : " (arm)") << " vs the table";
    }
  }
}

// ODE's cylinder-sphere collider yields a NaN normal for a sphere centred on the cylinder's
// axis; such contacts are dropped and counted, and the step goes on (ODE would abort).
TEST(World, DegenerateContactsAreDroppedNotStepped) {
  const Vec3 link_origin(-1.0, -1.0, 1.5);
  auto model = test::single_geom_model(Sphere{0.009}, true, link_origin);
  model->objects = {test::every_shape()[2]};  // the cylinder, centred on the sphere
  Params params = model->defaults;
  params.gravity_m_s2 = 0;
  World world(model, 0, params);
  world.reset(Eigen::VectorXd::Zero(1), Pose::from_translation(link_origin + Vec3(0, 0, 0.009)));
  world.step(0.001);
  EXPECT_GE(world.invalid_contact_count(), 1);
  EXPECT_TRUE(world.finite());
}

// Arm links do not touch the object, and robot links never touch each other.
TEST(World, ContactFilteringLeavesOutArmObjectAndRobotRobotPairs) {
  auto model = test::single_geom_model(Sphere{0.05}, false, Vec3(-1.0, -1.0, 1.5));
  Params params = model->defaults;
  params.gravity_m_s2 = 0;
  World world(model, 0, params);
  world.reset(Eigen::VectorXd::Zero(1), Pose::from_translation({-1.0, -1.0, 1.5 + 0.04}));
  world.step(0.001);
  WorldState state;
  world.read(state);
  EXPECT_EQ(state.contact_count, 0) << "arm link vs object";

  // The arm and hand at home overlap at their joints (capsule caps): no contacts, no motion.
  auto scene = test::scene_model();
  World robot(scene, 0, params);
  robot.reset(home_joint_positions_rad(*scene), far_away_pose());
  robot.step(0.001);
  robot.read(state);
  EXPECT_EQ(state.contact_count, 0) << "robot links among themselves";
  EXPECT_LT(state.joint_velocity_rad_s.cwiseAbs().maxCoeff(), 1e-9);
}

TEST(World, ArmSagsWithoutTorquesAndHoldsUnderPd) {
  auto model = test::scene_model();
  World world(model, 0, model->defaults);
  WorldState state;
  resize_world_state(*model, state);
  const Eigen::VectorXd q0 = test::palm_down_joints(*model);
  world.reset(q0, model->world_T_object_start);
  for (int n = 0; n < 100; ++n) world.step(0.001);
  world.read(state);
  const int shoulder = model->robot.joints[model->robot.joint_index("shoulder_pitch")].dof;
  EXPECT_GT(std::abs(state.joint_position_rad[shoulder] - q0[shoulder]), 0.05) << "zero torques: the arm falls";

  world.reset(q0, model->world_T_object_start);
  double worst_speed = 0;
  for (int n = 0; n < 2000; ++n) {
    world.read(state);
    world.set_joint_torques(test::pd_torques(*model, state, q0));
    world.step(0.001);
    if (n >= 1500) {
      world.read(state);
      worst_speed = std::max(worst_speed, state.joint_velocity_rad_s.cwiseAbs().maxCoeff());
    }
  }
  world.read(state);
  const Eigen::VectorXd error = (state.joint_position_rad - q0).cwiseAbs();
  for (int d : model->hand.arm_dofs) EXPECT_LT(error[d], 0.05) << "PD holds the arm (gravity sag only), dof " << d;
  for (int d : model->hand.finger_dofs) EXPECT_LT(error[d], 0.1) << "and the fingers, dof " << d;
  EXPECT_LT(worst_speed, 1.0) << "and holds it still";
  EXPECT_TRUE(world.finite());
}

// A distal pad pressed onto a box by its joint torque: the pad reads the contact force that
// balances the torque about the joint (with the link's weight), within 20 %.
TEST(World, FingerPressedOnAnObjectReadsTheBalancingForce) {
  const test::PressScene scene = test::press_scene(test::make_object("box", Box{Vec3(0.015, 0.01, 0.02)}, 0.1));
  const std::shared_ptr<const Model>& model = scene.model;
  const Eigen::VectorXd& q = scene.q;
  const int pad = scene.pad;
  const PadModel& pad_model = model->hand.pads[pad];
  const JointModel& joint = model->robot.joints[scene.joint];
  const double torque = 0.15 * scene.direction;
  const Vec3 x_k = scene.pad_point_world_m;
  ASSERT_LT(scene.pad_normal_world.z(), -0.95) << "the pad faces the table";

  World world(model, 0, model->defaults);
  world.reset(q, model->world_T_object_start);
  WorldState state;
  resize_world_state(*model, state);
  double force_sum = 0, estimate_sum = 0;
  int touching = 0;
  for (int n = 0; n < 1500; ++n) {
    world.read(state);
    Eigen::VectorXd tau = test::pd_torques(*model, state, q);
    tau[joint.dof] = torque;
    world.set_joint_torques(tau);
    world.step(0.001);
    if (n < 1300) continue;
    world.read(state);
    const PadContactReading& r = state.pads[pad];
    if (!r.in_contact) continue;
    ++touching;
    // Moments about the joint axis on the pad's link: torque + contact + weight = 0.
    const Pose world_T_link = world.world_T_link(joint.child_link);
    const Vec3 o = world_T_link.translation_m;
    const Vec3 a = world_T_link.rotation * joint.axis;
    const LinkModel& link = model->robot.links[joint.child_link];
    const Vec3 com = world_T_link * link.link_T_com.translation_m;
    const double weight_moment = (com - o).cross(Vec3(0, 0, -link.mass_kg * kG)).dot(a);
    const double lever = (r.point_world_m - o).cross(r.normal_world).dot(a);
    force_sum += r.normal_force_N;
    estimate_sum += -(torque + weight_moment) / lever;
  }
  EXPECT_EQ(touching, 200) << "the pad touches the box throughout";
  ASSERT_GT(touching, 0);
  const double force = force_sum / touching, estimate = estimate_sum / touching;
  EXPECT_GT(force, 1.0);
  EXPECT_NEAR(force, estimate, 0.2 * estimate) << "pad force " << force << " N, torque / lever " << estimate << " N";
  // The normal-only estimate leaves out the friction moment (the contact lies a capsule radius
  // below the joint axis), worth some 10 % here.
  EXPECT_GT(state.pads[pad].normal_world.z(), 0.9) << "the normal points from the box up into the pad";
  EXPECT_LT((state.pads[pad].point_world_m - x_k).norm(), 2 * pad_model.radius_m + 0.01);
  for (int k = 0; k < model->pad_count(); ++k) {
    if (k != pad) {
      EXPECT_FALSE(state.pads[k].in_contact) << "pad " << k;
    }
  }
  EXPECT_TRUE(state.object_on_table);
}

TEST(World, ImpulseChangesTheObjectMomentumByTheImpulse) {
  auto model = test::pendulum_model(0.5, 0.3, 1e-3);
  model->objects = {test::every_shape()[1]};  // the box: an anisotropic inertia
  World world(model, 0, model->defaults);
  Pose start;
  start.rotation = rotation_from_rpy(0.3, -0.2, 0.7);
  start.translation_m = {-1.0, 0.5, 1.5};
  const Vec3 impulse(0.3, -0.2, 0.5);
  const Vec3 point = start.translation_m + Vec3(0.01, 0.02, -0.015);
  for (double gravity : {0.0, kG}) {
    Params params = model->defaults;
    params.gravity_m_s2 = gravity;
    world.set_params(params);
    world.reset(home_joint_positions_rad(*model), start);
    const BodyMassProperties mass = world.object_body_mass();  // the inertia the step starts from
    world.add_object_impulse(impulse, point);
    const double dt = 0.001;
    world.step(dt);
    WorldState state;
    world.read(state);
    const Vec3 dp = mass.mass_kg * state.object_twist.head<3>() - Vec3(0, 0, -mass.mass_kg * gravity * dt);
    const Vec3 dl = mass.inertia_world_kg_m2 * state.object_twist.tail<3>();
    const Vec3 expected_dl = (point - start.translation_m).cross(impulse);
    EXPECT_LT((dp - impulse).norm(), 0.01 * impulse.norm()) << "g = " << gravity;
    EXPECT_LT((dl - expected_dl).norm(), 0.01 * expected_dl.norm()) << "g = " << gravity;
    // The impulse is for one step only.
    world.step(dt);
    WorldState after;
    world.read(after);
    EXPECT_NEAR(after.object_twist[0], state.object_twist[0], 1e-9);
  }
}

TEST(World, ForceActsForOneStepAtItsPoint) {
  auto model = test::pendulum_model(0.5, 0.3, 1e-3);
  Params params = model->defaults;
  params.gravity_m_s2 = 0;
  World world(model, 0, params);
  const Pose start = Pose::from_translation({-1.0, 0.5, 1.5});
  world.reset(home_joint_positions_rad(*model), start);
  world.add_object_force(Vec3(2.0, 0, 0), start.translation_m);
  world.step(0.001);
  WorldState state;
  world.read(state);
  EXPECT_NEAR(state.object_twist[0], 2.0 * 0.001 / model->objects[0].mass_kg, 1e-9);
  world.step(0.001);
  WorldState after;
  world.read(after);
  EXPECT_NEAR(after.object_twist[0], state.object_twist[0], 1e-12) << "no force on the second step";
}

TEST(World, AbsurdImpulseMakesTheWorldNonFiniteAndResetRecovers) {
  auto model = test::scene_model();
  World world(model, 0, model->defaults);
  const Eigen::VectorXd q0 = test::palm_down_joints(*model);
  world.reset(q0, model->world_T_object_start);
  for (int n = 0; n < 10; ++n) world.step(0.001);
  EXPECT_TRUE(world.finite());
  world.add_object_impulse(Vec3(1e9, 0, 1e9), model->world_T_object_start.translation_m + Vec3(0.01, 0, 0));
  world.step(0.001);
  EXPECT_FALSE(world.finite());
  for (int n = 0; n < 10; ++n) world.step(0.001);  // a faulted world is left alone, no abort
  EXPECT_FALSE(world.finite());
  world.reset(q0, model->world_T_object_start);
  EXPECT_TRUE(world.finite());
  WorldState state;
  resize_world_state(*model, state);
  for (int n = 0; n < 500; ++n) {
    world.read(state);
    world.set_joint_torques(test::pd_torques(*model, state, q0));
    world.step(0.001);
  }
  world.read(state);
  EXPECT_TRUE(world.finite());
  EXPECT_TRUE(state.object_on_table);
  EXPECT_LT((state.joint_position_rad - q0).cwiseAbs().maxCoeff(), 0.1);
}

TEST(World, SetParamsChangesGravityAndFrictionLive) {
  auto model = test::pendulum_model(0.5, 0.3, 1e-3);
  model->objects = {test::every_shape()[1]};  // box
  const double hz = std::get<Box>(model->objects[0].shape).half_extents_m.z();
  World world(model, 0, model->defaults);
  const Pose start = Pose::from_translation({0.5, 0.0, model->table.height_m + hz});
  const double weight = model->objects[0].mass_kg * kG;
  WorldState state;
  auto push = [&](int steps) {
    for (int n = 0; n < steps; ++n) {
      world.read(state);
      world.add_object_force(Vec3(0.5 * weight, 0, 0), state.world_T_object.translation_m);
      world.step(0.001);
    }
    world.read(state);
    return state.world_T_object.translation_m.x() - start.translation_m.x();
  };
  world.reset(home_joint_positions_rad(*model), start);
  EXPECT_LT(std::abs(push(500)), 1e-3) << "mu = 1 holds a push of half the weight";
  Params slippery = model->defaults;
  slippery.friction = 0.2;
  world.set_params(slippery);
  world.reset(home_joint_positions_rad(*model), start);
  EXPECT_GT(push(500), 0.2) << "mu = 0.2 slides: (0.5 - 0.2) g t^2 / 2 = 0.37 m";
  Params floating = model->defaults;
  floating.gravity_m_s2 = 0;
  world.set_params(floating);
  world.reset(home_joint_positions_rad(*model), Pose::from_translation({-1.0, 0.5, 1.5}));
  for (int n = 0; n < 200; ++n) world.step(0.001);
  world.read(state);
  EXPECT_NEAR(state.world_T_object.translation_m.z(), 1.5, 1e-12);
}

TEST(World, StepsFromAnotherThread) {
  auto model = test::pendulum_model(0.5, 0.3, 1e-3);
  model->objects = {test::every_shape()[5]};  // the hull: a triangle mesh, which needs ODE's per-thread data
  World world(model, 0, model->defaults);
  world.reset(home_joint_positions_rad(*model), Pose::from_translation({0.5, 0.0, model->table.height_m + 0.06}));
  WorldState state;
  std::thread worker([&] {
    for (int n = 0; n < 800; ++n) world.step(0.001);
    world.read(state);
  });
  worker.join();
  EXPECT_TRUE(world.finite());
  EXPECT_TRUE(state.object_on_table);
  for (int n = 0; n < 10; ++n) world.step(0.001);  // and back on this thread
  EXPECT_TRUE(world.finite());
}

// ODE's solver draws from one process-wide random seed; each World keeps its own sequence, so
// identical runs (in two worlds one after the other, or after a reset) match bit for bit.
TEST(World, IdenticalRunsGiveIdenticalResults) {
  auto model = test::scene_model();
  const Eigen::VectorXd q = test::palm_down_joints(*model);
  auto run = [&](World& world) {
    world.reset(q, model->world_T_object_start);
    WorldState state;
    resize_world_state(*model, state);
    Eigen::VectorXd tau(q.size());
    for (int n = 0; n < 300; ++n) {
      world.read(state);
      test::pd_torques(*model, state, q, tau);
      world.set_joint_torques(tau);
      world.step(0.001);
    }
    world.read(state);
    Eigen::VectorXd out(q.size() + 6);
    out << state.joint_position_rad, state.world_T_object.translation_m, state.object_twist.tail<3>();
    return out;
  };
  World first(model, 0, model->defaults);
  World second(model, 0, model->defaults);
  const Eigen::VectorXd a = run(first);
  const Eigen::VectorXd b = run(second);
  const Eigen::VectorXd c = run(first);
  EXPECT_EQ((a - b).cwiseAbs().maxCoeff(), 0.0) << "two worlds";
  EXPECT_EQ((a - c).cwiseAbs().maxCoeff(), 0.0) << "one world, reset";
}

TEST(World, ResizedStateHasOneEntryPerDofAndPad) {
  auto model = test::scene_model();
  WorldState state;
  resize_world_state(*model, state);
  EXPECT_EQ(state.joint_position_rad.size(), model->robot.dof_count());
  EXPECT_EQ(state.joint_velocity_rad_s.size(), model->robot.dof_count());
  EXPECT_EQ(state.joint_torque_Nm.size(), model->robot.dof_count());
  EXPECT_EQ(state.pads.size(), model->hand.pads.size());
}

}  // namespace
}  // namespace graspd::engine
