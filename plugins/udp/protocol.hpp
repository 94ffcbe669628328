// The graspd UDP driver protocol (api/driver-udp.md): fixed little-endian packets, encoded and
// decoded byte by byte (no struct punning), shared by the udp plugin and graspd-fake-robot.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <span>

namespace graspd::udp {

inline constexpr std::array<std::uint8_t, 4> kMagic = {'G', 'D', 'U', '1'};
inline constexpr std::uint8_t kTypeCommand = 1;
inline constexpr std::uint8_t kTypeState = 2;
inline constexpr std::size_t kMaxJoints = 48;
inline constexpr std::size_t kMaxPads = 32;
inline constexpr std::size_t kHeaderBytes = 48;
inline constexpr std::size_t kCommandJointBytes = 25;  // mode u8, position, velocity, torque f64
inline constexpr std::size_t kStateJointBytes = 24;    // position, velocity, torque f64
inline constexpr std::size_t kStatePadBytes = 9;       // force f64, touching u8
inline constexpr std::size_t kVisionBytes = 72;        // exposure time, x y z, qw qx qy qz, visible share
inline constexpr std::size_t kMaxPacketBytes = 1472;   // one Ethernet frame of UDP payload

// Command flags.
inline constexpr std::uint8_t kCommandActive = 1u << 0;  ///< targets are live (else the robot holds)
inline constexpr std::uint8_t kCommandHold = 1u << 1;    ///< safe stop: hold position, zero velocity
inline constexpr std::uint8_t kCommandHello = 1u << 2;   ///< configure: answer with a state, move nothing
// State flags.
inline constexpr std::uint8_t kStateVision = 1u << 0;  ///< a vision block follows the pads
inline constexpr std::uint8_t kStateFault = 1u << 1;   ///< the controller is in its own fault / e-stop

struct JointCommand {
  std::uint8_t mode = 0;  ///< 0 position, 1 velocity, 2 torque (engine CommandMode)
  double position = 0, velocity = 0, torque = 0;
};
struct CommandPacket {
  std::uint8_t flags = 0;
  std::uint16_t joint_count = 0;
  std::uint64_t sequence = 0;
  std::uint64_t host_time_ns = 0;           ///< host steady clock at sending
  std::uint64_t last_state_sequence = 0;    ///< newest state the host has
  std::array<JointCommand, kMaxJoints> joints{};
};

struct JointState {
  double position = 0, velocity = 0, torque = 0;
};
struct PadState {
  double force_N = 0;
  bool touching = false;
};
struct VisionBlock {
  double exposure_time_s = 0;  ///< robot clock
  std::array<double, 3> position_m{};
  std::array<double, 4> quaternion_wxyz{1, 0, 0, 0};
  double visible_share = 1;
};
struct StatePacket {
  std::uint8_t flags = 0;
  std::uint16_t joint_count = 0;
  std::uint16_t pad_count = 0;
  std::uint64_t sequence = 0;
  std::uint64_t robot_time_ns = 0;           ///< robot clock when measured
  std::uint64_t echo_command_sequence = 0;   ///< the newest command applied (0: none)
  std::uint64_t echo_host_time_ns = 0;       ///< that command's host_time_ns
  std::array<JointState, kMaxJoints> joints{};
  std::array<PadState, kMaxPads> pads{};
  VisionBlock vision;
};

namespace detail {
inline void put_u8(std::uint8_t*& p, std::uint8_t v) { *p++ = v; }
inline void put_u16(std::uint8_t*& p, std::uint16_t v) {
  for (int i = 0; i < 2; ++i) *p++ = static_cast<std::uint8_t>(v >> (8 * i));
}
inline void put_u64(std::uint8_t*& p, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) *p++ = static_cast<std::uint8_t>(v >> (8 * i));
}
inline void put_f64(std::uint8_t*& p, double v) {
  std::uint64_t bits;
  std::memcpy(&bits, &v, 8);
  put_u64(p, bits);
}
inline std::uint8_t get_u8(const std::uint8_t*& p) { return *p++; }
inline std::uint16_t get_u16(const std::uint8_t*& p) {
  std::uint16_t v = 0;
  for (int i = 0; i < 2; ++i) v = static_cast<std::uint16_t>(v | (static_cast<std::uint16_t>(*p++) << (8 * i)));
  return v;
}
inline std::uint64_t get_u64(const std::uint8_t*& p) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(*p++) << (8 * i);
  return v;
}
inline double get_f64(const std::uint8_t*& p) {
  const std::uint64_t bits = get_u64(p);
  double v;
  std::memcpy(&v, &bits, 8);
  return v;
}
inline std::uint8_t* header(std::uint8_t* p, std::uint8_t type, std::uint8_t flags) {
  for (auto b : kMagic) *p++ = b;
  put_u8(p, type);
  put_u8(p, flags);
  return p;
}
}  // namespace detail

inline std::size_t command_size(std::size_t joints) { return kHeaderBytes + joints * kCommandJointBytes; }
inline std::size_t state_size(std::size_t joints, std::size_t pads, bool vision) {
  return kHeaderBytes + joints * kStateJointBytes + pads * kStatePadBytes + (vision ? kVisionBytes : 0);
}

