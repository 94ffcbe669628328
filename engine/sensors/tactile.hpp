// Tactile pads: the world's raw pad contacts through force noise and a touch threshold.
#pragma once

#include <random>
#include <span>
#include <vector>

#include "engine/math/se3.hpp"
#include "engine/model/params.hpp"
#include "engine/sensors/pad_contact.hpp"

namespace graspd::engine {

/// What one pad reports.
struct TactileReading {
  bool touching = false;             ///< force_N > tactile_threshold_N
  double force_N = 0.0;              ///< measured normal force, >= 0
  Vec3 point_world_m = Vec3::Zero(); ///< reported contact location (the raw one, no noise), when `located`
  bool located = false;              ///< the pad reports where it feels the contact (a robot's pad may give its force only)
};

/// One reading per pad: force = max(0, raw force (0 when not in contact) + N(0, tactile_noise_N^2)),
/// touching = force > tactile_threshold_N. `out` is resized to `raw.size()` (no allocation once
/// it has that size).
void sense_tactile(const Params& params, std::mt19937_64& rng, std::span<const PadContactReading> raw,
                   std::vector<TactileReading>& out);

}  // namespace graspd::engine
