#include "engine/safety/safety.hpp"

#include <gtest/gtest.h>

#include "support/allocation_counter.hpp"
#include "support/test_support.hpp"

namespace graspd::engine {
namespace {

/// A scripted robot for the safety layer: the joints follow position commands exactly one tick
/// later; it can go silent (no new state) or fail reads and writes.
class ScriptedRobot final : public Driver {
 public:
  bool silent = false, fail_read = false, fail_write = false;
  int writes = 0, errors = 0, activations = 0, deactivations = 0;
  DriverCommand last;
  Eigen::VectorXd q;

  DriverResult init(const DriverInfo& info, const std::string&) override {
    resize_driver_command(info, last);
    q.setZero(static_cast<Eigen::Index>(info.joint_names.size()));
    return DriverResult::Ok;
  }
  DriverResult configure() override { return DriverResult::Ok; }
  DriverResult activate() override {
    ++activations;
    return DriverResult::Ok;
  }
  DriverResult deactivate() override {
    ++deactivations;
    return DriverResult::Ok;
  }
  DriverResult cleanup() override { return DriverResult::Ok; }
  DriverResult on_error() override {
    ++errors;
    return DriverResult::Ok;
  }
  DriverResult read(double now_s, DriverState& s) override {
    if (fail_read) return DriverResult::Error;
    if (silent) return DriverResult::Ok;
    s.joint_position_rad = q;
    s.sequence = ++seq_;
    s.stamp_s = s.received_s = now_s;
    return DriverResult::Ok;
  }
  DriverResult write(double, const DriverCommand& c) override {
    if (fail_write) return DriverResult::Error;
    ++writes;
    last.position_rad = c.position_rad;
    last.velocity_rad_s = c.velocity_rad_s;
    last.torque_Nm = c.torque_Nm;
    last.mode = c.mode;
    q = c.position_rad;
    return DriverResult::Ok;
  }
  std::string last_error() const override { return "scripted failure"; }

 private:
  std::uint64_t seq_ = 0;
};

struct Fixture : ::testing::Test {
  std::shared_ptr<const Model> model = load_model(test::default_config());
  DriverInfo info;
  ScriptedRobot robot;
  DriverState state;
  DriverCommand desired;
  SafetyData s;
  double t = 0.0;
  int n = 0;

