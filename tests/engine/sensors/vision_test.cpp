#include "engine/sensors/vision.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "sensors_test_scene.hpp"

namespace graspd::engine {
namespace {

struct Received {
  VisionMeasurement m;
  double t_s;
};

/// Runs the camera at 1 ms ticks over [0, duration_s) and receives every tick.
std::vector<Received> run_camera(const Model& model, const Params& params, const ObjectModel& object,
                                 const Pose& world_T_object, const KinematicsData& links, double duration_s,
                                 std::uint64_t seed = 1, VisionState* out_state = nullptr) {
  VisionState state;
  init_vision(model, object, params, state);
  std::mt19937_64 rng(seed);
  std::vector<Received> got;
  const int ticks = static_cast<int>(std::lround(duration_s / params.dt_s));
  for (int i = 0; i < ticks; ++i) {
    const double t = i * params.dt_s;
    vision_capture(model, params, rng, t, world_T_object, links, state);
    VisionMeasurement m;
    if (vision_receive(t, state, m)) got.push_back({m, t});
  }
  if (out_state) *out_state = state;
  return got;
}

Pose tilted_object_pose() {
  Pose p;
  p.rotation = rotation_from_rpy(0.3, -0.2, 0.7);
  p.translation_m = {0.01, -0.02, 0.0};
  return p;
}

TEST(Vision, SamplesLieOnTheObjectSurface) {
  auto model = test::sensor_scene();
  for (const ObjectModel& object : test::every_shape()) {
    VisionState state;
    init_vision(*model, object, Params{}, state);
    ASSERT_EQ(state.sample_points_object_m.size(), 64u);
    for (size_t k = 0; k < state.sample_points_object_m.size(); ++k) {
      const SurfacePoint s = nearest_surface_point(object.shape, state.sample_points_object_m[k]);
      EXPECT_NEAR(s.signed_distance_m, 0.0, 1e-9) << object.name << " " << k;
      EXPECT_NEAR(state.sample_normals_object[k].norm(), 1.0, 1e-9);
    }
  }
}

TEST(Vision, DeliversFramesAtTheConfiguredRate) {
  auto model = test::sensor_scene();
  const ObjectModel object = test::make_object("box", Box{Vec3(0.03, 0.03, 0.03)});
  const KinematicsData links = test::parked_links(*model);
  Params p;
  p.vision_latency_ms = 0.0;

  p.vision_rate_hz = 30.0;
  auto frames = run_camera(*model, p, object, tilted_object_pose(), links, 10.0);
  EXPECT_EQ(frames.size(), 300u);  // exposures at n / 30 s, n = 0 .. 299
  for (size_t i = 1; i < frames.size(); ++i) {
    const double gap = frames[i].m.exposure_time_s - frames[i - 1].m.exposure_time_s;
    EXPECT_TRUE(std::abs(gap - 0.033) < 1e-9 || std::abs(gap - 0.034) < 1e-9) << i << " gap " << gap;
  }

  p.vision_rate_hz = 1000.0;
  frames = run_camera(*model, p, object, tilted_object_pose(), links, 1.0);
  EXPECT_EQ(frames.size(), 1000u);

  // Faster than the tick: one frame per tick, the others counted as skipped.
  p.vision_rate_hz = 2500.0;
  VisionState state;
  frames = run_camera(*model, p, object, tilted_object_pose(), links, 1.0, 1, &state);
  EXPECT_EQ(frames.size(), 1000u);
  EXPECT_NEAR(static_cast<double>(state.counters.skipped), 1500.0, 2.0);
}

TEST(Vision, ArrivalIsExposurePlusLatency) {
  auto model = test::sensor_scene();
  const ObjectModel object = test::make_object("sphere", Sphere{0.03});
  const KinematicsData links = test::parked_links(*model);
  for (const double latency_ms : {1.0, 7.5, 40.0}) {
    for (const double rate_hz : {30.0, 1000.0}) {
      Params p;
      p.vision_latency_ms = latency_ms;
      p.vision_rate_hz = rate_hz;
      const auto frames = run_camera(*model, p, object, tilted_object_pose(), links, 2.0);
      ASSERT_GT(frames.size(), 10u);
      for (const Received& r : frames) {
        EXPECT_EQ(r.m.arrival_time_s, r.m.exposure_time_s + latency_ms * 1e-3);
        // Received on the first tick at (or after) its arrival.
        EXPECT_GE(r.t_s, r.m.arrival_time_s - 1e-9);
        EXPECT_LT(r.t_s, r.m.arrival_time_s + p.dt_s - 1e-9);
      }
      if (rate_hz == 1000.0) {
        EXPECT_EQ(frames.size(), 2000u - static_cast<size_t>(std::ceil(latency_ms)));
      }
    }
  }
}

struct NoiseStats {
  double position_std_m;
  double rotation_std_rad;
  double mean_visible_share;
};

NoiseStats noise_stats(const std::vector<Received>& frames, const Pose& truth) {
  double sp = 0.0, sr = 0.0, share = 0.0;
  for (const Received& r : frames) {
    sp += (r.m.world_T_object.translation_m - truth.translation_m).squaredNorm();
    sr += so3_log(r.m.world_T_object.rotation * truth.rotation.transpose()).squaredNorm();
    share += r.m.visible_share;
  }
  const double n = static_cast<double>(frames.size());
  return {std::sqrt(sp / (3.0 * n)), std::sqrt(sr / (3.0 * n)), share / n};
}

TEST(Vision, NoiseHasTheConfiguredStandardDeviation) {
  auto model = test::sensor_scene();
  const ObjectModel object = test::make_object("box", Box{Vec3(0.03, 0.02, 0.04)});
  const KinematicsData links = test::parked_links(*model);
  Params p;  // 1 kHz, 0.5 mm, 5 mrad
  const Pose truth = tilted_object_pose();
  const auto frames = run_camera(*model, p, object, truth, links, 4.0);
  ASSERT_GT(frames.size(), 3900u);
  const NoiseStats s = noise_stats(frames, truth);
  EXPECT_DOUBLE_EQ(s.mean_visible_share, 1.0);
  EXPECT_NEAR(s.position_std_m, p.vision_noise_m, 0.2 * p.vision_noise_m);
  EXPECT_NEAR(s.rotation_std_rad, p.vision_noise_rad, 0.2 * p.vision_noise_rad);
  // Tighter than the brief's 20%, as a check on the sampling itself.
  EXPECT_NEAR(s.position_std_m, p.vision_noise_m, 0.05 * p.vision_noise_m);
}

TEST(Vision, NoFrameBehindTheCameraOrOutsideTheFieldOfView) {
  auto model = test::sensor_scene();  // camera at z = 1 looking down, 60 deg cone
  const ObjectModel object = test::make_object("sphere", Sphere{0.03});
  const KinematicsData links = test::parked_links(*model);
  Params p;
  VisionState state;
  const auto count = [&](const Vec3& position_m) {
    return run_camera(*model, p, object, Pose::from_translation(position_m), links, 0.2, 1, &state).size();
  };
  EXPECT_EQ(count({0.0, 0.0, 1.5}), 0u);  // behind the camera
  EXPECT_EQ(state.last_status, VisionStatus::OutOfView);
  EXPECT_EQ(state.counters.out_of_view, 200);
  EXPECT_EQ(count({0.7, 0.0, 0.0}), 0u);   // 35 deg off axis
  EXPECT_EQ(count({0.0, -0.65, 0.0}), 0u); // 33 deg
  EXPECT_GT(count({0.5, 0.0, 0.0}), 190u); // 26.6 deg: seen
  EXPECT_GT(count({0.0, 0.0, 0.5}), 190u); // in front, nearer
  EXPECT_TRUE(vision_in_view(model->camera, {0.0, 0.0, 0.999}));
  EXPECT_FALSE(vision_in_view(model->camera, {0.0, 0.0, 1.001}));
}

TEST(Vision, BoxLinkBetweenCameraAndObjectHidesAShareAndBlocksAboveTheLimit) {
  auto model = test::sensor_scene(0, Vec3(0.05, 0.05, 0.01));
  const ObjectModel object = test::make_object("box", Box{Vec3(0.03, 0.03, 0.03)});
  const Pose truth = Pose::from_translation(Vec3::Zero());
  KinematicsData links = test::parked_links(*model);
  VisionState state;
  init_vision(*model, object, Params{}, state);
  int facing = 0;
  EXPECT_DOUBLE_EQ(vision_visible_share(*model, truth, links, state, facing), 1.0);
  EXPECT_GT(facing, 10);

  // Halfway up, its edge at x = 0: hides the x > 0 half of what the camera sees.
  links.world_T_link[test::kBlockerLink] = Pose::from_translation({0.05, 0.0, 0.5});
  const double half = vision_visible_share(*model, truth, links, state, facing);
  EXPECT_GT(half, 0.3);
  EXPECT_LT(half, 0.7);

  Params p;  // occlusion limit 0.8: half hidden still measures, with noise / sqrt(share)
  auto frames = run_camera(*model, p, object, truth, links, 3.0);
  ASSERT_GT(frames.size(), 2900u);
  const NoiseStats s = noise_stats(frames, truth);
  EXPECT_NEAR(s.mean_visible_share, half, 1e-12);
  EXPECT_NEAR(s.position_std_m, p.vision_noise_m / std::sqrt(half), 0.2 * p.vision_noise_m / std::sqrt(half));

  // A limit below the hidden share: no frames.
  p.vision_occlusion_limit = 0.9 * (1.0 - half);
  frames = run_camera(*model, p, object, truth, links, 0.5, 1, &state);
  EXPECT_EQ(frames.size(), 0u);
  EXPECT_EQ(state.last_status, VisionStatus::Occluded);
  EXPECT_EQ(state.counters.occluded, 500);
  EXPECT_DOUBLE_EQ(state.last_visible_share, half);

  // Centred above the object it hides everything: no frame even with the limit at 1.
  links.world_T_link[test::kBlockerLink] = Pose::from_translation({0.0, 0.0, 0.5});
  p.vision_occlusion_limit = 1.0;
  frames = run_camera(*model, p, object, truth, links, 0.5, 1, &state);
  EXPECT_EQ(frames.size(), 0u);
  EXPECT_DOUBLE_EQ(state.last_visible_share, 0.0);

  // Behind the object (below it) it hides nothing.
  links.world_T_link[test::kBlockerLink] = Pose::from_translation({0.0, 0.0, -0.2});
  EXPECT_DOUBLE_EQ(vision_visible_share(*model, truth, links, state, facing), 1.0);
}

TEST(Vision, EveryOccluderKindHides) {
  const ObjectModel object = test::make_object("sphere", Sphere{0.03});
  const Pose truth;
  for (const ObjectModel& blocker : test::every_shape()) {
    auto model = test::sensor_scene();
    model->robot.links[test::kBlockerLink].collisions[0].shape = blocker.shape;
    model->robot.links[test::kBlockerLink].collisions[0].link_T_geometry.translation_m = {0.01, 0.0, 0.0};
    KinematicsData links = test::parked_links(*model);
    VisionState state;
    init_vision(*model, object, Params{}, state);
    int facing = 0;
    // Right in front of the camera a 3 cm shape covers the whole 3 cm object 1 m away.
    links.world_T_link[test::kBlockerLink] = Pose::from_translation({-0.01, 0.0, 0.9});
    EXPECT_DOUBLE_EQ(vision_visible_share(*model, truth, links, state, facing), 0.0) << blocker.name;
    links.world_T_link[test::kBlockerLink] = Pose::from_translation({0.2, 0.0, 0.9});
    EXPECT_DOUBLE_EQ(vision_visible_share(*model, truth, links, state, facing), 1.0) << blocker.name;
  }
}

TEST(Vision, DeterministicGivenTheSeed) {
  auto model = test::sensor_scene();
  const ObjectModel object = test::make_object("box", Box{Vec3(0.03, 0.03, 0.03)});
  const KinematicsData links = test::parked_links(*model);
  const auto a = run_camera(*model, Params{}, object, tilted_object_pose(), links, 0.3, 42);
  const auto b = run_camera(*model, Params{}, object, tilted_object_pose(), links, 0.3, 42);
  const auto c = run_camera(*model, Params{}, object, tilted_object_pose(), links, 0.3, 43);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].m.world_T_object.translation_m, b[i].m.world_T_object.translation_m);
    EXPECT_EQ(a[i].m.world_T_object.rotation, b[i].m.world_T_object.rotation);
  }
  EXPECT_NE(a[5].m.world_T_object.translation_m, c[5].m.world_T_object.translation_m);
}

