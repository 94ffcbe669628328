#include "engine/sensors/estimator.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cassert>
#include <cmath>

namespace graspd::engine {
namespace {

constexpr double kMinFrameInterval_s = 1e-6;

}  // namespace

void estimator_predict(double dt_s, ObjectEstimate& estimate) {
  if (!estimate.initialised) return;
  estimate.world_T_object = displace(estimate.world_T_object, dt_s * estimate.twist);
}

bool estimator_vision_update(const Params& params, const VisionMeasurement& m, double t_now_s,
                             ObjectEstimate& estimate) {
  if (estimate.initialised && m.exposure_time_s <= estimate.last_vision_exposure_s) return false;
  const double lag_s = std::max(0.0, t_now_s - m.exposure_time_s);
  if (!estimate.initialised) {
    // The first frame: its pose, at rest (carried to now with zero velocity).
    estimate.world_T_object = m.world_T_object;
    estimate.twist.setZero();
    estimate.last_vision_exposure_s = m.exposure_time_s;
    estimate.initialised = true;
    return true;
  }
  const double interval_s = std::max(kMinFrameInterval_s, m.exposure_time_s - estimate.last_vision_exposure_s);

  // Back to the exposure time with the estimate's own velocity, compare, correct there.
  const Pose at_exposure = displace(estimate.world_T_object, -lag_s * estimate.twist);
  const Vec6 innovation = twist_between(at_exposure, m.world_T_object);
  const Pose corrected = displace(at_exposure, params.estimator_vision_gain * innovation);
  estimate.twist += (params.estimator_velocity_gain / interval_s) * innovation;

  // Forward to now with the corrected velocity.
  estimate.world_T_object = displace(corrected, lag_s * estimate.twist);
  estimate.last_vision_exposure_s = m.exposure_time_s;
  return true;
}

void init_tactile_scratch(const Model& model, TactileScratch& scratch) {
  const int m_c = model.pad_count();
  scratch.W.setZero(6, m_c);
  scratch.l_hat_m.setZero(m_c);
  scratch.used = 0;
  scratch.correction.setZero();
}

int estimator_tactile_update(const Model& model, const Params& params, const ObjectModel& object,
                             const std::vector<TactileReading>& readings, const KinematicsData& pad_kinematics,
                             ObjectEstimate& estimate, TactileScratch& scratch) {
  assert(scratch.W.cols() == model.pad_count() && "init_tactile_scratch first");
  scratch.used = 0;
  scratch.correction.setZero();
  if (!estimate.initialised) return 0;
  const Pose& world_T_object = estimate.world_T_object;
  const Mat3 object_R_world = world_T_object.rotation.transpose();
  const Vec3& centre_m = world_T_object.translation_m;
  const int pads = std::min<int>(model.pad_count(), static_cast<int>(readings.size()));
  const int columns = static_cast<int>(scratch.W.cols());

  // Columns of the touching pads: their model-predicted distance and the unscaled W column.
  Mat6 normal_matrix = Mat6::Zero();
  Vec6 rhs = Vec6::Zero();
  int used = 0;
  for (int k = 0; k < pads && used < columns; ++k) {
    if (!readings[k].touching) continue;
    // Where the pad feels the contact, not the pad's own point: the two lie 5 mm apart on the
    // default hand's fingertips, and driving the pad point onto the surface held the sphere's
    // estimate 4 mm off the truth for the whole lift (measured). A pad that reports its force
    // only (a robot's, through the driver) falls back to its own point.
    const Vec3 x_m = readings[k].located ? readings[k].point_world_m : pad_point_world(model, pad_kinematics, k);
    const SurfacePoint s = nearest_surface_point(object.shape, object_R_world * (x_m - centre_m));
    if (!std::isfinite(s.signed_distance_m) || std::abs(s.signed_distance_m) > scratch.gate_m) continue;
    const Vec3 o_m = world_T_object * s.point_m;
    const Vec3 n = world_T_object.rotation * s.normal;
    Vec6 w;
    w.head<3>() = n;
    w.tail<3>() = (o_m - centre_m).cross(n);
    scratch.W.col(used) = w;
    scratch.l_hat_m[used] = s.signed_distance_m;
    normal_matrix.noalias() += w * w.transpose();
    rhs.noalias() += s.signed_distance_m * w;
    ++used;
  }
  scratch.used = used;
  if (used == 0) return 0;

  // d c_hat = (W^T)^+ l_hat, damped: W (W^T W + mu^2 I)^-1 l_hat = (W W^T + mu^2 I)^-1 W l_hat.
  normal_matrix.diagonal().array() += scratch.damping_m * scratch.damping_m;
  normal_matrix.diagonal().head<3>().array() += scratch.relative_damping * normal_matrix.topLeftCorner<3, 3>().trace() / 3.0;
  scratch.correction = normal_matrix.ldlt().solve(rhs);
  estimate.world_T_object = displace(world_T_object, params.estimator_tactile_gain * scratch.correction);
  return used;
}

void estimator_predict_carried(double dt_s, const Pose& palm_before, const Pose& palm_now, const Vec6& palm_motion,
                               ObjectEstimate& e) {
  if (!e.initialised) return;
  const Pose delta = palm_now * palm_before.inverse();
  e.world_T_object = delta * e.world_T_object;
  Vec6 twist = palm_motion / dt_s;
  twist.head<3>() += twist.tail<3>().cross(e.world_T_object.translation_m - palm_now.translation_m);
  e.twist = twist;
}

void estimator_predict_free(const Params& p, double t_now_s, ObjectEstimate& e) {
  estimator_predict(p.dt_s, e);
  if (t_now_s - e.last_vision_exposure_s > p.estimator_stale_frames / p.vision_rate_hz)
    e.twist *= std::max(0.0, 1.0 - p.estimator_stale_fade_per_s * p.dt_s);
}

bool estimator_frame_is_outlier(const Params& p, bool carried, const VisionMeasurement& m, const ObjectEstimate& e) {
  return carried && e.initialised && (m.world_T_object.translation_m - e.world_T_object.translation_m).norm() > p.vision_gate_m;
}

}  // namespace graspd::engine