  void SetUp() override { start({}); }
  void start(const SafetyConfig& config) {
    for (int dof = 0; dof < model->robot.dof_count(); ++dof) info.joint_names.push_back("j" + std::to_string(dof));
    n = model->robot.dof_count();
    robot.init(info, "{}");
    // Start every joint inside its limits.
    for (int dof = 0; dof < n; ++dof) {
      const JointModel& j = model->robot.joints[static_cast<std::size_t>(model->robot.dof_joints[static_cast<std::size_t>(dof)])];
      robot.q[dof] = 0.5 * (j.lower_rad + j.upper_rad);
    }
    resize_driver_state(info, state);
    resize_driver_command(info, desired);
    init_safety(*model, info, config, 0.001, s);
  }
  const JointLimit& limit(int dof) const { return s.limits[static_cast<std::size_t>(dof)]; }
  /// One loop tick: read, then write `desired`.
  void tick(std::int64_t missed = 0) {
    safety_read(robot, t, t, missed, state, s);
    safety_write(robot, t, t, desired, state, s);
    t += 0.001;
  }
  void configure_and_activate() {
    ASSERT_TRUE(safety_configure(robot, t, s));
    EXPECT_EQ(s.state, SafetyState::Inactive);
    s.activation_requested = true;
    desired.position_rad = robot.q;
    tick();
    ASSERT_EQ(s.state, SafetyState::Active);
  }
  int notices(SafetyNotice::Type type) const {
    int c = 0;
    for (std::size_t i = 0; i < s.notice_count; ++i) c += s.notices[i].type == type ? 1 : 0;
    return c;
  }
};

TEST_F(Fixture, LimitsComeFromTheUrdf) {
  // The first arm joint: <limit lower="-2.9" upper="2.9" effort="60" velocity="2"/>.
  const JointLimit& l = limit(model->hand.arm_dofs[0]);
  EXPECT_DOUBLE_EQ(l.lower, -2.9);
  EXPECT_DOUBLE_EQ(l.upper, 2.9);
  EXPECT_DOUBLE_EQ(l.velocity, 2.0);
  EXPECT_DOUBLE_EQ(l.effort, 60.0);
  EXPECT_DOUBLE_EQ(l.acceleration, 0.0);  // off by default
}

TEST_F(Fixture, TheFirstCommandIsTheMeasuredState) {
  ASSERT_TRUE(safety_configure(robot, t, s));
  s.activation_requested = true;
  desired.position_rad = robot.q.array() + 0.3;  // the planner wants to be elsewhere
  const Eigen::VectorXd measured = robot.q;
  tick();
  ASSERT_EQ(s.state, SafetyState::Active);
  EXPECT_EQ(robot.activations, 1);
  EXPECT_EQ(robot.last.position_rad, measured);
  EXPECT_EQ(robot.last.velocity_rad_s.cwiseAbs().maxCoeff(), 0.0);
}

TEST_F(Fixture, AnOutOfRangeCommandIsClampedAndReported) {
  configure_and_activate();
  const int dof = model->hand.arm_dofs[1];
  const JointLimit& l = limit(dof);
  desired.position_rad = robot.q;
  desired.position_rad[dof] = l.upper + 5.0;  // far beyond the limit
  desired.torque_Nm[dof] = 10 * l.effort;
  desired.velocity_rad_s[dof] = 100.0;
  for (int i = 0; i < 3000; ++i) tick();
  EXPECT_DOUBLE_EQ(robot.last.position_rad[dof], l.upper);
  EXPECT_DOUBLE_EQ(robot.last.torque_Nm[dof], l.effort);
  EXPECT_DOUBLE_EQ(robot.last.velocity_rad_s[dof], l.velocity);
  EXPECT_GT(s.limit_hits[static_cast<std::size_t>(LimitKind::Position)], 0);
  EXPECT_GT(s.limit_hits[static_cast<std::size_t>(LimitKind::Velocity)], 0);
  EXPECT_GT(s.limit_hits[static_cast<std::size_t>(LimitKind::Torque)], 0);
  // One notice per limit when it starts binding, not one per tick.
  int position_notices = 0;
  for (std::size_t i = 0; i < s.notice_count; ++i)
    if (s.notices[i].type == SafetyNotice::Type::LimitHit && s.notices[i].kind == LimitKind::Position) {
      ++position_notices;
      EXPECT_EQ(s.notices[i].dof, dof);
      EXPECT_DOUBLE_EQ(s.notices[i].limit, l.upper);
    }
  EXPECT_EQ(position_notices, 1);
  EXPECT_EQ(s.state, SafetyState::Active);
}

TEST_F(Fixture, AStepIsRateLimitedToTheVelocityLimit) {
  configure_and_activate();
  const int dof = model->hand.arm_dofs[0];
  const double q0 = robot.q[dof];
  desired.position_rad = robot.q;
  desired.position_rad[dof] = q0 + 1.0;  // a 1 rad jump at 2 rad/s: 500 ticks
  tick();
  EXPECT_NEAR(robot.last.position_rad[dof] - q0, 2.0 * 0.001, 1e-12);
  for (int i = 0; i < 498; ++i) tick();
  EXPECT_NEAR(robot.last.position_rad[dof], q0 + 0.998, 1e-9);
  for (int i = 0; i < 5; ++i) tick();
  EXPECT_DOUBLE_EQ(robot.last.position_rad[dof], q0 + 1.0);
}

TEST_F(Fixture, AccelerationLimitRampsTheVelocity) {
  SafetyConfig c;
  c.acceleration_limit_scale = 10.0;  // 2 rad/s -> 20 rad/s^2
  info.joint_names.clear();
  start(c);
  configure_and_activate();
  const int dof = model->hand.arm_dofs[0];
  const double q0 = robot.q[dof];
  desired.position_rad = robot.q;
  desired.position_rad[dof] = q0 + 1.0;
  tick();
  EXPECT_NEAR(robot.last.position_rad[dof] - q0, 20.0 * 0.001 * 0.001, 1e-12);  // v = a dt after one tick
  tick();
  EXPECT_NEAR(robot.last.position_rad[dof] - q0, 3 * 20.0 * 1e-6, 1e-12);
  EXPECT_GT(s.limit_hits[static_cast<std::size_t>(LimitKind::Acceleration)], 0);
}

TEST_F(Fixture, LowPassSmoothsAStep) {
  SafetyConfig c;
  c.lowpass_cutoff_hz = 10.0;
  info.joint_names.clear();
  start(c);
  configure_and_activate();
  const int dof = model->hand.finger_dofs[0];
  const double q0 = robot.q[dof];
  desired.position_rad = robot.q;
  desired.position_rad[dof] = q0 + 0.01;
  tick();
  const double alpha = 1.0 - std::exp(-2.0 * std::numbers::pi * 10.0 * 0.001);
  EXPECT_NEAR(robot.last.position_rad[dof] - q0, alpha * 0.01, 1e-12);
  for (int i = 0; i < 500; ++i) tick();
  EXPECT_NEAR(robot.last.position_rad[dof], q0 + 0.01, 1e-6);
}

TEST_F(Fixture, TheWatchdogTripsAfterTheConfiguredSilentCyclesAndHolds) {
  configure_and_activate();
  const int dof = model->hand.arm_dofs[0];
  desired.position_rad = robot.q;
  desired.position_rad[dof] += 0.5;  // moving when the robot goes silent
  for (int i = 0; i < 50; ++i) tick();
  robot.silent = true;
  const Eigen::VectorXd at_silence = state.joint_position_rad;
  int cycles = 0;
  while (s.state == SafetyState::Active && cycles < 100) {
    tick();
    ++cycles;
  }
  EXPECT_EQ(cycles, 20);  // the default watchdog_cycles
  EXPECT_EQ(s.state, SafetyState::Fault);
  EXPECT_EQ(s.fault, SafetyFault::MissedCycles);
  EXPECT_EQ(notices(SafetyNotice::Type::WatchdogTrip), 1);
  EXPECT_EQ(robot.errors, 1);  // on_error, the error path
  // The commanded motion stops: hold the last measured position, zero velocity, from now on.
  const int writes = robot.writes;
  for (int i = 0; i < 10; ++i) tick();
  EXPECT_EQ(robot.writes, writes + 10);
  EXPECT_EQ(robot.last.position_rad, at_silence);
  EXPECT_EQ(robot.last.velocity_rad_s.cwiseAbs().maxCoeff(), 0.0);
}

TEST_F(Fixture, WatchdogCyclesAndMissedDeadlinesAreConfigurable) {
  SafetyConfig c = safety_config_from_json(R"({"safety": {"watchdog_cycles": 5}})");
  EXPECT_EQ(c.watchdog_cycles, 5);
  info.joint_names.clear();
  start(c);
  configure_and_activate();
  for (int i = 0; i < 4; ++i) tick(/*missed=*/i + 1);
  EXPECT_EQ(s.state, SafetyState::Active);
  tick(5);
  EXPECT_EQ(s.state, SafetyState::Fault);
  EXPECT_EQ(s.fault, SafetyFault::MissedCycles);
}

TEST_F(Fixture, AStaleStateTripsAtOnce) {
  configure_and_activate();
  robot.silent = true;
  tick();
  EXPECT_EQ(s.state, SafetyState::Active);
  t += 0.06;  // the loop stalled: the last state is now older than 50 ms
  tick();
  EXPECT_EQ(s.state, SafetyState::Fault);
  EXPECT_EQ(s.fault, SafetyFault::StaleState);
}

TEST_F(Fixture, ReadAndWriteErrorsAndNonFiniteCommandsFault) {
  configure_and_activate();
  robot.fail_read = true;
  tick();
  EXPECT_EQ(s.fault, SafetyFault::ReadError);
  EXPECT_EQ(s.last_error, "scripted failure");
  robot.fail_read = false;
  ASSERT_TRUE(safety_recover(robot, t, s));
  tick();
  ASSERT_EQ(s.state, SafetyState::Active);
  desired.position_rad[0] = std::numeric_limits<double>::quiet_NaN();
  tick();
  EXPECT_EQ(s.fault, SafetyFault::NonFinite);
  EXPECT_TRUE(robot.last.position_rad.allFinite());
}

TEST_F(Fixture, EStopAndRecovery) {
  configure_and_activate();
  EXPECT_FALSE(safety_recover(robot, t, s));  // nothing to recover from
  safety_estop(robot, t, state, s);
  EXPECT_EQ(s.state, SafetyState::Fault);
  EXPECT_EQ(s.fault, SafetyFault::EStop);
  EXPECT_EQ(notices(SafetyNotice::Type::EStop), 1);
  const Eigen::VectorXd held = robot.q;
  desired.position_rad = held.array() + 0.2;
  for (int i = 0; i < 10; ++i) tick();
  EXPECT_EQ(robot.last.position_rad, held);  // e-stopped: the planner's command is not passed on
  ASSERT_TRUE(safety_recover(robot, t, s));
  EXPECT_EQ(s.state, SafetyState::Inactive);
  EXPECT_EQ(robot.deactivations, 1);
  tick();
  EXPECT_EQ(s.state, SafetyState::Active);
  EXPECT_EQ(robot.activations, 2);
  EXPECT_EQ(robot.last.position_rad, held);  // again: the first command is the measured state
  tick();
  EXPECT_GT(robot.last.position_rad[0], held[0]);  // then the planner's, rate limited
  // UNCONFIGURED -> INACTIVE -> ACTIVE -> FAULT -> INACTIVE -> ACTIVE
  std::vector<SafetyState> states;
  for (std::size_t i = 0; i < s.notice_count; ++i)
    if (s.notices[i].type == SafetyNotice::Type::StateChanged) states.push_back(s.notices[i].state);
  EXPECT_EQ(states, (std::vector<SafetyState>{SafetyState::Inactive, SafetyState::Active, SafetyState::Fault,
                                               SafetyState::Inactive, SafetyState::Active}));
}

TEST_F(Fixture, RecoveryWaitsForAFreshState) {
  configure_and_activate();
  robot.silent = true;
  for (int i = 0; i < 25; ++i) tick();
  ASSERT_EQ(s.state, SafetyState::Fault);
  ASSERT_TRUE(safety_recover(robot, t, s));
  for (int i = 0; i < 5; ++i) tick();
  EXPECT_EQ(s.state, SafetyState::Inactive);  // still silent: no activation
  robot.silent = false;
  tick();
  EXPECT_EQ(s.state, SafetyState::Active);
}

TEST_F(Fixture, LimitHitsAreOneNoticePerSecondWithACount) {
  configure_and_activate();
  const int dof = model->hand.arm_dofs[0];
  const double q0 = robot.q[dof];
  // Every other tick the command jumps 0.1 rad (the velocity limit binds) and comes back.
  std::int64_t starts = 0, counted = 0;
  int notices_of_dof = 0, first_notices = 0;
  for (int i = 0; i < 3000; ++i) {
    desired.position_rad = robot.q;
    desired.position_rad[dof] = q0 + (i % 2 == 0 ? 0.1 : 0.0);
    const std::uint8_t before = s.binding[static_cast<std::size_t>(dof)];
    tick();
    const auto bit = static_cast<std::uint8_t>(1u << static_cast<unsigned>(LimitKind::Velocity));
    if ((s.binding[static_cast<std::size_t>(dof)] & bit) && !(before & bit)) ++starts;
    drain_safety_notices(s, [&](const SafetyNotice& n) {
      if (n.type != SafetyNotice::Type::LimitHit || n.dof != dof || n.kind != LimitKind::Velocity) return;
      ++notices_of_dof;
      counted += n.count;
      first_notices += n.count == 1 ? 1 : 0;
      EXPECT_DOUBLE_EQ(n.limit, limit(dof).velocity);
    });
  }
  flush_limit_reports(t + 1.0, s);
  drain_safety_notices(s, [&](const SafetyNotice& n) {
    if (n.type == SafetyNotice::Type::LimitHit && n.dof == dof && n.kind == LimitKind::Velocity) {
      ++notices_of_dof;
      counted += n.count;
    }
  });
  EXPECT_GT(starts, 1000);  // it binds about every other tick
  EXPECT_EQ(counted, starts);  // every binding start is counted once
  EXPECT_LE(notices_of_dof, 2 * 4);  // 3 s: a first notice and a count per second (and the flush)
  EXPECT_GE(notices_of_dof, 3);
  EXPECT_GE(first_notices, 3);
}

TEST_F(Fixture, RecoverGoesBackToTheCommandWithBoundedVelocity) {
  configure_and_activate();
  safety_estop(robot, t, state, s);
  const Eigen::VectorXd held = robot.q;
  // The planner's command moved on during the fault: 0.5 rad on every joint.
  desired.position_rad = held.array() + 0.5;
  for (int dof = 0; dof < n; ++dof) desired.position_rad[dof] = std::min(desired.position_rad[dof], limit(dof).upper);
  for (int i = 0; i < 10; ++i) tick();
  ASSERT_TRUE(safety_recover(robot, t, s));
  s.notice_count = 0;
  Eigen::VectorXd previous = robot.q;
  double worst_share = 0.0;  // of the velocity limit, over every joint and tick
  int ticks_to_command = -1;
  for (int i = 0; i < 20000 && ticks_to_command < 0; ++i) {
    tick();
    for (int dof = 0; dof < n; ++dof) {
      const double v = std::abs(robot.q[dof] - previous[dof]) / 0.001;
      if (limit(dof).velocity > 0) worst_share = std::max(worst_share, v / limit(dof).velocity);
    }
    previous = robot.q;
    if (s.state == SafetyState::Active && !s.recovering) ticks_to_command = i;
  }
  EXPECT_LE(worst_share, s.config.recover_velocity_scale * (1.0 + 1e-9));
  EXPECT_GT(worst_share, 0.5 * s.config.recover_velocity_scale);
  ASSERT_GT(ticks_to_command, 0);
  // 0.5 rad at a quarter of 2 rad/s takes about a second.
  EXPECT_GT(ticks_to_command, 900);
  EXPECT_LT(ticks_to_command, 1300);
  EXPECT_LT((robot.q - desired.position_rad).cwiseAbs().maxCoeff(), 0.021);
  EXPECT_EQ(notices(SafetyNotice::Type::LimitHit), 0);  // the bound is intended: no limit hits
  // Then the full limits again: a step moves at the joint's own limit.
  const int dof = model->hand.arm_dofs[0];
  for (int i = 0; i < 100; ++i) tick();
  const double q0 = robot.q[dof];
  desired.position_rad[dof] = q0 - 0.3;
  tick();
  EXPECT_NEAR(robot.q[dof] - q0, -limit(dof).velocity * 0.001, 1e-12);
}

TEST_F(Fixture, TicksAllocateNothing) {
  configure_and_activate();
  desired.position_rad = robot.q.array() + 10.0;  // binding limits all the time
  for (int i = 0; i < 10; ++i) tick();
  const auto counts = test::count_allocations([&] {
    for (int i = 0; i < 1000; ++i) tick();
    safety_estop(robot, t, state, s);
    for (int i = 0; i < 10; ++i) tick();
  });
  EXPECT_EQ(counts.news, 0);
  EXPECT_EQ(counts.mallocs, 0);
}

TEST(SafetyConfig, ParsesAndRejectsWithClearMessages) {
  const SafetyConfig c = safety_config_from_json(
      R"({"port": 1, "safety": {"watchdog_cycles": 7, "max_state_age_s": 0.02, "velocity_scale": 0.5,
           "acceleration_limit_scale": 20, "torque_scale": 0.8, "position_margin_rad": 0.05,
           "lowpass_cutoff_hz": 40, "mode": "velocity", "count_missed_deadlines": false,
           "limit_report_period_s": 2, "recover_velocity_scale": 0.1}})");
  EXPECT_DOUBLE_EQ(c.limit_report_period_s, 2.0);
  EXPECT_DOUBLE_EQ(c.recover_velocity_scale, 0.1);
  EXPECT_EQ(c.watchdog_cycles, 7);
  EXPECT_DOUBLE_EQ(c.max_state_age_s, 0.02);
  EXPECT_EQ(c.mode, CommandMode::Velocity);
  EXPECT_FALSE(c.count_missed_deadlines);
  auto error = [](const std::string& text) {
    try {
      safety_config_from_json(text);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error(R"({"safety": {"watchdog_cycles": 0}})").find("safety.watchdog_cycles"), std::string::npos);
  EXPECT_NE(error(R"({"safety": {"velocity_scale": 2}})").find("out of range"), std::string::npos);
  EXPECT_NE(error(R"({"safety": {"bogus": 1}})").find("unknown key 'bogus'"), std::string::npos);
  EXPECT_NE(error(R"({"safety": {"mode": "fast"}})").find("safety.mode"), std::string::npos);
  EXPECT_NE(error("[1]").find("not a JSON object"), std::string::npos);
}

}  // namespace
}  // namespace graspd::engine