TEST(Vision, ReceiveReturnsOnlyTheNewestArrivedFrame) {
  auto model = test::sensor_scene();
  const ObjectModel object = test::make_object("sphere", Sphere{0.03});
  const KinematicsData links = test::parked_links(*model);
  Params p;
  p.vision_latency_ms = 5.0;
  VisionState state;
  init_vision(*model, object, p, state);
  std::mt19937_64 rng(1);
  for (int i = 0; i < 10; ++i) vision_capture(*model, p, rng, i * 1e-3, Pose{}, links, state);
  EXPECT_EQ(state.in_flight_count, 10);
  VisionMeasurement m;
  EXPECT_FALSE(vision_receive(0.0049, state, m));
  ASSERT_TRUE(vision_receive(0.0075, state, m));  // frames exposed at 0, 1, 2 ms have arrived
  EXPECT_DOUBLE_EQ(m.exposure_time_s, 0.002);
  EXPECT_EQ(state.counters.superseded, 2);
  EXPECT_EQ(state.in_flight_count, 7);
  EXPECT_FALSE(vision_receive(0.0075, state, m));
  ASSERT_TRUE(vision_receive(1.0, state, m));
  EXPECT_DOUBLE_EQ(m.exposure_time_s, 0.009);
  EXPECT_EQ(state.in_flight_count, 0);
}

