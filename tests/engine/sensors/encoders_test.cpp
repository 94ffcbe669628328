#include "engine/sensors/encoders.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace graspd::engine {
namespace {

struct Stats {
  double mean = 0.0;
  double std = 0.0;
  double max_abs = 0.0;
};

Stats error_stats(const Params& params, std::uint64_t seed, int samples) {
  std::mt19937_64 rng(seed);
  Eigen::VectorXd q(7), measured;
  for (int i = 0; i < 7; ++i) q[i] = -1.2 + 0.37 * i + 1e-5 * i * i;
  double sum = 0.0, sum2 = 0.0, max_abs = 0.0;
  long n = 0;
  for (int s = 0; s < samples; ++s) {
    sense_encoders(params, rng, q, measured);
    for (int i = 0; i < 7; ++i) {
      const double e = measured[i] - q[i];
      sum += e;
      sum2 += e * e;
      max_abs = std::max(max_abs, std::abs(e));
      ++n;
    }
  }
  const double mean = sum / n;
  return {mean, std::sqrt(sum2 / n - mean * mean), max_abs};
}

TEST(Encoders, NoiseHasTheConfiguredStandardDeviation) {
  Params p;
  p.encoder_noise_rad = 5e-4;
  p.encoder_resolution_rad = 0.0;  // no quantisation
  const Stats s = error_stats(p, 7, 20000);
  EXPECT_NEAR(s.mean, 0.0, 0.05 * p.encoder_noise_rad);
  EXPECT_NEAR(s.std, p.encoder_noise_rad, 0.03 * p.encoder_noise_rad);
}

TEST(Encoders, QuantisesToTheResolution) {
  Params p;
  p.encoder_noise_rad = 0.0;
  p.encoder_resolution_rad = 1e-3;
  std::mt19937_64 rng(1);
  Eigen::VectorXd q(5), measured;
  q << 0.12345, -0.00049, 0.00051, 1.0, -2.71828;
  sense_encoders(p, rng, q, measured);
  ASSERT_EQ(measured.size(), q.size());
  for (int i = 0; i < q.size(); ++i) {
    const double steps = measured[i] / p.encoder_resolution_rad;
    EXPECT_NEAR(steps, std::round(steps), 1e-9) << i;
    EXPECT_LE(std::abs(measured[i] - q[i]), 0.5 * p.encoder_resolution_rad + 1e-12) << i;
  }
  EXPECT_DOUBLE_EQ(measured[1], -0.0);
  EXPECT_DOUBLE_EQ(measured[2], 0.001);
}

TEST(Encoders, NoiseThenQuantisationAddsTheVariances) {
  Params p;
  p.encoder_noise_rad = 5e-5;
  p.encoder_resolution_rad = 1e-4;
  const Stats s = error_stats(p, 11, 20000);
  // Quantisation of a noisy signal adds (approximately) a uniform error of variance res^2 / 12.
  const double expected = std::sqrt(p.encoder_noise_rad * p.encoder_noise_rad +
                                    p.encoder_resolution_rad * p.encoder_resolution_rad / 12.0);
  EXPECT_NEAR(s.std, expected, 0.05 * expected);
  EXPECT_NEAR(s.mean, 0.0, 0.05 * expected);
}

TEST(Encoders, DeterministicGivenTheSeed) {
  Params p;
  Eigen::VectorXd q = Eigen::VectorXd::LinSpaced(9, -1.0, 1.0), a, b;
  std::mt19937_64 r1(99), r2(99);
  for (int i = 0; i < 10; ++i) {
    sense_encoders(p, r1, q, a);
    sense_encoders(p, r2, q, b);
    EXPECT_EQ(a, b);
  }
}

}  // namespace
}  // namespace graspd::engine
