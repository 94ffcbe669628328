#include "engine/sensors/tactile.hpp"

#include <algorithm>

namespace graspd::engine {

void sense_tactile(const Params& params, std::mt19937_64& rng, std::span<const PadContactReading> raw,
                   std::vector<TactileReading>& out) {
  out.resize(raw.size());
  std::normal_distribution<double> unit(0.0, 1.0);
  for (size_t k = 0; k < raw.size(); ++k) {
    double force_N = raw[k].in_contact ? raw[k].normal_force_N : 0.0;
    if (params.tactile_noise_N > 0.0) force_N += params.tactile_noise_N * unit(rng);
    out[k].force_N = std::max(0.0, force_N);
    out[k].touching = out[k].force_N > params.tactile_threshold_N;
    out[k].point_world_m = raw[k].point_world_m;
    out[k].located = raw[k].in_contact;
  }
}

}  // namespace graspd::engine