TEST(Vision, ClockGoingBackRestartsTheSchedule) {
  auto model = test::sensor_scene();
  const ObjectModel object = test::make_object("sphere", Sphere{0.03});
  const KinematicsData links = test::parked_links(*model);
  Params p;
  p.vision_rate_hz = 30.0;
  p.vision_latency_ms = 50.0;
  VisionState state;
  init_vision(*model, object, p, state);
  std::mt19937_64 rng(1);
  VisionMeasurement m;
  for (int i = 0; i < 500; ++i) {
    vision_capture(*model, p, rng, i * 1e-3, Pose{}, links, state);
    vision_receive(i * 1e-3, state, m);
  }
  EXPECT_GT(state.in_flight_count, 0);
  // The session restarts at t = 0: a frame is due at once, the old ones are gone.
  EXPECT_EQ(vision_capture(*model, p, rng, 0.0, Pose{}, links, state), VisionStatus::Captured);
  EXPECT_EQ(state.in_flight_count, 1);
  EXPECT_FALSE(vision_receive(0.049, state, m));
  ASSERT_TRUE(vision_receive(0.050, state, m));
  EXPECT_DOUBLE_EQ(m.exposure_time_s, 0.0);
}

// The default robot: every collision shape is an occluder, and a link parked in front of the
// camera hides the object.
TEST(Vision, ProjectRobotLinksOcclude) {
  auto model = std::make_shared<Model>(*load_model(test::default_config()));
  model->camera.world_T_camera = test::downward_camera(1.5);
  const ObjectModel object = test::make_object("box", Box{Vec3(0.03, 0.03, 0.03)});
  const int palm = model->robot.link_index("palm");
  ASSERT_GE(palm, 0);
  KinematicsData links;
  resize_kinematics(model->robot, links);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model->robot.dof_count());
  forward_kinematics(model->robot, Pose::from_translation({3.0, 3.0, 0.0}), q, links);  // far off
  VisionState state;
  init_vision(*model, object, Params{}, state);
  size_t shapes = 0;
  for (const auto& l : model->robot.links) shapes += l.collisions.size();
  EXPECT_EQ(state.occluders.size(), shapes);
  int facing = 0;
  EXPECT_DOUBLE_EQ(vision_visible_share(*model, Pose{}, links, state, facing), 1.0);
  // The palm box (8 x 8 x 2 cm) 10 cm below the camera, on the line of sight.
  const Pose palm_T_box = model->robot.links[palm].collisions.at(0).link_T_geometry;
  links.world_T_link[palm] = Pose::from_translation({0.0, 0.0, 1.4}) * palm_T_box.inverse();
  EXPECT_DOUBLE_EQ(vision_visible_share(*model, Pose{}, links, state, facing), 0.0);
}

}  // namespace
}  // namespace graspd::engine

