#include "engine/sensors/vision.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "engine/sensors/raycast.hpp"

namespace graspd::engine {
namespace {

constexpr double kTimeEpsilon_s = 1e-9;  ///< clock comparisons tolerate this much rounding
constexpr int kMinQueueCapacity = 64;

/// Squared distance from the segment [0, d] to q (both relative to the segment start), given
/// 1 / |d|^2 (0 for a degenerate segment).
inline double segment_distance_squared(const Vec3& q, const Vec3& d, double inv_dd) {
  const double s = std::clamp(q.dot(d) * inv_dd, 0.0, 1.0);
  return (q - s * d).squaredNorm();
}

inline double inverse_or_zero(double x) { return x > 0.0 ? 1.0 / x : 0.0; }

/// Is `point_camera` (camera frame) in front of the camera and within the cone of half angle
/// acos(cos_half_fov)?
bool in_cone(const Vec3& point_camera, double cos_half_fov) {
  return point_camera.z() > 0.0 && point_camera.z() >= cos_half_fov * point_camera.norm();
}

double cos_half_fov(const CameraModel& camera) { return std::cos(0.5 * camera.fov_deg * M_PI / 180.0); }

}  // namespace

const char* vision_status_name(VisionStatus status) {
  switch (status) {
    case VisionStatus::NotDue: return "not_due";
    case VisionStatus::Captured: return "captured";
    case VisionStatus::Occluded: return "occluded";
    case VisionStatus::OutOfView: return "out_of_view";
    case VisionStatus::QueueFull: return "queue_full";
  }
  return "unknown";
}

void init_vision(const Model& model, const ObjectModel& object, const Params& params, VisionState& state,
                 int sample_count) {
  assert(sample_count > 0);
  state = VisionState{};

  // Surface samples: Fibonacci directions from the centre, each ray taken to where it leaves the
  // (convex, centre-containing) object; the normal from a query just outside that point.
  const double reach_m = 2.0 * bounding_radius_m(object.shape) + 0.01;
  const double golden_angle = M_PI * (3.0 - std::sqrt(5.0));
  state.sample_points_object_m.reserve(sample_count);
  state.sample_normals_object.reserve(sample_count);
  for (int i = 0; i < sample_count; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / sample_count;
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double phi = golden_angle * i;
    const Vec3 direction(r * std::cos(phi), r * std::sin(phi), z);
    const Vec3 far_m = reach_m * direction;
    double s_enter = 0.0, s_exit = 0.0;
    Vec3 point_m;
    if (segment_shape_interval(object.shape, Vec3::Zero(), far_m, s_enter, s_exit) && s_enter <= 0.0) {
      point_m = s_exit * far_m;
    } else {
      point_m = nearest_surface_point(object.shape, far_m).point_m;  // origin outside the shape
    }
    const SurfacePoint sp = nearest_surface_point(object.shape, point_m + 1e-6 * direction);
    state.sample_points_object_m.push_back(sp.point_m);
    state.sample_normals_object.push_back(sp.normal);
    state.object_radius_m = std::max(state.object_radius_m, sp.point_m.norm());
  }

  // Every collision shape of the robot may hide the object.
  for (size_t l = 0; l < model.robot.links.size(); ++l) {
    const auto& collisions = model.robot.links[l].collisions;
    for (size_t c = 0; c < collisions.size(); ++c)
      state.occluders.push_back(
          {static_cast<int>(l), static_cast<int>(c), bounding_radius_m(collisions[c].shape)});
  }
  state.active_occluders.assign(state.occluders.size(), -1);
  state.active_geometry_T_world.assign(state.occluders.size(), Pose{});
  state.active_centre_world_m.assign(state.occluders.size(), Vec3::Zero());
  state.active_camera_geometry_m.assign(state.occluders.size(), Vec3::Zero());

  // In flight: latency x rate frames, with headroom for a later change of either.
  const double in_flight = params.vision_latency_ms * 1e-3 * params.vision_rate_hz;
  const int capacity = std::max(kMinQueueCapacity, static_cast<int>(std::ceil(2.0 * in_flight)) + 4);
  state.in_flight.assign(capacity, VisionMeasurement{});
}

bool vision_in_view(const CameraModel& camera, const Vec3& point_world_m) {
  const Vec3 p_camera = camera.world_T_camera.rotation.transpose() *
                        (point_world_m - camera.world_T_camera.translation_m);
  return in_cone(p_camera, cos_half_fov(camera));
}

double vision_visible_share(const Model& model, const Pose& world_T_object, const KinematicsData& link_poses,
                            VisionState& state, int& facing_samples) {
  const Pose& world_T_camera = model.camera.world_T_camera;
  const Pose camera_T_world = world_T_camera.inverse();
  const Vec3& camera_m = world_T_camera.translation_m;
  const Vec3& centre_m = world_T_object.translation_m;
  const double cos_half = cos_half_fov(model.camera);
  assert(link_poses.world_T_link.size() >= model.robot.links.size());

  // The shapes near the line of sight: every ray to the object lies within object_radius of
  // the camera-centre segment.
  state.active_count = 0;
  const Vec3 to_centre = centre_m - camera_m;
  const double inv_centre_dd = inverse_or_zero(to_centre.squaredNorm());
  for (size_t i = 0; i < state.occluders.size(); ++i) {
    const VisionOccluder& o = state.occluders[i];
    const LinkGeometry& g = model.robot.links[o.link].collisions[o.collision];
    const Pose world_T_geometry = link_poses.world_T_link[o.link] * g.link_T_geometry;
    const double reach_m = o.bounding_radius_m + state.object_radius_m;
    if (segment_distance_squared(world_T_geometry.translation_m - camera_m, to_centre, inv_centre_dd) >
        reach_m * reach_m)
      continue;
    state.active_occluders[state.active_count] = static_cast<int>(i);
    state.active_geometry_T_world[state.active_count] = world_T_geometry.inverse();
    state.active_centre_world_m[state.active_count] = world_T_geometry.translation_m - camera_m;
    state.active_camera_geometry_m[state.active_count] = state.active_geometry_T_world[state.active_count] * camera_m;
    ++state.active_count;
  }

  int facing = 0, visible = 0;
  for (size_t k = 0; k < state.sample_points_object_m.size(); ++k) {
    const Vec3 point_m = world_T_object * state.sample_points_object_m[k];
    const Vec3 normal = world_T_object.rotation * state.sample_normals_object[k];
    if (normal.dot(camera_m - point_m) <= 0.0) continue;  // faces away: not part of the view
    ++facing;
    if (!in_cone(camera_T_world * point_m, cos_half)) continue;  // outside the image
    bool hidden = false;
    const Vec3 ray = point_m - camera_m;
    const double inv_ray_dd = inverse_or_zero(ray.squaredNorm());
    for (int a = 0; a < state.active_count && !hidden; ++a) {
      const VisionOccluder& o = state.occluders[state.active_occluders[a]];
      if (segment_distance_squared(state.active_centre_world_m[a], ray, inv_ray_dd) >
          o.bounding_radius_m * o.bounding_radius_m)
        continue;
      const Pose& geometry_T_world = state.active_geometry_T_world[a];
      hidden = segment_hits_shape(model.robot.links[o.link].collisions[o.collision].shape,
                                  state.active_camera_geometry_m[a], geometry_T_world * point_m);
    }
    if (!hidden) ++visible;
  }
  facing_samples = facing;
  return facing > 0 ? static_cast<double>(visible) / facing : 0.0;
}

VisionStatus vision_capture(const Model& model, const Params& params, std::mt19937_64& rng, double t_s,
                            const Pose& true_world_T_object, const KinematicsData& link_poses, VisionState& state) {
  const double rate_hz = params.vision_rate_hz;
  if (!(rate_hz > 0.0)) return VisionStatus::NotDue;
  // A clock that went back before the last exposure (a session reset): drop the frames in flight.
  if (state.schedule_started && t_s + kTimeEpsilon_s < state.last_exposure_s) {
    state.in_flight_count = 0;
    state.in_flight_head = 0;
    state.last_delivered_exposure_s = -1e300;
    state.schedule_started = false;
  }
  // (Re)start the schedule on the first call and when the rate changes: a frame is due now.
  if (!state.schedule_started || rate_hz != state.schedule_rate_hz) {
    state.schedule_started = true;
    state.schedule_rate_hz = rate_hz;
    state.schedule_origin_s = t_s;
    state.next_frame_index = 0;
  }
  const double due_s = state.schedule_origin_s + static_cast<double>(state.next_frame_index) / rate_hz;
  if (t_s + kTimeEpsilon_s < due_s) return VisionStatus::NotDue;

  // This frame is exposed now; frames also due by now (rate above the call rate) are skipped.
  const auto due_by_now =
      static_cast<std::int64_t>(std::floor((t_s + kTimeEpsilon_s - state.schedule_origin_s) * rate_hz)) + 1;
  const std::int64_t next = std::max(state.next_frame_index + 1, due_by_now);
  state.counters.skipped += next - (state.next_frame_index + 1);
  state.next_frame_index = next;
  state.last_exposure_s = t_s;

  VisionStatus status;
  state.last_visible_share = 0.0;
  state.last_facing_samples = 0;
  if (!vision_in_view(model.camera, true_world_T_object.translation_m)) {
    status = VisionStatus::OutOfView;
    ++state.counters.out_of_view;
  } else {
    const double share =
        vision_visible_share(model, true_world_T_object, link_poses, state, state.last_facing_samples);
    state.last_visible_share = share;
    if (share <= 0.0 || 1.0 - share > params.vision_occlusion_limit) {
      status = VisionStatus::Occluded;
      ++state.counters.occluded;
    } else if (state.in_flight_count >= static_cast<int>(state.in_flight.size())) {
      status = VisionStatus::QueueFull;
      ++state.counters.queue_full;
    } else {
      // Noise grows as the object hides: sigma / sqrt(visible share).
      const double scale = 1.0 / std::sqrt(share);
      std::normal_distribution<double> unit(0.0, 1.0);
      Vec3 dp, dw;
      for (int i = 0; i < 3; ++i) dp[i] = unit(rng);
      for (int i = 0; i < 3; ++i) dw[i] = unit(rng);
      const int capacity = static_cast<int>(state.in_flight.size());
      VisionMeasurement& m = state.in_flight[(state.in_flight_head + state.in_flight_count) % capacity];
      ++state.in_flight_count;
      m.exposure_time_s = t_s;
      m.arrival_time_s = t_s + params.vision_latency_ms * 1e-3;
      m.world_T_object.translation_m = true_world_T_object.translation_m + (params.vision_noise_m * scale) * dp;
      m.world_T_object.rotation = so3_exp((params.vision_noise_rad * scale) * dw) * true_world_T_object.rotation;
      m.visible_share = share;
      status = VisionStatus::Captured;
      ++state.counters.captured;
    }
  }
  state.last_status = status;
  return status;
}

bool vision_receive(double t_s, VisionState& state, VisionMeasurement& out) {
  const int capacity = static_cast<int>(state.in_flight.size());
  int newest = -1;  // slot of the newest arrived frame, copied out before the compaction below
  for (int i = 0; i < state.in_flight_count; ++i) {
    const int slot = (state.in_flight_head + i) % capacity;
    const VisionMeasurement& m = state.in_flight[slot];
    if (m.arrival_time_s <= t_s + kTimeEpsilon_s &&
        (newest < 0 || m.exposure_time_s > state.in_flight[newest].exposure_time_s))
      newest = slot;
  }
  if (newest < 0) return false;
  const bool fresh = state.in_flight[newest].exposure_time_s > state.last_delivered_exposure_s;
  if (fresh) out = state.in_flight[newest];

  // Compact the queue in place, keeping the frames still in flight in their order.
  int arrived = 0, kept = 0;
  for (int i = 0; i < state.in_flight_count; ++i) {
    const VisionMeasurement& m = state.in_flight[(state.in_flight_head + i) % capacity];
    if (m.arrival_time_s <= t_s + kTimeEpsilon_s) {
      ++arrived;
      continue;
    }
    if (kept != i) state.in_flight[(state.in_flight_head + kept) % capacity] = m;
    ++kept;
  }
  state.in_flight_count = kept;
  if (kept == 0) state.in_flight_head = 0;
  state.counters.superseded += arrived - 1;
  if (!fresh) return false;  // only when frames arrive out of exposure order (latency cut mid-run)
  state.last_delivered_exposure_s = out.exposure_time_s;
  ++state.counters.delivered;
  return true;
}

}  // namespace graspd::engine
