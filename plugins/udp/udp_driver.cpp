// The `udp` driver plugin: a robot controller over UDP (api/driver-udp.md). Plain POSIX sockets,
// non-blocking: read() drains every datagram that has arrived and keeps the newest state
// (latest packet wins), write() sends one command datagram; neither waits. Only configure()
// waits, up to connect_timeout_s, for the controller's first answer.
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <linux/net_tstamp.h>
#include <time.h>

#include <cerrno>
#include <cstring>
#include <nlohmann/json.hpp>

#include "engine/driver/plugin.hpp"
#include "plugins/udp/protocol.hpp"

namespace {

using namespace graspd::engine;
namespace udp = graspd::udp;

std::uint64_t to_ns(double s) { return static_cast<std::uint64_t>(std::llround(s * 1e9)); }

/// Round-trip times: 1 us bins up to 20 ms (fixed, no allocation after construction).
class RttHistogram {
 public:
  void add(double s) {
    const auto bin = static_cast<std::size_t>(std::clamp(s * 1e6, 0.0, static_cast<double>(kBins - 1)));
    ++bins_[bin];
    ++count_;
    max_s_ = std::max(max_s_, s);
  }
  double quantile(double q) const {
    if (count_ == 0) return 0.0;
    const auto target = static_cast<std::int64_t>(std::ceil(q * static_cast<double>(count_)));
    std::int64_t seen = 0;
    for (std::size_t i = 0; i < kBins; ++i) {
      seen += bins_[i];
      if (seen >= target) return (static_cast<double>(i) + 0.5) * 1e-6;
    }
    return max_s_;
  }
  std::int64_t count() const { return count_; }
  double max_s() const { return max_s_; }

 private:
  static constexpr std::size_t kBins = 20000;
  std::array<std::int64_t, kBins> bins_{};
  std::int64_t count_ = 0;
  double max_s_ = 0.0;
};

class UdpDriver final : public Driver {
 public:
  ~UdpDriver() override { close_socket(); }

  DriverResult init(const DriverInfo& info, const std::string& config_json) override {
    const auto j = nlohmann::json::parse(config_json, nullptr, false);
    if (j.is_discarded() || !j.is_object()) return fail("the configuration is not a JSON object");
    for (const auto& [key, value] : j.items()) {
      if (key == "host") {
        if (!value.is_string()) return fail("'host' must be an IPv4 address string");
        host_ = value.get<std::string>();
      } else if (key == "port" || key == "local_port") {
        if (!value.is_number_integer() || value.get<long>() < (key == "port" ? 1 : 0) || value.get<long>() > 65535)
          return fail("'" + key + "' must be an integer port in [" + (key == "port" ? "1" : "0") + ", 65535]");
        (key == "port" ? port_ : local_port_) = value.get<int>();
      } else if (key == "connect_timeout_s") {
        if (!value.is_number() || !(value.get<double>() > 0) || value.get<double>() > 30)
          return fail("'connect_timeout_s' must be a number in (0, 30]");
        connect_timeout_s_ = value.get<double>();
      } else if (key != "safety") {  // the host's safety layer reads "safety"
        return fail("unknown configuration key '" + key + "' (known: host, port, local_port, connect_timeout_s, safety)");
      }
    }
    if (::inet_pton(AF_INET, host_.c_str(), &peer_.sin_addr) != 1) return fail("'host' " + host_ + " is not an IPv4 address");
    peer_.sin_family = AF_INET;
    peer_.sin_port = htons(static_cast<std::uint16_t>(port_));
    if (info.joint_names.size() > udp::kMaxJoints || info.pad_names.size() > udp::kMaxPads)
      return fail("the protocol carries at most " + std::to_string(udp::kMaxJoints) + " joints and " +
                  std::to_string(udp::kMaxPads) + " pads");
    joints_ = info.joint_names.size();
    pads_ = info.pad_names.size();
    command_.joint_count = static_cast<std::uint16_t>(joints_);
    return DriverResult::Ok;
  }

