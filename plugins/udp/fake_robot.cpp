// graspd-fake-robot: the controller side of the udp driver protocol (api/driver-udp.md) with a
// simple joint dynamics model, for tests and for trying the plugin without a robot.
//
// The robot is the model's (the URDF of --config): every joint an inertia with viscous damping,
// driven by a PD servo on the commanded position and velocity (position mode), a velocity servo
// (velocity mode) or the commanded torque (torque mode), the torque clamped to the URDF effort,
// the velocity to the URDF velocity limit, the position to the URDF limits (a hard stop). No
// gravity: the feed-forward torque of position and velocity commands is ignored. It starts at the
// model's home posture, holds it until commands are active, and holds (position, zero velocity)
// on a hold command. It answers every command at once with its state and, while no command
// arrives, sends its state every period to the last sender. Pads report no contact.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <time.h>
#include <sys/socket.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <random>

#include "engine/model/model.hpp"
#include "plugins/udp/protocol.hpp"

namespace {

using namespace graspd;
using Clock = std::chrono::steady_clock;
volatile std::sig_atomic_t g_stop = 0;

double now_s() { return std::chrono::duration<double>(Clock::now().time_since_epoch()).count(); }

struct Joint {
  double q = 0, v = 0, tau = 0;
  double lower = 0, upper = 0, v_max = 0, effort = 0;
  double inertia = 0, damping = 0, kp = 0, kd = 0;
};

struct Options {
  std::string host = "127.0.0.1";
  int port = 47000;
  std::string config;
  double period_s = 0.001;
  double silent_after_s = -1;   ///< stop answering this long after the first active command
  double duration_s = 0;        ///< exit after this long (0: run until SIGINT/SIGTERM)
  double drop_share = 0;        ///< drop this share of outgoing states (loss)
  double bandwidth_hz = 15;     ///< servo bandwidth of the position loop
  std::uint64_t seed = 1;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"graspd-fake-robot: a simulated robot controller speaking the graspd udp driver protocol"};
  Options o;
  app.add_option("--host", o.host, "address to listen on")->capture_default_str();
  app.add_option("--port", o.port, "UDP port to listen on")->capture_default_str();
  app.add_option("--config", o.config, "scene configuration whose robot to simulate (default: assets/config/default.json)");
  app.add_option("--period", o.period_s, "control period (s)")->capture_default_str();
  app.add_option("--silent-after", o.silent_after_s, "go silent (answer nothing) this many seconds after the first active command")
      ->capture_default_str();
  app.add_option("--duration", o.duration_s, "exit after this many seconds (0: until SIGINT)")->capture_default_str();
  app.add_option("--drop", o.drop_share, "share of state packets to drop, [0, 1)")->capture_default_str();
  app.add_option("--bandwidth", o.bandwidth_hz, "position servo bandwidth (Hz)")->capture_default_str();
  app.add_option("--seed", o.seed, "seed of the packet dropping")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (!(o.period_s >= 1e-4 && o.period_s <= 0.1) || !(o.drop_share >= 0 && o.drop_share < 1) ||
      !(o.bandwidth_hz > 0 && o.bandwidth_hz < 0.25 / o.period_s)) {
    std::fprintf(stderr, "graspd-fake-robot: --period in [1e-4, 0.1] s, --drop in [0, 1), --bandwidth in (0, 1/(4 period))\n");
    return 2;
  }
  std::signal(SIGINT, [](int) { g_stop = 1; });
  std::signal(SIGTERM, [](int) { g_stop = 1; });

