// Benchmarks of the server's per-publish work on a physical `lift` session: copying the loop's
// state into a snapshot and building one telemetry frame (server/json_codec, shared by every
// client of a session).
#include <benchmark/benchmark.h>

#include "engine/loop/snapshot.hpp"
#include "engine/scenario/scenario.hpp"
#include "server/json_codec.hpp"

namespace {

using namespace graspd::engine;

struct TelemetryFixture {
  std::shared_ptr<const Model> model = load_model(default_config_path());
  std::unique_ptr<SessionData> session;
  Snapshot snapshot = make_snapshot(*model);
  TelemetryFixture() {
    const SessionSetup setup = make_setup(*model, "lift", model->defaults, model->object_index("sphere"), 1, 6.0, true);
    session = make_session(*model, setup, 4096);
    for (int i = 0; i < 2000; ++i) step_session(*model, *session);  // touching: every field is live
    fill_snapshot(*model, *session, snapshot);
  }
};

TelemetryFixture& fixture() {
  static TelemetryFixture f;
  return f;
}

void BM_FillSnapshotLift(benchmark::State& state) {
  auto& f = fixture();
  for (auto _ : state) {
    fill_snapshot(*f.model, *f.session, f.snapshot);
    benchmark::DoNotOptimize(f.snapshot.t_s);
  }
}
BENCHMARK(BM_FillSnapshotLift);

void BM_TelemetryFrameLift(benchmark::State& state) {
  auto& f = fixture();
  std::uint64_t seq = 0;
  std::size_t bytes = 0;
  for (auto _ : state) {
    const std::string frame = graspd::server::telemetry_frame(*f.model, f.snapshot, ++seq);
    bytes = frame.size();
    benchmark::DoNotOptimize(frame.data());
  }
  state.counters["frame_bytes"] = static_cast<double>(bytes);
}
BENCHMARK(BM_TelemetryFrameLift);

}  // namespace
