// The object estimate c_hat: a constant-velocity model corrected by delayed vision frames (an
// alpha-beta filter that re-runs the delay) and by the tactile pads (grasp-math.md section 6:
// touching pads have l_k = 0, so d c_hat = (W_T^T)^+ l_hat_T). Allocation free after init.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "engine/kinematics/kinematics.hpp"
#include "engine/model/model.hpp"
#include "engine/sensors/tactile.hpp"
#include "engine/sensors/vision.hpp"

namespace graspd::engine {

/// The estimated object pose and velocity.
struct ObjectEstimate {
  Pose world_T_object;
  Vec6 twist = Vec6::Zero();  ///< (v m/s, w rad/s), base frame, at the object origin (see `displace`)
  double last_vision_exposure_s = -1e300;
  bool initialised = false;
};

/// Constant velocity: world_T_object <- displace(world_T_object, twist * dt_s). No-op until initialised.
void estimator_predict(double dt_s, ObjectEstimate& estimate);

/// A held object moves with the hand: the estimate is carried by the palm's measured motion from
/// `palm_before` to `palm_now` (`palm_motion`: that displacement as a twist at the palm origin)
/// and its twist becomes the palm's. No-op until initialised.
void estimator_predict_carried(double dt_s, const Pose& palm_before, const Pose& palm_now, const Vec6& palm_motion,
                               ObjectEstimate& estimate);

/// Constant velocity while frames come; without a fresh frame for estimator.stale_frames frame
/// periods (occlusion) the velocity fades at estimator.stale_fade_per_s.
void estimator_predict_free(const Params& params, double t_now_s, ObjectEstimate& estimate);

/// While the hand holds the object, a frame farther than estimator.vision_gate_m from the carried
/// estimate is an outlier (the object is mostly hidden by the fingers then).
bool estimator_frame_is_outlier(const Params& params, bool carried, const VisionMeasurement& m,
                                const ObjectEstimate& estimate);

/// Fuses a vision frame exposed at m.exposure_time_s into the estimate held for `t_now_s`.
/// The estimate is taken back to the exposure time with its own velocity (lag = now - exposure),
/// the innovation r = m - estimate(exposure) (a twist: translation and world-frame rotation
/// vector) corrects the pose there by estimator_vision_gain * r and the velocity by
/// estimator_velocity_gain * r / T (T: time since the previous fused exposure), and the result
/// is carried forward to now with the corrected velocity. The first frame initialises the pose
/// (velocity zero). Frames not newer than the last fused one are ignored (returns false).
bool estimator_vision_update(const Params& params, const VisionMeasurement& m, double t_now_s,
                             ObjectEstimate& estimate);

/// Buffers of the tactile correction, sized for m_c pads by `init_tactile_scratch`.
struct TactileScratch {
  Eigen::Matrix<double, 6, Eigen::Dynamic> W;  ///< columns [n_k; (o_k - c) x n_k] of the pads used
  Eigen::VectorXd l_hat_m;                     ///< model-predicted distances of the pads used
  int used = 0;                                ///< touching pads that entered the last correction
  Vec6 correction = Vec6::Zero();              ///< last unscaled d c_hat (m, rad), at the object origin
  /// Damping of the least squares (m; squared it is added to W W^T). Proposed param
  /// estimator.tactile_damping_m.
  double damping_m = 1e-3;
  /// A touching pad whose predicted |l_hat| exceeds this is ignored as inconsistent with the
  /// estimate (m). Proposed param estimator.tactile_gate_m.
  double gate_m = 0.02;
  /// Damping of the translation relative to the pads' information: this share of the mean
  /// translational diagonal of W W^T (sum |n_k|^2 / 3) is added to it, so that a direction few pad
  /// normals constrain (the vertical of a grasp with nearly horizontal normals) moves slowly and
  /// vision dominates it. 0: plain Gauss-Newton.
  double relative_damping = 0.05;
};

void init_tactile_scratch(const Model& model, TactileScratch& scratch);

/// Tactile correction: for every touching pad k (readings[k].touching), x_k the contact location
/// the pad senses (readings[k].point_world_m, a point of the real surface) or, for a pad that
/// reports no location, the pad's point from `pad_kinematics`; its nearest point o_k, normal n_k and
/// distance l_hat_k against the estimated object; then d c_hat = (W W^T + damping^2 I)^-1 W l_hat (the damped (W^T)^+ l_hat, a twist at
/// the object origin) and world_T_object <- displace(world_T_object, estimator_tactile_gain * d c_hat).
/// Moving the object by dc changes l by -W^T dc, so the step drives l_hat towards 0. Returns the
/// number of pads used (0: no change). No-op until the estimate is initialised.
int estimator_tactile_update(const Model& model, const Params& params, const ObjectModel& object,
                             const std::vector<TactileReading>& readings, const KinematicsData& pad_kinematics,
                             ObjectEstimate& estimate, TactileScratch& scratch);

}  // namespace graspd::engine