  std::shared_ptr<const engine::Model> model;
  try {
    model = engine::load_model(o.config.empty() ? engine::default_config_path() : o.config);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "graspd-fake-robot: %s\n", e.what());
    return 1;
  }
  const int n = model->robot.dof_count(), m = model->pad_count();
  std::vector<Joint> joints(static_cast<std::size_t>(n));
  std::vector<double> home(static_cast<std::size_t>(n), 0.0);
  for (std::size_t i = 0; i < model->hand.arm_dofs.size(); ++i) home[static_cast<std::size_t>(model->hand.arm_dofs[i])] = model->hand.home_arm_rad[i];
  for (std::size_t i = 0; i < model->hand.finger_dofs.size(); ++i)
    home[static_cast<std::size_t>(model->hand.finger_dofs[i])] = model->hand.home_finger_rad[i];
  const double w = 2.0 * M_PI * o.bandwidth_hz;
  for (int dof = 0; dof < n; ++dof) {
    const engine::JointModel& jm = model->robot.joints[static_cast<std::size_t>(model->robot.dof_joints[static_cast<std::size_t>(dof)])];
    Joint& j = joints[static_cast<std::size_t>(dof)];
    j.lower = jm.lower_rad;
    j.upper = jm.upper_rad;
    j.v_max = jm.velocity_limit > 0 ? jm.velocity_limit : 1e9;
    j.effort = jm.effort_limit > 0 ? jm.effort_limit : 1e9;
    j.inertia = model->hand.finger_index_of_dof(dof) >= 0 ? 2e-4 : 0.05;  // kg m^2, a plausible reflected inertia
    j.damping = 0.1 * j.inertia * w;
    j.kp = j.inertia * w * w;  // critically damped second-order loop at the bandwidth
    j.kd = 2.0 * j.inertia * w;
    j.q = j.upper > j.lower ? std::clamp(home[static_cast<std::size_t>(dof)], j.lower, j.upper) : home[static_cast<std::size_t>(dof)];
  }

  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(o.port));
  if (fd < 0 || ::inet_pton(AF_INET, o.host.c_str(), &addr.sin_addr) != 1 ||
      ::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    std::fprintf(stderr, "graspd-fake-robot: cannot listen on %s:%d: %s\n", o.host.c_str(), o.port, std::strerror(errno));
    return 1;
  }
  std::printf("graspd-fake-robot: %d joints, %d pads, listening on %s:%d, period %.3f ms\n", n, m, o.host.c_str(), o.port,
              o.period_s * 1e3);
  std::fflush(stdout);

  udp::CommandPacket cmd;
  udp::StatePacket state;
  state.joint_count = static_cast<std::uint16_t>(n);
  state.pad_count = static_cast<std::uint16_t>(m);
  std::array<std::uint8_t, udp::kMaxPacketBytes> buf{};
  sockaddr_in peer{};
  bool have_peer = false, active = false, hold = false, silent = false;
  std::vector<udp::JointCommand> target(static_cast<std::size_t>(n));
  for (int dof = 0; dof < n; ++dof) target[static_cast<std::size_t>(dof)].position = joints[static_cast<std::size_t>(dof)].q;
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const double start = now_s();
  double first_active = -1, next_tick = start + o.period_s, last_sent = 0;
  std::int64_t commands = 0, bad = 0, sent = 0, dropped = 0;

  auto send_state = [&](double t) {
    if (!have_peer || silent) return;
    state.sequence++;
    state.robot_time_ns = static_cast<std::uint64_t>(std::llround((t - start) * 1e9));
    for (int dof = 0; dof < n; ++dof) {
      const Joint& j = joints[static_cast<std::size_t>(dof)];
      state.joints[static_cast<std::size_t>(dof)] = {j.q, j.v, j.tau};
    }
    last_sent = t;
    if (o.drop_share > 0 && uniform(rng) < o.drop_share) {
      ++dropped;
      return;
    }
    const std::size_t size = udp::encode(state, buf);
    if (::sendto(fd, buf.data(), size, MSG_DONTWAIT, reinterpret_cast<sockaddr*>(&peer), sizeof peer) == static_cast<ssize_t>(size))
      ++sent;
  };

  while (!g_stop) {
    const double t = now_s();
    if (o.duration_s > 0 && t - start > o.duration_s) break;
    if (!silent && o.silent_after_s >= 0 && first_active >= 0 && t - first_active >= o.silent_after_s) {
      silent = true;
      std::printf("graspd-fake-robot: silent from t = %.3f s\n", t - start);
      std::fflush(stdout);
    }
    // Wait for a command until the next control tick.
    pollfd p{fd, POLLIN, 0};
    // Sleep in the kernel until a packet or the tick (ppoll: sub-millisecond, no busy wait).
    const double wait_s = std::max(0.0, next_tick - t);
    timespec timeout{static_cast<time_t>(wait_s), static_cast<long>((wait_s - std::floor(wait_s)) * 1e9)};
    if (::ppoll(&p, 1, &timeout, nullptr) > 0) {
      sockaddr_in from{};
      socklen_t len = sizeof from;
      const ssize_t got = ::recvfrom(fd, buf.data(), buf.size(), MSG_DONTWAIT, reinterpret_cast<sockaddr*>(&from), &len);
      if (got > 0) {
        if (udp::decode(std::span<const std::uint8_t>(buf.data(), static_cast<std::size_t>(got)), cmd) != nullptr ||
            cmd.joint_count != n) {
          ++bad;
        } else {
          ++commands;
          peer = from;
          have_peer = true;
          hold = (cmd.flags & udp::kCommandHold) != 0;
          const bool was_active = active;
          active = (cmd.flags & udp::kCommandActive) != 0 && !hold;
          if (active && first_active < 0) first_active = now_s();
          if (active) {
            for (int dof = 0; dof < n; ++dof) target[static_cast<std::size_t>(dof)] = cmd.joints[static_cast<std::size_t>(dof)];
          } else if (was_active || hold) {
            for (int dof = 0; dof < n; ++dof) target[static_cast<std::size_t>(dof)] = {0, joints[static_cast<std::size_t>(dof)].q, 0, 0};
          }
          state.echo_command_sequence = cmd.sequence;
          state.echo_host_time_ns = cmd.host_time_ns;
          send_state(now_s());
        }
      }
      continue;
    }
    // One control tick of the dynamics (semi-implicit Euler).
    const double dt = o.period_s;
    for (int dof = 0; dof < n; ++dof) {
      Joint& j = joints[static_cast<std::size_t>(dof)];
      const udp::JointCommand& c = target[static_cast<std::size_t>(dof)];
      double tau;
      if (c.mode == 2 && active) tau = c.torque;
      else if (c.mode == 1 && active) tau = j.kd * (c.velocity - j.v);
      else tau = j.kp * (c.position - j.q) + j.kd * ((active ? c.velocity : 0.0) - j.v);
      j.tau = std::clamp(tau, -j.effort, j.effort);
      j.v = std::clamp(j.v + dt * (j.tau - j.damping * j.v) / j.inertia, -j.v_max, j.v_max);
      j.q += dt * j.v;
      if (j.upper > j.lower && (j.q < j.lower || j.q > j.upper)) {
        j.q = std::clamp(j.q, j.lower, j.upper);
        j.v = 0;
      }
    }
    next_tick += dt;
    const double after = now_s();
    if (after > next_tick + 0.1) next_tick = after + dt;  // a long stall: do not try to catch up
    if (after - last_sent >= dt) send_state(after);  // keep the host's state fresh when it sends nothing
  }
  std::printf("graspd-fake-robot: %lld commands, %lld bad packets, %lld states sent, %lld dropped\n",
              static_cast<long long>(commands), static_cast<long long>(bad), static_cast<long long>(sent),
              static_cast<long long>(dropped));
  ::close(fd);
  return 0;
}
