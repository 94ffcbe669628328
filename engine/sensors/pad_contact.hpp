// The world's raw contact reading of one tactile pad: what the simulated (or real) world knows
// about a pad before the sensor model adds noise and a threshold. The world fills one per pad.
// Kept field for field (and default for default) equal to engine/world/world.hpp's copy, which
// should include this header instead of defining its own.
#pragma once

#include "engine/math/se3.hpp"

namespace graspd::engine {

/// What a tactile pad felt during the last step, in the world frame.
struct PadContactReading {
  bool in_contact = false;
  double normal_force_N = 0.0;        ///< sum of the contact forces along their normals
  Vec3 point_world_m = Vec3::Zero();  ///< force-weighted mean of the contact points
  Vec3 normal_world = Vec3::Zero();   ///< unit, from the object into the pad (zero when not in contact)
};

}  // namespace graspd::engine
