// Benchmarks of the sensor models and the estimator: a vision frame with its occlusion rays
// against the project robot's collision shapes, and the estimator's vision and tactile updates.
#include <benchmark/benchmark.h>

#include <filesystem>

#include "engine/sensors/sensors.hpp"

namespace {

using namespace graspd::engine;

/// The project robot: the default scene when it loads, else its URDF alone (no scene config).
std::shared_ptr<Model> project_model(const char*& source) {
  try {
    source = "default scene";
    return std::make_shared<Model>(*load_model(default_config_path()));
  } catch (const std::exception&) {
    source = "robot URDF only";
    auto m = std::make_shared<Model>();
    m->robot = load_urdf((std::filesystem::path(asset_dir()) / "robots" / "graspd_arm_hand.urdf").string());
    m->hand.palm_link = m->robot.link_index("palm");
    return m;
  }
}

Pose look_at(const Vec3& eye_m, const Vec3& target_m) {
  Pose p;
  const Vec3 z = (target_m - eye_m).normalized();
  Vec3 x = Vec3::UnitZ().cross(z);
  if (x.norm() < 1e-6) x = Vec3::UnitX();
  x.normalize();
  p.rotation.col(0) = x;
  p.rotation.col(1) = z.cross(x);
  p.rotation.col(2) = z;
  p.translation_m = eye_m;
  return p;
}

/// The robot at its zero (or home) posture, a box in its grasp, and the camera 0.6 m away on the
/// side from which the hand hides about half of the box.
struct VisionFixture {
  const char* source = "";
  std::shared_ptr<Model> model = project_model(source);
  ObjectModel object;
  KinematicsData links;
  Pose world_T_object;
  Params params;
  double share = 0.0;
  VisionFixture() {
    object.name = "box";
    object.shape = Box{Vec3(0.025, 0.03, 0.035)};
    resize_kinematics(model->robot, links);
    Eigen::VectorXd q = Eigen::VectorXd::Zero(model->robot.dof_count());
    for (size_t i = 0; i < model->hand.arm_dofs.size() && i < model->hand.home_arm_rad.size(); ++i)
      q[model->hand.arm_dofs[i]] = model->hand.home_arm_rad[i];
    for (size_t i = 0; i < model->hand.finger_dofs.size() && i < model->hand.home_finger_rad.size(); ++i)
      q[model->hand.finger_dofs[i]] = model->hand.home_finger_rad[i];
    forward_kinematics(model->robot, model->world_T_robot_base, q, links);
    const Pose& world_T_palm = links.world_T_link[model->hand.palm_link];
    world_T_object = Pose::from_translation(world_T_palm * model->hand.grasp_centre_palm_m);
    params = model->defaults;
    VisionState state;
    init_vision(*model, object, params, state);
    const int candidates = 64;
    double best = 2.0;
    Pose best_camera;
    for (int i = 0; i < candidates; ++i) {
      const double z = 1.0 - 2.0 * (i + 0.5) / candidates, r = std::sqrt(1.0 - z * z), phi = 2.39996323 * i;
      model->camera.world_T_camera =
          look_at(world_T_object.translation_m + 0.6 * Vec3(r * std::cos(phi), r * std::sin(phi), z),
                  world_T_object.translation_m);
      int facing = 0;
      const double s = vision_visible_share(*model, world_T_object, links, state, facing);
      if (std::abs(s - 0.5) < std::abs(best - 0.5)) best = s, best_camera = model->camera.world_T_camera;
    }
    model->camera.world_T_camera = best_camera;
    share = best;
  }
};

VisionFixture& vision_fixture() {
  static VisionFixture f;
  return f;
}

// One 1 kHz tick of the camera: a frame due every call (occlusion rays for its 64 samples), and
// the receive of the frame that arrived.
void BM_VisionCapture(benchmark::State& state) {
  auto& f = vision_fixture();
  VisionState vision;
  init_vision(*f.model, f.object, f.params, vision);
  std::mt19937_64 rng(1);
  double t = 0.0;
  VisionMeasurement m;
  std::int64_t received = 0;
  for (auto _ : state) {
    vision_capture(*f.model, f.params, rng, t, f.world_T_object, f.links, vision);
    received += vision_receive(t, vision, m);
    t += f.params.dt_s;
  }
  benchmark::DoNotOptimize(m);
  state.SetLabel(f.source);
  state.counters["visible_share"] = vision.last_visible_share;
  state.counters["facing_samples"] = vision.last_facing_samples;
  state.counters["occluders"] = static_cast<double>(vision.occluders.size());
  state.counters["near_line_of_sight"] = vision.active_count;
  state.counters["received_share"] = static_cast<double>(received) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_VisionCapture);

// One tick of the estimator with a frame: predict, then fuse a delayed measurement.
void BM_EstimatorUpdate(benchmark::State& state) {
  Params params;
  params.vision_latency_ms = 20.0;
  std::mt19937_64 rng(2);
  std::normal_distribution<double> unit(0.0, 1.0);
  std::vector<Pose> noisy(1024);
  for (size_t i = 0; i < noisy.size(); ++i) {
    noisy[i].translation_m = Vec3(1e-4 * i, 0.0, 0.0) + params.vision_noise_m * Vec3(unit(rng), unit(rng), unit(rng));
    noisy[i].rotation = so3_exp(params.vision_noise_rad * Vec3(unit(rng), unit(rng), unit(rng)));
  }
  ObjectEstimate estimate;
  VisionMeasurement m;
  m.visible_share = 1.0;
  std::int64_t i = 0;
  for (auto _ : state) {
    const double t = static_cast<double>(i) * params.dt_s;
    estimator_predict(params.dt_s, estimate);
    m.exposure_time_s = t - 0.02;
    m.arrival_time_s = t;
    m.world_T_object = noisy[static_cast<size_t>(i) % noisy.size()];
    estimator_vision_update(params, m, t, estimate);
    ++i;
  }
  benchmark::DoNotOptimize(estimate);
}
BENCHMARK(BM_EstimatorUpdate);

// The tactile correction with 6 touching pads on a box (m_c = 6).
void BM_EstimatorTactileUpdate(benchmark::State& state) {
  const int m_c = 6;
  Model model;
  model.robot.links.resize(1 + m_c);
  const Vec3 h(0.03, 0.04, 0.05);
  const Vec3 points[m_c] = {{h.x(), 0.01, 0.0}, {-h.x(), 0.0, 0.01}, {0.0, h.y(), 0.02},
                            {0.01, -h.y(), 0.0}, {0.0, 0.01, h.z()}, {0.01, 0.0, -h.z()}};
  ObjectModel object;
  object.shape = Box{h};
  KinematicsData kin;
  resize_kinematics(model.robot, kin);
  std::vector<TactileReading> readings(m_c);
  for (int k = 0; k < m_c; ++k) {
    PadModel pad;
    pad.link = 1 + k;
    pad.position_link_m = Vec3::Zero();
    model.hand.pads.push_back(pad);
    readings[k] = {true, 1.0, points[k], true};  // the sensed contact locations
  }
  Params params;
  TactileScratch scratch;
  init_tactile_scratch(model, scratch);
  ObjectEstimate estimate;
  estimate.initialised = true;
  Vec6 bias;
  bias << 0.002, -0.001, 0.0015, 0.01, -0.02, 0.005;
  const Pose biased = displace(Pose{}, bias);
  std::int64_t i = 0;
  for (auto _ : state) {
    if (i++ % 64 == 0) estimate.world_T_object = biased;  // keep a correction to make
    benchmark::DoNotOptimize(estimator_tactile_update(model, params, object, readings, kin, estimate, scratch));
  }
}
BENCHMARK(BM_EstimatorTactileUpdate);

}  // namespace