  DriverResult configure() override {
    close_socket();
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (fd_ < 0) return fail(std::string("socket: ") + std::strerror(errno));
    sockaddr_in local{};
    local.sin_family = AF_INET;
    local.sin_addr.s_addr = htonl(INADDR_ANY);
    local.sin_port = htons(static_cast<std::uint16_t>(local_port_));
    if (::bind(fd_, reinterpret_cast<sockaddr*>(&local), sizeof local) != 0)
      return fail("bind to local port " + std::to_string(local_port_) + ": " + std::strerror(errno));
    // connect(): the kernel then drops datagrams from anyone but the controller.
    if (::connect(fd_, reinterpret_cast<sockaddr*>(&peer_), sizeof peer_) != 0)
      return fail("connect to " + peer_text() + ": " + std::strerror(errno));
    // Kernel receive timestamps: the round trip is measured to the packet's arrival, not to the
    // loop tick that reads it.
    const int on = 1;
    kernel_stamps_ = ::setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on) == 0;
    // Hello until the controller answers (state readable), or the timeout.
    const double deadline = driver_clock_s() + connect_timeout_s_;
    while (driver_clock_s() < deadline) {
      send_command(driver_clock_s(), udp::kCommandHello);
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 20) > 0 && drain(driver_clock_s()) > 0) return DriverResult::Ok;
    }
    return fail("no answer from the controller at " + peer_text() + " within " + std::to_string(connect_timeout_s_) +
                " s (is graspd-fake-robot or the robot running?)");
  }
  DriverResult activate() override {
    active_ = true;
    return DriverResult::Ok;
  }
  DriverResult deactivate() override {
    active_ = false;
    hold_ = false;
    return DriverResult::Ok;
  }
  DriverResult cleanup() override {
    active_ = false;
    close_socket();
    return DriverResult::Ok;
  }
  DriverResult on_error() override {
    hold_ = true;  // every further command asks the controller to hold
    if (fd_ >= 0) send_command(driver_clock_s(), udp::kCommandHold);
    return DriverResult::Ok;
  }

  DriverResult read(double now_s, DriverState& s) override {
    if (fd_ < 0) return fail("read before configure");
    drain(now_s);
    if (socket_error_) return DriverResult::Error;
    if (have_state_ && latest_.sequence != delivered_) {
      delivered_ = latest_.sequence;
      s.sequence = latest_.sequence;
      s.stamp_s = static_cast<double>(latest_.robot_time_ns) * 1e-9;
      s.received_s = latest_received_s_;
      for (std::size_t j = 0; j < joints_; ++j) {
        const auto i = static_cast<Eigen::Index>(j);
        s.joint_position_rad[i] = latest_.joints[j].position;
        s.joint_velocity_rad_s[i] = latest_.joints[j].velocity;
        s.joint_torque_Nm[i] = latest_.joints[j].torque;
      }
      for (std::size_t k = 0; k < pads_ && k < s.pads.size(); ++k) {
        s.pads[k].force_N = latest_.pads[k].force_N;
        s.pads[k].touching = latest_.pads[k].touching;
      }
      s.vision_valid = (latest_.flags & udp::kStateVision) != 0;
      if (s.vision_valid) {
        const auto& v = latest_.vision;
        s.vision.exposure_time_s = v.exposure_time_s;
        s.vision.world_T_object.translation_m = Vec3(v.position_m[0], v.position_m[1], v.position_m[2]);
        s.vision.world_T_object.rotation =
            Eigen::Quaterniond(v.quaternion_wxyz[0], v.quaternion_wxyz[1], v.quaternion_wxyz[2], v.quaternion_wxyz[3])
                .normalized()
                .toRotationMatrix();
        s.vision.visible_share = v.visible_share;
      }
    }
    return DriverResult::Ok;
  }

  DriverResult write(double now_s, const DriverCommand& c) override {
    if (fd_ < 0) return fail("write before configure");
    for (std::size_t j = 0; j < joints_; ++j) {
      const auto i = static_cast<Eigen::Index>(j);
      command_.joints[j] = {static_cast<std::uint8_t>(c.mode[j]), c.position_rad[i], c.velocity_rad_s[i], c.torque_Nm[i]};
    }
    const std::uint8_t flags = hold_ ? udp::kCommandHold : (active_ ? udp::kCommandActive : 0);
    send_command(now_s, flags);
    return socket_error_ ? DriverResult::Error : DriverResult::Ok;
  }

  std::string last_error() const override { return error_; }
  DriverStatistics statistics() const override {
    DriverStatistics s = stats_;
    s.rtt_samples = rtt_.count();
    s.rtt_p50_s = rtt_.quantile(0.5);
    s.rtt_p99_s = rtt_.quantile(0.99);
    s.rtt_max_s = rtt_.max_s();
    s.command_to_read_p50_s = to_loop_.quantile(0.5);
    s.command_to_read_p99_s = to_loop_.quantile(0.99);
    return s;
  }

 private:
  DriverResult fail(std::string message) {
    error_ = std::move(message);
    return DriverResult::Error;
  }
  std::string peer_text() const { return host_ + ":" + std::to_string(port_); }
  static std::int64_t realtime_ns() {
    timespec ts{};
    ::clock_gettime(CLOCK_REALTIME, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
  }
  static std::int64_t arrival_realtime_ns(msghdr& msg) {
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c))
      if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
        timespec ts;
        std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
        return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
      }
    return -1;
  }
  void close_socket() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }

  void send_command(double now_s, std::uint8_t flags) {
    command_.flags = flags;
    command_.sequence = ++sent_sequence_;
    command_.host_time_ns = to_ns(now_s);
    command_.last_state_sequence = have_state_ ? latest_.sequence : 0;
    sent_realtime_ns_[command_.sequence % sent_realtime_ns_.size()] = {command_.sequence, realtime_ns()};
    const std::size_t n = udp::encode(command_, buffer_);
    const ssize_t sent = ::send(fd_, buffer_.data(), n, MSG_DONTWAIT);
    if (sent == static_cast<ssize_t>(n)) {
      ++stats_.commands_sent;
    } else if (sent < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != ECONNREFUSED && errno != ENOBUFS) {
      socket_error_ = true;
      error_ = std::string("send to ") + peer_text() + ": " + std::strerror(errno);
    }
  }

  /// Every datagram that is there; the newest state wins. Returns the states accepted.
  int drain(double now_s) {
    int accepted = 0;
    for (int guard = 0; guard < 256; ++guard) {
      iovec iov{buffer_.data(), buffer_.size()};
      msghdr msg{};
      msg.msg_iov = &iov;
      msg.msg_iovlen = 1;
      msg.msg_control = control_.data();
      msg.msg_controllen = control_.size();
      const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
      if (n < 0) {
        // ECONNREFUSED: an ICMP "port unreachable" from an earlier send (the controller is not
        // up yet, or stopped); the watchdog judges the silence, the link itself is fine.
        if (errno != EAGAIN && errno != EWOULDBLOCK && errno != ECONNREFUSED && errno != EINTR) {
          socket_error_ = true;
          error_ = std::string("recv from ") + peer_text() + ": " + std::strerror(errno);
        }
        break;
      }
      if (udp::decode(std::span<const std::uint8_t>(buffer_.data(), static_cast<std::size_t>(n)), incoming_) != nullptr ||
          incoming_.joint_count != joints_ || incoming_.pad_count > pads_) {
        ++stats_.malformed;
        continue;
      }
      if (have_state_ && incoming_.sequence <= latest_.sequence) {
        ++stats_.states_out_of_order;
        continue;
      }
      if (have_state_ && incoming_.sequence > latest_.sequence + 1)
        stats_.states_lost += static_cast<std::int64_t>(incoming_.sequence - latest_.sequence - 1);
      if (incoming_.echo_command_sequence > echoed_ && incoming_.echo_host_time_ns > 0) {
        echoed_ = incoming_.echo_command_sequence;
        // Send to kernel arrival (both CLOCK_REALTIME) when the kernel stamped it, else to now.
        const auto& sent = sent_realtime_ns_[echoed_ % sent_realtime_ns_.size()];
        const std::int64_t arrival = kernel_stamps_ ? arrival_realtime_ns(msg) : -1;
        if (arrival > 0 && sent.first == echoed_) rtt_.add(static_cast<double>(arrival - sent.second) * 1e-9);
        else rtt_.add(now_s - static_cast<double>(incoming_.echo_host_time_ns) * 1e-9);
        to_loop_.add(now_s - static_cast<double>(incoming_.echo_host_time_ns) * 1e-9);
      }
      latest_ = incoming_;
      latest_received_s_ = now_s;
      have_state_ = true;
      ++stats_.states_received;
      ++accepted;
    }
    return accepted;
  }

  std::string host_ = "127.0.0.1";
  int port_ = 47000, local_port_ = 0;
  double connect_timeout_s_ = 1.0;
  sockaddr_in peer_{};
  std::size_t joints_ = 0, pads_ = 0;
  int fd_ = -1;
  bool active_ = false, hold_ = false, socket_error_ = false, have_state_ = false;
  std::uint64_t sent_sequence_ = 0, delivered_ = 0, echoed_ = 0;
  double latest_received_s_ = -1.0;
  udp::CommandPacket command_;
  udp::StatePacket latest_, incoming_;
  std::array<std::uint8_t, udp::kMaxPacketBytes> buffer_{};
  RttHistogram rtt_, to_loop_;
  bool kernel_stamps_ = false;
  std::array<std::pair<std::uint64_t, std::int64_t>, 64> sent_realtime_ns_{};  ///< sequence, CLOCK_REALTIME at send
  alignas(cmsghdr) std::array<std::uint8_t, 128> control_{};
  DriverStatistics stats_;
  std::string error_;
};

}  // namespace

GRASPD_DRIVER_PLUGIN(UdpDriver)
