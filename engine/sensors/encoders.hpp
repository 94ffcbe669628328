// Joint encoders: Gaussian noise, then quantisation to the encoder resolution.
#pragma once

#include <Eigen/Core>
#include <random>

#include "engine/model/params.hpp"

namespace graspd::engine {

/// measured = resolution * round((true + N(0, encoder_noise_rad^2)) / resolution), per joint.
/// A resolution or noise <= 0 switches that effect off. `measured_q_rad` is resized to
/// `true_q_rad.size()` (no allocation once it has that size). Rad or m, as the joint.
void sense_encoders(const Params& params, std::mt19937_64& rng, const Eigen::VectorXd& true_q_rad,
                    Eigen::VectorXd& measured_q_rad);

}  // namespace graspd::engine
