// Rigid transforms and twists. Frames are named in variables as `a_T_b` (b expressed in a).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace graspd::engine {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Quat = Eigen::Quaterniond;

/// A rigid transform a_T_b: maps coordinates in frame b to frame a. Translation in metres.
struct Pose {
  Mat3 rotation = Mat3::Identity();
  Vec3 translation_m = Vec3::Zero();

  static Pose identity() { return {}; }
  static Pose from_translation(const Vec3& t_m) { return {Mat3::Identity(), t_m}; }

  Vec3 operator*(const Vec3& point_b) const { return rotation * point_b + translation_m; }
  Pose operator*(const Pose& b_T_c) const {
    return {rotation * b_T_c.rotation, rotation * b_T_c.translation_m + translation_m};
  }
  Pose inverse() const {
    Mat3 rt = rotation.transpose();
    return {rt, -(rt * translation_m)};
  }
  bool all_finite() const { return rotation.allFinite() && translation_m.allFinite(); }
};

/// [v]x, the cross-product matrix: skew(a) * b == a.cross(b).
inline Mat3 skew(const Vec3& v) {
  Mat3 m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

/// Exponential map of so(3): rotation by |w| rad about w/|w|.
inline Mat3 so3_exp(const Vec3& w_rad) {
  const double angle = w_rad.norm();
  if (angle < 1e-12) return Mat3::Identity() + skew(w_rad);
  return Eigen::AngleAxisd(angle, w_rad / angle).toRotationMatrix();
}

/// Logarithm of SO(3): the rotation vector (rad) of R.
inline Vec3 so3_log(const Mat3& rotation) {
  Eigen::AngleAxisd aa(rotation);
  return aa.angle() * aa.axis();
}

/// Moves a body pose by a base-frame twist taken at the body origin: the origin moves by
/// `twist.head<3>()` (m) and the body turns about its own origin by `twist.tail<3>()` (rad),
/// both expressed in the base frame. This is the integration used for the palm and the objects.
inline Pose displace(const Pose& base_T_body, const Vec6& twist_at_origin) {
  return {so3_exp(twist_at_origin.tail<3>()) * base_T_body.rotation,
          base_T_body.translation_m + twist_at_origin.head<3>()};
}

/// The base-frame twist at the origin that takes `from` to `to` (the inverse of `displace`).
inline Vec6 twist_between(const Pose& from, const Pose& to) {
  Vec6 d;
  d.head<3>() = to.translation_m - from.translation_m;
  d.tail<3>() = so3_log(to.rotation * from.rotation.transpose());
  return d;
}

/// Rotation from roll-pitch-yaw (URDF convention: R = Rz(yaw) Ry(pitch) Rx(roll)).
inline Mat3 rotation_from_rpy(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch, Vec3::UnitY()) *
          Eigen::AngleAxisd(roll, Vec3::UnitX()))
      .toRotationMatrix();
}

}  // namespace graspd::engine
