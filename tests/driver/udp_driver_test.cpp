// Process-level tests of the udp driver plugin: a real graspd-fake-robot process on loopback, the
// real plugin loaded from the build's plugin folder, a physical session on the paced 1 kHz runner.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <chrono>
#include <thread>

#include "engine/driver/plugin.hpp"
#include "engine/driver/simulation.hpp"
#include "engine/loop/runner.hpp"
#include "engine/scenario/scenario.hpp"

extern char** environ;

namespace graspd::engine {
namespace {

using namespace std::chrono_literals;

/// graspd-fake-robot on `port`, killed at the end.
class FakeRobot {
 public:
  explicit FakeRobot(int port, std::vector<std::string> extra = {}) {
    std::vector<std::string> args = {GRASPD_FAKE_ROBOT, "--port", std::to_string(port), "--config",
                                     std::string(GRASPD_SOURCE_DIR) + "/assets/config/default.json"};
    args.insert(args.end(), extra.begin(), extra.end());
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    if (posix_spawn(&pid_, GRASPD_FAKE_ROBOT, nullptr, nullptr, argv.data(), environ) != 0) pid_ = -1;
    std::this_thread::sleep_for(300ms);  // it loads the model, then listens
  }
  ~FakeRobot() {
    if (pid_ > 0) {
      ::kill(pid_, SIGCONT);
      ::kill(pid_, SIGTERM);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  void pause() { ::kill(pid_, SIGSTOP); }   // goes silent: no state, no answer
  void resume() { ::kill(pid_, SIGCONT); }
  bool started() const { return pid_ > 0; }

 private:
  pid_t pid_ = -1;
};

int free_udp_port() {
  static int next = 47100 + static_cast<int>(::getpid() % 500) * 2;
  return next++;
}

struct UdpSession {
  std::shared_ptr<const Model> model = load_model(std::string(GRASPD_SOURCE_DIR) + "/assets/config/default.json");
  std::unique_ptr<SessionRunner> runner;

  void start(int port, const std::string& safety_json = "{}") {
    DriverSpec spec;
    spec.name_or_path = "udp";
    spec.plugin_dirs = {GRASPD_PLUGIN_DIR};
    spec.config_json = R"({"port": )" + std::to_string(port) + R"(, "safety": )" + safety_json + "}";
    const SafetyConfig safety = safety_config_from_json(spec.config_json);
    Params params = model->defaults;
    const SessionSetup setup = make_setup(*model, "fig12", params, model->object_index(model->default_object), 1, 60.0, true);
    auto driver = load_driver_shared(spec, driver_info_for(*model, params.dt_s));
    auto data = make_session(*model, setup, 0, std::move(driver), safety);
    ASSERT_TRUE(data->hardware());
    runner = std::make_unique<SessionRunner>(model, std::move(data));
    runner->start();
  }
  /// Runs the loop for `d` (wall time), then stops it and returns the data.
  SessionData& run_for(std::chrono::milliseconds d) {
    std::this_thread::sleep_for(d);
    runner->stop();
    return runner->data_for_tests();
  }
  std::vector<Event> events() {
    std::vector<Event> out;
    Event e;
    while (runner->events().try_pop(e)) out.push_back(e);
    return out;
  }
};

TEST(UdpDriver, RunsTheGraspLoopAt1kHzAgainstTheFakeRobot) {
  const int port = free_udp_port();
  FakeRobot robot(port);
  ASSERT_TRUE(robot.started());
  UdpSession s;
  // The machine running the tests is shared: a stalled loop would (rightly) trip the watchdog,
  // which the other tests check; here the loop's pacing and the link are under test.
  s.start(port, R"({"count_missed_deadlines": false, "max_state_age_s": 2.0, "watchdog_cycles": 2000})");
  const auto t0 = std::chrono::steady_clock::now();
  SessionData& d = s.run_for(3000ms);
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const LoopTiming timing = s.runner->timing();
  const DriverStatistics st = d.hardware_driver->statistics();
  std::printf("udp loop: %lld ticks in %.2f s, %lld missed; %lld commands, %lld states, %lld lost; rtt p50 %.1f us p99 %.1f us\n",
              static_cast<long long>(d.tick), wall_s, static_cast<long long>(timing.missed_ticks),
              static_cast<long long>(st.commands_sent), static_cast<long long>(st.states_received),
              static_cast<long long>(st.states_lost), st.rtt_p50_s * 1e6, st.rtt_p99_s * 1e6);
  EXPECT_EQ(d.safety.state, SafetyState::Active) << safety_fault_name(d.safety.fault);
  EXPECT_EQ(d.safety.trips, 0);
  // Paced at 1 kHz: one session step per period of wall time (missed periods are still stepped late).
  EXPECT_GT(static_cast<double>(d.tick), 0.7 * wall_s * 1000.0);  // late ticks run late, lost ones are given up
  EXPECT_LT(static_cast<double>(d.tick), 1.02 * wall_s * 1000.0);
  // Every tick a command went out and a fresh state came back.
  EXPECT_GE(st.commands_sent, d.tick);
  EXPECT_GT(static_cast<double>(st.states_received), 0.9 * static_cast<double>(d.tick));
  EXPECT_EQ(st.malformed, 0);
  EXPECT_GT(st.rtt_samples, d.tick / 2);
  EXPECT_GT(st.rtt_p50_s, 0.0);
  // The fingers follow the planner: the measured finger joints moved from the fake robot's home.
  double moved = 0;
  for (std::size_t i = 0; i < s.model->hand.finger_dofs.size(); ++i)
    moved = std::max(moved, std::abs(d.joint_position_measured_rad[s.model->hand.finger_dofs[i]] - s.model->hand.home_finger_rad[i]));
  EXPECT_GT(moved, 0.01);
}

TEST(UdpDriver, TheWatchdogTripsWhenTheRobotGoesSilentTheMotionStopsAndRecoveryWorks) {
  const int port = free_udp_port();
  FakeRobot robot(port);
  ASSERT_TRUE(robot.started());
  UdpSession s;
  s.start(port, R"({"watchdog_cycles": 20, "max_state_age_s": 0.5, "count_missed_deadlines": false})");
  std::this_thread::sleep_for(1000ms);
  robot.pause();
  std::this_thread::sleep_for(500ms);
  s.runner->stop();
  SessionData& d = s.runner->data_for_tests();
  ASSERT_EQ(d.safety.state, SafetyState::Fault);
  EXPECT_EQ(d.safety.fault, SafetyFault::MissedCycles);
  std::vector<Event> events = s.events();
  const Event* trip = nullptr;
  for (const Event& e : events)
    if (e.type == EventType::WatchdogTrip) trip = &e;
  ASSERT_NE(trip, nullptr);
  EXPECT_EQ(trip->values[1], 20.0);  // tripped after exactly the configured cycles without a fresh state
  EXPECT_LT(trip->values[2], 0.03);  // the last state was about 20 ms old then
  // The commanded motion stops: hold the last measured position, zero velocity, every tick.
  const Eigen::VectorXd hold = d.safety.hold.position_rad;
  EXPECT_EQ(d.safety.hold.velocity_rad_s.cwiseAbs().maxCoeff(), 0.0);
  s.runner->run_ticks(50);
  EXPECT_EQ(d.safety.hold.position_rad, hold);
  EXPECT_EQ(d.safety.state, SafetyState::Fault);

  // The robot comes back; recover: INACTIVE, then ACTIVE at its first fresh state.
  robot.resume();
  ASSERT_TRUE(s.runner->post(cmd::Recover{}));
  s.runner->start();
  std::this_thread::sleep_for(300ms);
  s.runner->stop();
  EXPECT_EQ(d.safety.state, SafetyState::Active);
  std::vector<double> states;
  for (const Event& e : s.events())
    if (e.type == EventType::SafetyState) states.push_back(e.values[0]);
  EXPECT_EQ(states, (std::vector<double>{static_cast<double>(SafetyState::Inactive), static_cast<double>(SafetyState::Active)}));
}

TEST(UdpDriver, AStaleStateTripsTheWatchdogAndTheLoopKeepsASlowRobotsVelocityLimits) {
  const int port = free_udp_port();
  FakeRobot robot(port);
  ASSERT_TRUE(robot.started());
  UdpSession s;
  // A slow robot (10% of the URDF velocities): the plan's steps would pass its velocity limits
  // (they did, before the control stage scaled them); the loop keeps within them itself.
  s.start(port, R"({"velocity_scale": 0.1, "watchdog_cycles": 10000, "max_state_age_s": 0.05, "count_missed_deadlines": false})");
  std::this_thread::sleep_for(800ms);
  robot.pause();
  std::this_thread::sleep_for(300ms);
  s.runner->stop();
  SessionData& d = s.runner->data_for_tests();
  EXPECT_EQ(d.safety.state, SafetyState::Fault);
  EXPECT_EQ(d.safety.fault, SafetyFault::StaleState);
  EXPECT_EQ(d.safety.limit_hits[static_cast<std::size_t>(LimitKind::Velocity)], 0);
  bool limit_event = false;
  for (const Event& e : s.events()) limit_event = limit_event || e.type == EventType::LimitHit;
  EXPECT_FALSE(limit_event);
}

TEST(UdpDriver, NoControllerIsAClearConfigureError) {
  UdpSession s;
  DriverSpec spec;
  spec.name_or_path = "udp";
  spec.plugin_dirs = {GRASPD_PLUGIN_DIR};
  spec.config_json = R"({"port": 9, "connect_timeout_s": 0.2})";
  Params params = s.model->defaults;
  const SessionSetup setup = make_setup(*s.model, "fig12", params, 0, 1, 1.0, true);
  auto driver = load_driver_shared(spec, driver_info_for(*s.model, params.dt_s));
  try {
    make_session(*s.model, setup, 0, std::move(driver), SafetyConfig{});
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no answer from the controller at 127.0.0.1:9"), std::string::npos) << e.what();
  }
  spec.config_json = R"({"port": 70000})";
  try {
    load_driver_shared(spec, driver_info_for(*s.model, params.dt_s));
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("init failed: 'port' must be an integer port"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace graspd::engine
