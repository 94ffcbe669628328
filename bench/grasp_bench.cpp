// Benchmarks of the grasp engine on the default hand: the evaluation functions, the gradient,
// the whole planner step (with gradient), and one headless fig12 tick.
#include <benchmark/benchmark.h>

#include "engine/grasp/quality.hpp"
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

// The reference gradient: 2 (m_theta + 6) = 28 evaluations of eps_grasp.
void BM_GradientCentralDifferences(benchmark::State& state) {
  auto& f = fixture();
  for (auto _ : state) {
    grasp_gradient(*f.model, f.session->params, f.session->hand, *f.object, f.session->grasp_target, f.session->planner);
    benchmark::DoNotOptimize(f.session->planner.gradient.data());
  }
}
BENCHMARK(BM_GradientCentralDifferences);

// The planner's gradient: one evaluation with partials, the chain rule, 6 surface queries per pad
// (includes the FK, contacts and evaluation the planner step needs anyway).
void BM_GradientAnalytic(benchmark::State& state) {
  auto& f = fixture();
  for (auto _ : state) {
    grasp_gradient_analytic(*f.model, f.session->params, f.session->hand, *f.object, f.session->grasp_target,
                            f.session->planner);
    benchmark::DoNotOptimize(f.session->planner.gradient.data());
  }
}
BENCHMARK(BM_GradientAnalytic);

/// Arg 0: the central-difference gradient (before); 1: the analytic one (after).
void BM_PlannerStepWithGradient(benchmark::State& state) {
  auto& f = fixture();
  HandConfiguration q = f.session->hand;
  Params p = f.session->params;
  p.analytic_gradient = static_cast<double>(state.range(0));
  for (auto _ : state) {
    plan_step(*f.model, p, *f.object, f.session->grasp_target, Vec6::Zero(), q, f.session->planner);
    benchmark::DoNotOptimize(q.theta_rad.data());
  }
}
BENCHMARK(BM_PlannerStepWithGradient)->Arg(0)->Arg(1);

// The classic measures on the converged grasp (3 pads): qhull's L1 hull with its volume, and the
// L-infinity Minkowski sum. Arg: cone edges.
void BM_GraspQualityHull(benchmark::State& state) {
  auto& f = fixture();
  const FrictionModel friction{0.5, static_cast<int>(state.range(0)), 0.001};
  for (auto _ : state) {
    GraspQuality q = grasp_quality(f.session->planner.contacts, f.session->grasp_target.translation_m, f.object->rho_m, friction);
    benchmark::DoNotOptimize(q);
  }
}
BENCHMARK(BM_GraspQualityHull)->Arg(4)->Arg(8)->Unit(benchmark::kMicrosecond);

// What the summary computes by default (quality.linf 0): the L1 hull, its epsilon and volume.
// Arg: cone edges (8: the old default; 16: the default, docs/grasp-math.md section 6).
void BM_GraspQualityL1(benchmark::State& state) {
  auto& f = fixture();
  const FrictionModel friction{0.5, static_cast<int>(state.range(0)), 0.001, false};
  for (auto _ : state) {
    GraspQuality q = grasp_quality(f.session->planner.contacts, f.session->grasp_target.translation_m, f.object->rho_m, friction);
    benchmark::DoNotOptimize(q);
  }
}
BENCHMARK(BM_GraspQualityL1)->Arg(8)->Arg(16)->Arg(32)->Unit(benchmark::kMicrosecond);

// The net-wrench residual (Wolfe's min-norm point), as every tick computes it.
void BM_NetWrenchResidual(benchmark::State& state) {
  auto& f = fixture();
  for (auto _ : state) {
    double r = net_wrench_residual(f.session->planner.contacts, f.session->grasp_target.translation_m, f.object->rho_m);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_NetWrenchResidual);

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