/// Encodes into `out` (kMaxPacketBytes); returns the size, 0 when it does not fit.
inline std::size_t encode(const CommandPacket& c, std::span<std::uint8_t> out) {
  using namespace detail;
  const std::size_t size = command_size(c.joint_count);
  if (c.joint_count > kMaxJoints || size > out.size()) return 0;
  std::uint8_t* p = header(out.data(), kTypeCommand, c.flags);
  put_u16(p, c.joint_count);
  put_u16(p, 0);  // pad count: unused in commands
  for (int i = 0; i < 6; ++i) put_u8(p, 0);
  put_u64(p, c.sequence);
  put_u64(p, c.host_time_ns);
  put_u64(p, c.last_state_sequence);
  put_u64(p, 0);  // reserved
  for (std::size_t j = 0; j < c.joint_count; ++j) {
    put_u8(p, c.joints[j].mode);
    put_f64(p, c.joints[j].position);
    put_f64(p, c.joints[j].velocity);
    put_f64(p, c.joints[j].torque);
  }
  return size;
}

inline std::size_t encode(const StatePacket& s, std::span<std::uint8_t> out) {
  using namespace detail;
  const bool vision = (s.flags & kStateVision) != 0;
  const std::size_t size = state_size(s.joint_count, s.pad_count, vision);
  if (s.joint_count > kMaxJoints || s.pad_count > kMaxPads || size > out.size()) return 0;
  std::uint8_t* p = header(out.data(), kTypeState, s.flags);
  put_u16(p, s.joint_count);
  put_u16(p, s.pad_count);
  for (int i = 0; i < 6; ++i) put_u8(p, 0);
  put_u64(p, s.sequence);
  put_u64(p, s.robot_time_ns);
  put_u64(p, s.echo_command_sequence);
  put_u64(p, s.echo_host_time_ns);
  for (std::size_t j = 0; j < s.joint_count; ++j) {
    put_f64(p, s.joints[j].position);
    put_f64(p, s.joints[j].velocity);
    put_f64(p, s.joints[j].torque);
  }
  for (std::size_t k = 0; k < s.pad_count; ++k) {
    put_f64(p, s.pads[k].force_N);
    put_u8(p, s.pads[k].touching ? 1 : 0);
  }
  if (vision) {
    put_f64(p, s.vision.exposure_time_s);
    for (double v : s.vision.position_m) put_f64(p, v);
    for (double v : s.vision.quaternion_wxyz) put_f64(p, v);
    put_f64(p, s.vision.visible_share);
  }
  return size;
}

/// What a decode found wrong (nullptr: the packet is good).
using DecodeError = const char*;

namespace detail {
inline DecodeError check_header(std::span<const std::uint8_t> in, std::uint8_t type) {
  if (in.size() < kHeaderBytes) return "shorter than the 48-byte header";
  if (!std::equal(kMagic.begin(), kMagic.end(), in.begin())) return "bad magic (not GDU1)";
  if (in[4] != type) return "unexpected packet type";
  return nullptr;
}
}  // namespace detail

inline DecodeError decode(std::span<const std::uint8_t> in, CommandPacket& c) {
  using namespace detail;
  if (DecodeError e = check_header(in, kTypeCommand)) return e;
  const std::uint8_t* p = in.data() + 5;
  c.flags = get_u8(p);
  c.joint_count = get_u16(p);
  p += 2 + 6;
  if (c.joint_count > kMaxJoints) return "too many joints";
  if (in.size() != command_size(c.joint_count)) return "size does not match the joint count";
  c.sequence = get_u64(p);
  c.host_time_ns = get_u64(p);
  c.last_state_sequence = get_u64(p);
  p += 8;
  for (std::size_t j = 0; j < c.joint_count; ++j) {
    c.joints[j].mode = get_u8(p);
    c.joints[j].position = get_f64(p);
    c.joints[j].velocity = get_f64(p);
    c.joints[j].torque = get_f64(p);
    if (c.joints[j].mode > 2) return "unknown joint mode";
    if (!std::isfinite(c.joints[j].position) || !std::isfinite(c.joints[j].velocity) || !std::isfinite(c.joints[j].torque))
      return "non-finite target";
  }
  return nullptr;
}

inline DecodeError decode(std::span<const std::uint8_t> in, StatePacket& s) {
  using namespace detail;
  if (DecodeError e = check_header(in, kTypeState)) return e;
  const std::uint8_t* p = in.data() + 5;
  s.flags = get_u8(p);
  s.joint_count = get_u16(p);
  s.pad_count = get_u16(p);
  p += 6;
  if (s.joint_count > kMaxJoints || s.pad_count > kMaxPads) return "too many joints or pads";
  if (in.size() != state_size(s.joint_count, s.pad_count, (s.flags & kStateVision) != 0))
    return "size does not match the joint and pad counts";
  s.sequence = get_u64(p);
  s.robot_time_ns = get_u64(p);
  s.echo_command_sequence = get_u64(p);
  s.echo_host_time_ns = get_u64(p);
  for (std::size_t j = 0; j < s.joint_count; ++j) {
    s.joints[j].position = get_f64(p);
    s.joints[j].velocity = get_f64(p);
    s.joints[j].torque = get_f64(p);
    if (!std::isfinite(s.joints[j].position) || !std::isfinite(s.joints[j].velocity) || !std::isfinite(s.joints[j].torque))
      return "non-finite joint state";
  }
  for (std::size_t k = 0; k < s.pad_count; ++k) {
    s.pads[k].force_N = get_f64(p);
    s.pads[k].touching = get_u8(p) != 0;
  }
  if (s.flags & kStateVision) {
    s.vision.exposure_time_s = get_f64(p);
    for (double& v : s.vision.position_m) v = get_f64(p);
    for (double& v : s.vision.quaternion_wxyz) v = get_f64(p);
    s.vision.visible_share = get_f64(p);
  }
  return nullptr;
}

}  // namespace graspd::udp
