#include "engine/sensors/tactile.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace graspd::engine {
namespace {

TEST(Tactile, TouchingAboveTheThresholdOnly) {
  Params p;
  p.tactile_noise_N = 0.0;
  p.tactile_threshold_N = 0.1;
  std::mt19937_64 rng(3);
  std::vector<PadContactReading> raw(4);
  raw[0] = {true, 0.05, Vec3(0.1, 0.2, 0.3), Vec3::UnitX()};  // in contact, below the threshold
  raw[1] = {true, 0.15, Vec3(0.4, 0.5, 0.6), Vec3::UnitY()};  // above
  raw[2] = {false, 5.0, Vec3::Zero(), Vec3::UnitZ()};         // stale force, no contact
  raw[3] = {true, 0.1, Vec3::Zero(), Vec3::UnitZ()};          // exactly at the threshold: not above
  std::vector<TactileReading> out;
  sense_tactile(p, rng, raw, out);
  ASSERT_EQ(out.size(), 4u);
  EXPECT_FALSE(out[0].touching);
  EXPECT_DOUBLE_EQ(out[0].force_N, 0.05);
  EXPECT_TRUE(out[1].touching);
  EXPECT_DOUBLE_EQ(out[1].force_N, 0.15);
  EXPECT_EQ(out[1].point_world_m, Vec3(0.4, 0.5, 0.6));
  EXPECT_FALSE(out[2].touching);
  EXPECT_DOUBLE_EQ(out[2].force_N, 0.0);
  EXPECT_FALSE(out[3].touching);
}

TEST(Tactile, ForceNoiseHasTheConfiguredStdAndIsClampedAtZero) {
  Params p;  // noise 0.02 N, threshold 0.1 N
  std::mt19937_64 rng(5);
  std::vector<PadContactReading> raw(2);
  raw[0] = {true, 2.0, Vec3::Zero(), Vec3::UnitZ()};
  raw[1] = {false, 0.0, Vec3::Zero(), Vec3::UnitZ()};
  std::vector<TactileReading> out;
  double sum = 0.0, sum2 = 0.0, free_sum = 0.0;
  int touching_free = 0, touching_pressed = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    sense_tactile(p, rng, raw, out);
    const double e = out[0].force_N - 2.0;
    sum += e;
    sum2 += e * e;
    touching_pressed += out[0].touching;
    EXPECT_GE(out[1].force_N, 0.0);
    free_sum += out[1].force_N;
    touching_free += out[1].touching;
  }
  const double mean = sum / n;
  EXPECT_NEAR(mean, 0.0, 0.05 * p.tactile_noise_N);
  EXPECT_NEAR(std::sqrt(sum2 / n - mean * mean), p.tactile_noise_N, 0.03 * p.tactile_noise_N);
  EXPECT_EQ(touching_pressed, n);
  // A free pad reads the positive half of the noise: mean sigma / sqrt(2 pi); a 5 sigma threshold
  // is (practically) never crossed.
  EXPECT_NEAR(free_sum / n, p.tactile_noise_N / std::sqrt(2.0 * M_PI), 0.05 * p.tactile_noise_N);
  EXPECT_EQ(touching_free, 0);
}

}  // namespace
}  // namespace graspd::engine
