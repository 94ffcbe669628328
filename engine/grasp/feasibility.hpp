// Grasp feasibility: whether a hand can grasp an object where it lies, judged from the model
// before any motion (aperture, the smallest grip, the object's height above the table, the arm's
// reach, and the payload against the grip force times friction). An infeasible object is refused
// with a reason the user reads ("the object is 30.0 cm wide; this hand spans at most 14.2 cm")
// instead of being attempted and failed. Free functions on the Model and the Params; computed
// once per setup (not in the 1 kHz loop).
#pragma once

#include <string>

#include "engine/model/model.hpp"

namespace graspd::engine {

/// What the hand can do, from its kinematics alone (palm frame; every finger over its joint ranges).
struct HandReach {
  int fingers_with_pads = 0;      ///< fingers that carry at least one enabled pad
  double span_max_m = 0.0;        ///< widest distance between pads of two different fingers
  double span_min_m = 0.0;        ///< closest the pads of two different fingers come
  double pad_radius_min_m = 0.0;  ///< the smallest pad
  double grip_force_max_N = 0.0;  ///< sum over the pads of the normal force each can press with
  double arm_reach_m = 0.0;       ///< first arm joint to the grasp centre, links stretched (0: no arm)
};
HandReach hand_reach(const Model& model, const Params& params);

/// The verdict and the figures behind it.
struct GraspFeasibility {
  bool feasible = true;
  std::string code;    ///< "" when feasible, else too_wide, too_small, too_flat, out_of_reach, too_heavy, no_opposition
  std::string reason;  ///< "" when feasible, else one sentence for the user
  HandReach hand;
  double object_width_m = 0.0;      ///< narrowest horizontal extent of the object where it lies
  double object_height_m = 0.0;     ///< vertical extent of the object
  double object_distance_m = 0.0;   ///< first arm joint to the object's centre
  double weight_N = 0.0;            ///< m g
  double hold_capacity_N = 0.0;     ///< friction x the pads' grip force
};

/// Judges the model's object `object` at `world_T_object` (resting on the table).
/// `params.feasibility_payload_margin (grip.payload_margin) is the factor the hold capacity must exceed the weight by.
GraspFeasibility grasp_feasibility(const Model& model, const Params& params, int object, const Pose& world_T_object);

/// The object's extent along the world unit direction `u_world` (m): support(u) + support(-u).
double extent_along_m(const Shape& shape, const Pose& world_T_object, const Vec3& u_world);

}  // namespace graspd::engine
