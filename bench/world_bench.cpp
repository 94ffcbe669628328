// Benchmark of the ODE world on the default scene: the object resting on the table in the hand's
// reach, the arm and hand held at home by PD torques. Reports Google Benchmark's aggregates over
// repetitions and, from a timer around each World::step, the median and p99 of the step alone.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <vector>

#include "engine/model/model.hpp"
#include "engine/world/world.hpp"

namespace {

using namespace graspd::engine;

struct WorldFixture {
  std::shared_ptr<const Model> model = load_model(default_config_path());
  World world{model, std::max(0, model->object_index(model->default_object)), model->defaults};
  WorldState state;
  Eigen::VectorXd home = home_joint_positions_rad(*model);
  Eigen::VectorXd torque = Eigen::VectorXd::Zero(model->robot.dof_count());
  std::vector<double> kp, kd;

  WorldFixture() {
    resize_world_state(*model, state);
    // Gains that explicit torques at 1 ms keep stable: the wrist and finger joints move small
    // inertias (the scene's servo gains would make them oscillate).
    for (int d = 0; d < model->robot.dof_count(); ++d) {
      const std::string& name = model->robot.joints[model->robot.dof_joints[d]].name;
      const bool finger = model->hand.finger_index_of_dof(d) >= 0;
      const bool wrist = name.rfind("wrist", 0) == 0;
      kp.push_back(finger ? 3.0 : wrist ? 60.0 : 300.0);
      kd.push_back(finger ? 0.002 : wrist ? 0.5 : 8.0);
    }
    world.reset(home, model->world_T_object_start);
    for (int n = 0; n < 1000; ++n) tick();  // settle: the object on the table, the arm sagged onto its servo
  }

  void tick() {
    world.read(state);
    for (int d = 0; d < torque.size(); ++d)
      torque[d] = kp[d] * (home[d] - state.joint_position_rad[d]) - kd[d] * state.joint_velocity_rad_s[d];
    world.set_joint_torques(torque);
    world.step(0.001);
  }
};

WorldFixture& fixture() {
  static WorldFixture f;
  return f;
}

void BM_WorldStep(benchmark::State& state) {
  WorldFixture& f = fixture();
  std::vector<double> step_us;
  step_us.reserve(1 << 19);
  long contacts = 0;
  for (auto _ : state) {
    f.world.read(f.state);
    for (int d = 0; d < f.torque.size(); ++d)
      f.torque[d] = f.kp[d] * (f.home[d] - f.state.joint_position_rad[d]) - f.kd[d] * f.state.joint_velocity_rad_s[d];
    f.world.set_joint_torques(f.torque);
    const auto t0 = std::chrono::steady_clock::now();
    f.world.step(0.001);
    const auto t1 = std::chrono::steady_clock::now();
    if (step_us.size() < step_us.capacity()) step_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    contacts += f.state.contact_count;
  }
  if (!step_us.empty()) {
    std::sort(step_us.begin(), step_us.end());
    state.counters["step_median_us"] = step_us[step_us.size() / 2];
    state.counters["step_p99_us"] = step_us[std::min(step_us.size() - 1, step_us.size() * 99 / 100)];
    state.counters["contacts"] = static_cast<double>(contacts) / static_cast<double>(state.iterations());
  }
  state.counters["bodies"] = f.world.body_count();
  if (!f.world.finite()) state.SkipWithError("the world blew up");
}
BENCHMARK(BM_WorldStep)->Unit(benchmark::kMicrosecond);  // repetitions: scripts/bench.sh

}  // namespace
