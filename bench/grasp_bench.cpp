// Benchmarks of the grasp engine on the default hand: the evaluation functions, the gradient,
// the whole planner step (with gradient), and one headless fig12 tick.
#include <benchmark/benchmark.h>

#include "engine/scenario/scenario.hpp"

namespace {

using namespace graspd::engine;

struct GraspFixture {
  std::shared_ptr<const Model> model = load_model(default_config_path());
  std::unique_ptr<SessionData> session;
  const ObjectModel* object = nullptr;
  GraspFixture() {
    const SessionSetup setup = make_setup(*model, "fig12", model->defaults, model->object_index("sphere"), 1, 1.5);
    session = make_session(*model, setup);
    run_to_end(*model, *session);  // a converged grasp
    object = &model->objects[static_cast<size_t>(setup.object)];
  }
};

GraspFixture& fixture() {
  static GraspFixture f;
  return f;
}

void BM_Evaluate(benchmark::State& state) {
  auto& f = fixture();
  PlannerData& p = f.session->planner;
  for (auto _ : state) {
    Evaluation e = evaluate_configuration(*f.model, f.session->params, f.session->hand, *f.object,
                                          f.session->grasp_target, p.kin, p.contacts, p.eval_ws);
    benchmark::DoNotOptimize(e);
  }
}
BENCHMARK(BM_Evaluate);

void BM_Gradient(benchmark::State& state) {
  auto& f = fixture();
  for (auto _ : state) {
    grasp_gradient(*f.model, f.session->params, f.session->hand, *f.object, f.session->grasp_target, f.session->planner);
    benchmark::DoNotOptimize(f.session->planner.gradient.data());
  }
}
BENCHMARK(BM_Gradient);

void BM_PlannerStepWithGradient(benchmark::State& state) {
  auto& f = fixture();
  HandConfiguration q = f.session->hand;
  for (auto _ : state) {
    plan_step(*f.model, f.session->params, *f.object, f.session->grasp_target, Vec6::Zero(), q, f.session->planner);
    benchmark::DoNotOptimize(q.theta_rad.data());
  }
}
BENCHMARK(BM_PlannerStepWithGradient);

void BM_HeadlessTickFig12(benchmark::State& state) {
  auto& f = fixture();
  for (auto _ : state) {
    step_session(*f.model, *f.session);
  }
}
BENCHMARK(BM_HeadlessTickFig12);

}  // namespace

namespace {

// The full physical loop step of `lift` (every stage: sensors, estimator, plan, IK, servos, ODE).
void BM_PhysicalTickLift(benchmark::State& state) {
  static auto model = load_model(default_config_path());
  const SessionSetup setup = make_setup(*model, "lift", model->defaults, model->object_index("sphere"), 1, 1e6, true);
  auto session = make_session(*model, setup, 4096);
  for (int i = 0; i < 1500; ++i) step_session(*model, *session);  // approached and closing
  for (auto _ : state) step_session(*model, *session);
}
BENCHMARK(BM_PhysicalTickLift);

}  // namespace
