// The vision sensor: a camera that measures the object pose at `vision_rate_hz`, delivered
// `vision_latency_ms` after exposure, with Gaussian noise that grows as the robot's links hide
// the object, and no measurement when too much is hidden or the object leaves the field of view.
// All buffers are sized by `init_vision`; capture and receive allocate nothing.
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include "engine/kinematics/kinematics.hpp"
#include "engine/model/model.hpp"

namespace graspd::engine {

/// One measured object pose.
struct VisionMeasurement {
  double exposure_time_s = 0.0;  ///< when the image was taken (the pose is the one at this time)
  double arrival_time_s = 0.0;   ///< exposure_time_s + vision_latency_ms / 1000
  Pose world_T_object;           ///< measured (noisy) pose
  double visible_share = 0.0;    ///< share of the camera-facing surface samples not hidden, (0, 1]
};

/// What a call of `vision_capture` did.
enum class VisionStatus : std::uint8_t {
  NotDue,     ///< no frame due at this time
  Captured,   ///< a frame was exposed and is in flight
  Occluded,   ///< a frame was due, but the hidden share exceeded vision_occlusion_limit
  OutOfView,  ///< a frame was due, but the object centre was behind the camera or outside the FOV
  QueueFull,  ///< a frame was due, but every in-flight slot was taken (latency x rate grew after init)
};

const char* vision_status_name(VisionStatus status);

/// A robot collision shape that can hide the object: LinkModel::collisions[collision] of `link`.
struct VisionOccluder {
  int link = -1;
  int collision = -1;
  double bounding_radius_m = 0.0;  ///< about the geometry origin
};

/// Counters of what the camera did since `init_vision`.
struct VisionCounters {
  std::int64_t captured = 0;
  std::int64_t occluded = 0;
  std::int64_t out_of_view = 0;
  std::int64_t queue_full = 0;
  std::int64_t skipped = 0;     ///< frames due more often than capture was called (rate > tick rate)
  std::int64_t delivered = 0;   ///< returned by vision_receive
  std::int64_t superseded = 0;  ///< arrived, but a newer frame arrived by the same receive
};

/// Per-session state of the camera.
struct VisionState {
  // The object's surface samples, in the object frame (fixed by init_vision).
  std::vector<Vec3> sample_points_object_m;
  std::vector<Vec3> sample_normals_object;
  double object_radius_m = 0.0;  ///< largest sample distance from the object origin

  // The robot's collision shapes, and per-capture scratch: the ones near the line of sight.
  std::vector<VisionOccluder> occluders;
  std::vector<int> active_occluders;               ///< scratch: indices into occluders
  std::vector<Pose> active_geometry_T_world;       ///< scratch: their placement (inverse)
  std::vector<Vec3> active_centre_world_m;         ///< scratch: their geometry origins, from the camera
  std::vector<Vec3> active_camera_geometry_m;      ///< scratch: the camera in their frames
  int active_count = 0;

  // Frames in flight, a ring queue in exposure order: slots [head, head + count) modulo capacity.
  std::vector<VisionMeasurement> in_flight;
  int in_flight_head = 0;
  int in_flight_count = 0;

  // Frame schedule: frame n is due at schedule_origin_s + n / schedule_rate_hz.
  double schedule_rate_hz = 0.0;
  double schedule_origin_s = 0.0;
  std::int64_t next_frame_index = 0;
  bool schedule_started = false;
  double last_exposure_s = -1e300;  ///< of the last due frame (captured or dropped)

  double last_delivered_exposure_s = -1e300;

  // Diagnostics of the last due frame.
  VisionStatus last_status = VisionStatus::NotDue;
  double last_visible_share = 0.0;  ///< also when the frame was dropped
  int last_facing_samples = 0;      ///< samples facing the camera at that frame
  VisionCounters counters;
};

/// Samples the surface of `object` (`sample_count` points of a Fibonacci sphere of directions,
/// each taken to the surface along its ray from the centre), lists the robot's collision shapes
/// and sizes the in-flight queue for the current latency x rate (with headroom, at least 64).
void init_vision(const Model& model, const ObjectModel& object, const Params& params, VisionState& state,
                 int sample_count = 64);

/// Exposes a frame when one is due at `t_s` (first call: now; then every 1 / vision_rate_hz,
/// on the first call at or after the due time; a clock that goes back restarts the schedule and
/// drops the frames in flight): the true pose plus noise of standard deviation
/// vision_noise_m and vision_noise_rad (per axis) divided by sqrt(visible share). The visible
/// share counts the camera-facing surface samples inside the field of view whose line of sight
/// misses every link collision shape placed by `link_poses` (the true robot, every link placed:
/// after `forward_kinematics`, not only the hand subtree). A cone FOV of full angle
/// Model::camera.fov_deg about +z.
VisionStatus vision_capture(const Model& model, const Params& params, std::mt19937_64& rng, double t_s,
                            const Pose& true_world_T_object, const KinematicsData& link_poses, VisionState& state);

/// Takes every in-flight frame that has arrived by `t_s` out of the queue and returns the newest
/// of them in `out` (true), or false when none arrived since the last call (`out` untouched).
bool vision_receive(double t_s, VisionState& state, VisionMeasurement& out);

/// The visible share of the camera-facing surface samples for the object at `world_T_object`
/// with the links at `link_poses` (the computation behind vision_capture, exposed for tests and
/// telemetry). Writes the number of facing samples to `facing_samples`.
double vision_visible_share(const Model& model, const Pose& world_T_object, const KinematicsData& link_poses,
                            VisionState& state, int& facing_samples);

/// True when the object centre is in front of the camera and inside its field of view.
bool vision_in_view(const CameraModel& camera, const Vec3& point_world_m);

}  // namespace graspd::engine