namespace graspd::engine {
namespace {

// The default scene: the camera sees the object where it starts, with the robot at its home
// posture.
TEST(Vision, DefaultSceneCameraSeesTheStartingObject) {
  const auto model = load_model(test::default_config());
  const int object_index = model->object_index(model->default_object);
  ASSERT_GE(object_index, 0);
  const ObjectModel& object = model->objects[static_cast<size_t>(object_index)];
  KinematicsData links;
  resize_kinematics(model->robot, links);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model->robot.dof_count());
  for (size_t i = 0; i < model->hand.arm_dofs.size() && i < model->hand.home_arm_rad.size(); ++i)
    q[model->hand.arm_dofs[i]] = model->hand.home_arm_rad[i];
  for (size_t i = 0; i < model->hand.finger_dofs.size() && i < model->hand.home_finger_rad.size(); ++i)
    q[model->hand.finger_dofs[i]] = model->hand.home_finger_rad[i];
  forward_kinematics(model->robot, model->world_T_robot_base, q, links);
  VisionState state;
  init_vision(*model, object, model->defaults, state);
  EXPECT_TRUE(vision_in_view(model->camera, model->world_T_object_start.translation_m));
  std::mt19937_64 rng(1);
  EXPECT_EQ(vision_capture(*model, model->defaults, rng, 0.0, model->world_T_object_start, links, state),
            VisionStatus::Captured)
      << "visible share " << state.last_visible_share;
}

}  // namespace
}  // namespace graspd::engine
