// No heap allocation in the sensor and estimator calls of the 1 kHz loop after warm-up. The
// global operator new is replaced to count; on glibc, malloc/calloc/realloc are interposed as
// well, since Eigen's dynamic matrices allocate with malloc, not operator new.
#include <gtest/gtest.h>

#include "support/allocation_counter.hpp"

#include "engine/sensors/sensors.hpp"
#include "sensors_test_scene.hpp"

namespace graspd::engine {
namespace {

using test::count_allocations;
using test::Counts;

TEST(Allocation, CounterSeesAllocations) {
  const Counts c = count_allocations([] {
    auto* v = new std::vector<int>(100);
    delete v;
    Eigen::VectorXd x(50);
    x.setOnes();
    EXPECT_EQ(x.sum(), 50.0);
  });
  EXPECT_GE(c.news, 2);
#ifdef GRASPD_COUNT_MALLOC
  EXPECT_GE(c.mallocs, 3);  // the two news and Eigen's buffer
#endif
}

TEST(Allocation, NoneInTheSensorAndEstimatorLoopAfterWarmUp) {
  const int m_c = 4;
  auto model = test::sensor_scene(m_c);
  const ObjectModel object = test::make_object("box", Box{Vec3(0.03, 0.03, 0.03)});
  Params params;
  params.vision_latency_ms = 20.0;  // several frames in flight
  KinematicsData links = test::parked_links(*model);
  links.world_T_link[test::kBlockerLink] = Pose::from_translation({0.06, 0.0, 0.5});  // hides a share
  for (int k = 0; k < m_c; ++k)
    links.world_T_link[test::kFirstPadLink + k] = Pose::from_translation({0.03, 0.01 * k - 0.015, 0.0});

  std::mt19937_64 rng(1);
  VisionState vision;
  init_vision(*model, object, params, vision);
  TactileScratch tactile_scratch;
  init_tactile_scratch(*model, tactile_scratch);
  ObjectEstimate estimate;
  Eigen::VectorXd true_q = Eigen::VectorXd::LinSpaced(10, -1.0, 1.0), measured_q(10);
  std::vector<PadContactReading> raw(m_c, PadContactReading{true, 1.0, Vec3(0.03, 0.0, 0.0), Vec3::UnitX()});
  std::vector<TactileReading> tactile(m_c);
  Vec6 twist;
  twist << 0.0, 0.02, 0.0, 0.0, 0.0, 0.3;  // stays partly under the blocker

  int frames = 0, tactile_used = 0;
  const auto tick = [&](int i) {
    const double t = i * params.dt_s;
    sense_encoders(params, rng, true_q, measured_q);
    sense_tactile(params, rng, raw, tactile);
    estimator_predict(params.dt_s, estimate);
    vision_capture(*model, params, rng, t, displace(Pose{}, t * twist), links, vision);
    VisionMeasurement m;
    if (vision_receive(t, vision, m)) frames += estimator_vision_update(params, m, t, estimate);
    tactile_used += estimator_tactile_update(*model, params, object, tactile, links, estimate, tactile_scratch);
  };
  for (int i = 0; i < 100; ++i) tick(i);  // warm-up
  const Counts c = count_allocations([&] {
    for (int i = 100; i < 2100; ++i) tick(i);
  });
  EXPECT_EQ(c.news, 0);
  EXPECT_EQ(c.mallocs, 0);
  EXPECT_GT(frames, 1900);
  EXPECT_GT(tactile_used, 0);
  EXPECT_GT(vision.last_visible_share, 0.0);
  EXPECT_LT(vision.last_visible_share, 1.0);
}

}  // namespace
}  // namespace graspd::engine
