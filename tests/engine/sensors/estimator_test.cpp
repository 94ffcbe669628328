#include "engine/sensors/estimator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "sensors_test_scene.hpp"

namespace graspd::engine {
namespace {

struct TrackError {
  std::vector<double> t_s;
  std::vector<Vec3> position_error_m;  ///< estimate - truth, at each tick
  std::vector<double> rotation_error_rad;
  int frames = 0;
};

/// 1 ms ticks: predict, capture, receive, fuse. `handle_delay` false fuses every frame as if it
/// were taken now (the naive filter the delay handling is compared with).
TrackError track(const Model& model, const Params& params, const ObjectModel& object,
                 const std::function<Pose(double)>& truth, double duration_s, bool handle_delay = true,
                 std::uint64_t seed = 3) {
  VisionState vision;
  init_vision(model, object, params, vision);
  const KinematicsData links = test::parked_links(model);
  std::mt19937_64 rng(seed);
  ObjectEstimate estimate;
  TrackError out;
  const int ticks = static_cast<int>(std::lround(duration_s / params.dt_s));
  for (int i = 0; i < ticks; ++i) {
    const double t = i * params.dt_s;
    estimator_predict(params.dt_s, estimate);
    const Pose true_pose = truth(t);
    vision_capture(model, params, rng, t, true_pose, links, vision);
    VisionMeasurement m;
    if (vision_receive(t, vision, m)) {
      estimator_vision_update(params, m, handle_delay ? t : m.exposure_time_s, estimate);
      ++out.frames;
    }
    if (!estimate.initialised) continue;
    out.t_s.push_back(t);
    out.position_error_m.push_back(estimate.world_T_object.translation_m - true_pose.translation_m);
    out.rotation_error_rad.push_back(
        so3_log(estimate.world_T_object.rotation * true_pose.rotation.transpose()).norm());
  }
  return out;
}

struct Summary {
  Vec3 mean_m = Vec3::Zero();
  double rms_m = 0.0;
  double max_m = 0.0;
  double rms_rotation_rad = 0.0;
};

Summary summarise(const TrackError& e, double from_s) {
  Summary s;
  int n = 0;
  for (size_t i = 0; i < e.t_s.size(); ++i) {
    if (e.t_s[i] < from_s) continue;
    s.mean_m += e.position_error_m[i];
    s.rms_m += e.position_error_m[i].squaredNorm();
    s.max_m = std::max(s.max_m, e.position_error_m[i].norm());
    s.rms_rotation_rad += e.rotation_error_rad[i] * e.rotation_error_rad[i];
    ++n;
  }
  s.mean_m /= n;
  s.rms_m = std::sqrt(s.rms_m / n);
  s.rms_rotation_rad = std::sqrt(s.rms_rotation_rad / n);
  return s;
}

Pose start_pose() {
  Pose p;
  p.rotation = rotation_from_rpy(0.2, 0.1, -0.4);
  p.translation_m = {0.02, 0.01, 0.0};
  return p;
}

TEST(Estimator, FirstFrameInitialisesAndStaleFramesAreIgnored) {
  Params p;
  ObjectEstimate e;
  estimator_predict(0.001, e);  // no-op before the first frame
  EXPECT_FALSE(e.initialised);
  VisionMeasurement m;
  m.exposure_time_s = 0.010;
  m.arrival_time_s = 0.011;
  m.world_T_object = start_pose();
  m.visible_share = 1.0;
  ASSERT_TRUE(estimator_vision_update(p, m, 0.011, e));
  EXPECT_TRUE(e.initialised);
  EXPECT_EQ(e.world_T_object.translation_m, m.world_T_object.translation_m);
  EXPECT_EQ(e.twist, Vec6::Zero());
  EXPECT_DOUBLE_EQ(e.last_vision_exposure_s, 0.010);
  m.world_T_object.translation_m.x() += 0.1;
  EXPECT_FALSE(estimator_vision_update(p, m, 0.012, e));  // same exposure again
  EXPECT_EQ(e.world_T_object.translation_m, start_pose().translation_m);
}

TEST(Estimator, PredictIntegratesTheTwistWithDisplace) {
  ObjectEstimate e;
  e.initialised = true;
  e.world_T_object = start_pose();
  e.twist << 0.1, -0.2, 0.05, 0.0, 0.0, 2.0;
  for (int i = 0; i < 500; ++i) estimator_predict(0.001, e);
  const Pose expected = displace(start_pose(), 0.5 * e.twist);
  EXPECT_LT((e.world_T_object.translation_m - expected.translation_m).norm(), 1e-12);
  EXPECT_LT((e.world_T_object.rotation - expected.rotation).norm(), 1e-9);
}

TEST(Estimator, ConvergesToAStaticPoseUnderNoise) {
  auto model = test::sensor_scene();
  const ObjectModel object = test::make_object("box", Box{Vec3(0.03, 0.03, 0.03)});
  Params p;  // 1 kHz, 1 ms latency, 0.5 mm / 5 mrad noise
  const TrackError e = track(*model, p, object, [](double) { return start_pose(); }, 0.6);
  ASSERT_GT(e.frames, 590);
  const Summary s = summarise(e, 0.2);  // after 200 frames
  EXPECT_LT(e.position_error_m.back().norm(), 1e-3);
  EXPECT_LT(s.rms_m, 0.5e-3);
  EXPECT_LT(s.max_m, 1e-3);
  // Better than one raw frame (3D rms sqrt(3) * 0.5 mm).
  EXPECT_LT(s.rms_m, 0.6 * std::sqrt(3.0) * p.vision_noise_m);
  EXPECT_LT(s.rms_rotation_rad, 0.6 * std::sqrt(3.0) * p.vision_noise_rad);
}

struct MovingCase {
  double rate_hz;
  double latency_ms;
  double duration_s;
  double settle_s;
  double max_noisy_rms_m;  ///< scatter bound with the default noise
};

TEST(Estimator, TracksAConstantVelocityObjectThroughTheCameraDelay) {
  auto model = test::sensor_scene();
  const ObjectModel object = test::make_object("box", Box{Vec3(0.03, 0.03, 0.03)});
  for (const MovingCase c : {MovingCase{1000.0, 30.0, 4.0, 2.0, 3e-3}, MovingCase{30.0, 50.0, 6.0, 3.0, 1e-3}}) {
    Params p;
    p.vision_rate_hz = c.rate_hz;
    p.vision_latency_ms = c.latency_ms;
    Vec6 twist;
    const double speed_m_s = 0.1;
    twist << speed_m_s, 0.0, 0.0, 0.0, 0.0, 0.5;
    const Pose start = Pose::from_translation({-0.3, 0.05, 0.0});
    const auto truth = [&](double t) { return displace(start, t * twist); };
    const double lag_m = speed_m_s * c.latency_ms * 1e-3;
    const double lag_rad = 0.5 * c.latency_ms * 1e-3;

    // Noise-free: the pure lag error. Handling the delay removes it; the naive filter trails by
    // about v * latency.
    Params clean = p;
    clean.vision_noise_m = 0.0;
    clean.vision_noise_rad = 0.0;
    const Summary delayed = summarise(track(*model, clean, object, truth, c.duration_s, true), c.settle_s);
    const Summary naive = summarise(track(*model, clean, object, truth, c.duration_s, false), c.settle_s);
    // With noise: the same small bias; the scatter is the velocity noise times the latency.
    const Summary noisy = summarise(track(*model, p, object, truth, c.duration_s, true), c.settle_s);
    SCOPED_TRACE(testing::Message() << c.rate_hz << " Hz, " << c.latency_ms << " ms: v * latency " << lag_m * 1e3
                                    << " mm; max error " << delayed.max_m * 1e3 << " mm (naive mean "
                                    << naive.mean_m.x() * 1e3 << " mm); noisy: bias " << noisy.mean_m.norm() * 1e3
                                    << " mm, rms " << noisy.rms_m * 1e3 << " mm, rms rotation "
                                    << noisy.rms_rotation_rad << " rad");
    EXPECT_LT(delayed.max_m, 0.02 * lag_m);
    EXPECT_LT(delayed.rms_rotation_rad, 0.02 * lag_rad);
    EXPECT_LT(naive.mean_m.x(), -0.9 * lag_m);
    EXPECT_LT(noisy.mean_m.norm(), 0.1 * lag_m);
    // At 1 kHz the default velocity gain (0.05 / 1 ms) makes a noisy velocity, which the 30 ms
    // forward prediction turns into about 2 mm of scatter; at 30 Hz it stays well under v * latency.
    EXPECT_LT(noisy.rms_m, c.max_noisy_rms_m);
  }
}

// Tactile correction, grasp-math.md section 6: a box touched on its true surface by nine pads.
struct TouchScene {
  std::shared_ptr<Model> model;
  ObjectModel object;
  Pose truth;
  KinematicsData pads;                    ///< parked, for readings without a location
  std::vector<TactileReading> readings;  ///< touching, at the pad points (the sensed contact locations)
};

TouchScene touch_scene(const std::vector<Vec3>& pad_points_object_m, const Shape& shape) {
  TouchScene s;
  s.model = test::sensor_scene(static_cast<int>(pad_points_object_m.size()));
  s.object = test::make_object("touched", shape);
  s.truth.rotation = rotation_from_rpy(0.3, -0.5, 0.8);
  s.truth.translation_m = {0.1, -0.05, 0.02};
  s.pads = test::parked_links(*s.model);
  s.readings.resize(pad_points_object_m.size());
  for (size_t k = 0; k < pad_points_object_m.size(); ++k) s.readings[k] = {true, 1.0, s.truth * pad_points_object_m[k], true};
  return s;
}

std::vector<Vec3> box_pad_points(const Vec3& h) {
  return {{h.x(), 0.02, 0.0},   {h.x(), -0.02, 0.01}, {-h.x(), 0.0, 0.02},  {-h.x(), 0.01, -0.02},
          {0.015, h.y(), 0.0},  {-0.015, h.y(), 0.01}, {0.0, -h.y(), 0.02}, {0.01, 0.01, h.z()},
          {-0.01, 0.0, -h.z()}};
}

double position_error_m(const ObjectEstimate& e, const Pose& truth) {
  return (e.world_T_object.translation_m - truth.translation_m).norm();
}
double rotation_error_rad(const ObjectEstimate& e, const Pose& truth) {
  return so3_log(e.world_T_object.rotation * truth.rotation.transpose()).norm();
}

ObjectEstimate biased(const Pose& truth, double shift_m, double turn_rad) {
  ObjectEstimate e;
  e.initialised = true;
  Vec6 bias;
  bias.head<3>() = shift_m * Vec3(1.0, -2.0, 1.5).normalized();
  bias.tail<3>() = turn_rad * Vec3(-0.3, 1.0, 0.6).normalized();
  e.world_T_object = displace(truth, bias);
  return e;
}

TEST(Estimator, TactileCorrectionSignDrivesPredictedDistanceToZero) {
  // One pad on the true +x face; the estimate 1 mm towards -x predicts the pad 1 mm outside.
  const Vec3 h(0.03, 0.04, 0.05);
  TouchScene s = touch_scene({{h.x(), 0.0, 0.0}}, Box{h});
  s.truth = Pose{};
  s.readings[0].point_world_m = {h.x(), 0.0, 0.0};
  ObjectEstimate e;
  e.initialised = true;
  e.world_T_object = Pose::from_translation({-0.001, 0.0, 0.0});
  Params p;
  p.estimator_tactile_gain = 1.0;
  TactileScratch scratch;
  init_tactile_scratch(*s.model, scratch);
  scratch.relative_damping = 0.0;  // plain Gauss-Newton
  ASSERT_EQ(estimator_tactile_update(*s.model, p, s.object, s.readings, s.pads, e, scratch), 1);
  EXPECT_NEAR(scratch.l_hat_m[0], 0.001, 1e-12);  // l_hat > 0: apart
  EXPECT_NEAR(scratch.correction[0], 0.001, 1e-8);  // dc = (W^T)^+ l_hat moves the object to the pad
  EXPECT_NEAR(e.world_T_object.translation_m.x(), 0.0, 1e-8);
  // Moving by dc changes l by -W^T dc: the predicted distance is now zero.
  init_tactile_scratch(*s.model, scratch);
  scratch.relative_damping = 0.0;
  estimator_tactile_update(*s.model, p, s.object, s.readings, s.pads, e, scratch);
  EXPECT_NEAR(scratch.l_hat_m[0], 0.0, 1e-8);
}

// A pad that reports no contact location (a robot's pad with a force reading only) is taken at
// its own point from the kinematics: with the pads' links put where the contacts are, the
// correction is the one the located readings give; with the links parked far away, nothing.
TEST(Estimator, TactileCorrectionWithoutALocationUsesThePadPoint) {
  const Vec3 h(0.03, 0.04, 0.05);
  TouchScene located = touch_scene(box_pad_points(h), Box{h});
  TouchScene unlocated = located;
  for (std::size_t k = 0; k < unlocated.readings.size(); ++k) {
    unlocated.readings[k].located = false;
    unlocated.pads.world_T_link[test::kFirstPadLink + k] = Pose::from_translation(located.readings[k].point_world_m);
    unlocated.readings[k].point_world_m = Vec3(5.0, 5.0, 5.0);  // not to be read
  }
  Params p;
  TactileScratch a, b;
  init_tactile_scratch(*located.model, a);
  init_tactile_scratch(*unlocated.model, b);
  ObjectEstimate ea = biased(located.truth, 0.003, 0.02), eb = ea;
  ASSERT_EQ(estimator_tactile_update(*located.model, p, located.object, located.readings, located.pads, ea, a), 9);
  ASSERT_EQ(estimator_tactile_update(*unlocated.model, p, unlocated.object, unlocated.readings, unlocated.pads, eb, b), 9);
  EXPECT_LT((ea.world_T_object.translation_m - eb.world_T_object.translation_m).norm(), 1e-12);

  TouchScene parked = unlocated;
  parked.pads = test::parked_links(*parked.model);
  ObjectEstimate ec = biased(located.truth, 0.003, 0.02);
  EXPECT_EQ(estimator_tactile_update(*parked.model, p, parked.object, parked.readings, parked.pads, ec, b), 0)
      << "the parked pads are far outside the gate";
}

TEST(Estimator, TactileCorrectionMovesABiasedEstimateTowardsTheTruth) {
  const Vec3 h(0.03, 0.04, 0.05);
  const TouchScene s = touch_scene(box_pad_points(h), Box{h});
  Params p;  // tactile gain 0.1 per update
  TactileScratch scratch;
  init_tactile_scratch(*s.model, scratch);

  ObjectEstimate e = biased(s.truth, 0.003, 0.02);
  const double start_m = position_error_m(e, s.truth), start_rad = rotation_error_rad(e, s.truth);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(estimator_tactile_update(*s.model, p, s.object, s.readings, s.pads, e, scratch), 9);
  EXPECT_LT(position_error_m(e, s.truth), 0.5 * start_m);
  EXPECT_LT(rotation_error_rad(e, s.truth), 0.5 * start_rad);

  // The full step (gain 1) is a Gauss-Newton step: a few reach the truth.
  p.estimator_tactile_gain = 1.0;
  e = biased(s.truth, 0.003, 0.02);
  for (int i = 0; i < 4; ++i) estimator_tactile_update(*s.model, p, s.object, s.readings, s.pads, e, scratch);
  EXPECT_LT(position_error_m(e, s.truth), 1e-5);
  EXPECT_LT(rotation_error_rad(e, s.truth), 1e-4);
}

TEST(Estimator, TactileCorrectionUsesOnlyTouchingPadsAndLeavesUnobservableDirections) {
  // A sphere: the normals pass through the centre, so rotation is unobservable and stays put.
  const double r = 0.03;
  std::vector<Vec3> points = {{r, 0, 0}, {-r, 0, 0}, {0, r, 0}, {0, 0, -r}, {0, -r, 0}};
  TouchScene s = touch_scene(points, Sphere{r});
  s.readings[4].touching = false;  // this pad is far off the estimate's surface, but not touching
  s.readings[4].point_world_m = s.truth * Vec3(0.0, -0.06, 0.0);
  Params p;
  p.estimator_tactile_gain = 1.0;
  TactileScratch scratch;
  init_tactile_scratch(*s.model, scratch);
  ObjectEstimate e = biased(s.truth, 0.003, 0.05);
  const Mat3 rotation_before = e.world_T_object.rotation;
  for (int i = 0; i < 5; ++i) EXPECT_EQ(estimator_tactile_update(*s.model, p, s.object, s.readings, s.pads, e, scratch), 4);
  EXPECT_LT(position_error_m(e, s.truth), 1e-5);
  EXPECT_LT((e.world_T_object.rotation - rotation_before).norm(), 1e-9);

  // No touching pad (or an uninitialised estimate): no change.
  for (auto& reading : s.readings) reading.touching = false;
  const Pose before = e.world_T_object;
  EXPECT_EQ(estimator_tactile_update(*s.model, p, s.object, s.readings, s.pads, e, scratch), 0);
  EXPECT_EQ(e.world_T_object.translation_m, before.translation_m);
  ObjectEstimate fresh;
  s.readings[0].touching = true;
  EXPECT_EQ(estimator_tactile_update(*s.model, p, s.object, s.readings, s.pads, fresh, scratch), 0);
}

// Three pads around a sphere just below its equator (a fingertip grasp from above), each pressed
// 1 mm in: the pads hardly constrain the vertical (information 3 sin^2(5 deg) against 3 for the
// horizontal), so a plain Gauss-Newton step explains the penetration by a vertical move of about
// 1 mm / sin(5 deg) = 11 mm. The relative damping (0.05 * 3 pads / 3 = 0.05) slows that direction to
// info / (info + 0.025) of the plain step per update, so that vision, which sees the vertical well,
// dominates it; horizontal biases are still corrected at nearly the full rate.
TEST(Estimator, RelativeDampingKeepsAPoorlyConstrainedDirectionFromBeingThrown) {
  const double r = 0.03, below = 5.0 * M_PI / 180.0, pen = 0.001;
  std::vector<Vec3> points;
  for (int k = 0; k < 3; ++k) {
    const double a = 2.0 * M_PI * k / 3.0;
    points.push_back((r - pen) * Vec3(std::cos(a) * std::cos(below), std::sin(a) * std::cos(below), -std::sin(below)));
  }
  TouchScene s = touch_scene(points, Sphere{r});
  Params p;
  p.estimator_tactile_gain = 1.0;
  TactileScratch scratch;
  init_tactile_scratch(*s.model, scratch);
  auto vertical_throw = [&](double relative_damping) {
    ObjectEstimate e;
    e.initialised = true;
    e.world_T_object = s.truth;
    scratch.relative_damping = relative_damping;
    EXPECT_EQ(estimator_tactile_update(*s.model, p, s.object, s.readings, s.pads, e, scratch), 3);
    return (s.truth.inverse() * e.world_T_object).translation_m;
  };
  const Vec3 plain = vertical_throw(0.0), damped = vertical_throw(0.05);
  EXPECT_GT(plain.z(), 0.008) << "Gauss-Newton explains 1 mm of penetration by a large vertical move";
  const double info = 3.0 * std::pow(std::sin(below), 2), lambda = 0.05 * 3.0 / 3.0;
  EXPECT_NEAR(damped.z(), plain.z() * info / (info + lambda), 0.05 * plain.z());
  EXPECT_LT(damped.head<2>().norm(), 1e-6) << "symmetric pads: no horizontal move";

  // A horizontal bias is still corrected.
  ObjectEstimate e;
  e.initialised = true;
  e.world_T_object = s.truth;
  e.world_T_object.translation_m += s.truth.rotation * Vec3(0.002, 0.0, 0.0);
  scratch.relative_damping = 0.05;
  estimator_tactile_update(*s.model, p, s.object, s.readings, s.pads, e, scratch);
  EXPECT_LT(std::abs((s.truth.inverse() * e.world_T_object).translation_m.x()), 0.0005)
      << "one update takes most of a 2 mm horizontal bias";
}

}  // namespace
}  // namespace graspd::engine
