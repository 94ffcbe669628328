#include "engine/sensors/encoders.hpp"

#include <cmath>

namespace graspd::engine {

void sense_encoders(const Params& params, std::mt19937_64& rng, const Eigen::VectorXd& true_q_rad,
                    Eigen::VectorXd& measured_q_rad) {
  measured_q_rad.resize(true_q_rad.size());
  const double noise = params.encoder_noise_rad;
  const double resolution = params.encoder_resolution_rad;
  std::normal_distribution<double> unit(0.0, 1.0);
  for (Eigen::Index i = 0; i < true_q_rad.size(); ++i) {
    double q = true_q_rad[i];
    if (noise > 0.0) q += noise * unit(rng);
    if (resolution > 0.0) q = resolution * std::round(q / resolution);
    measured_q_rad[i] = q;
  }
}

}  // namespace graspd::engine
