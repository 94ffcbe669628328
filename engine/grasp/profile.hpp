// Parameter profiles: named tables of parameter values applied on top of a scene's defaults.
// "paper" runs Eqns (18)-(29) as the paper states them, with every graspd departure off
// (docs/grasp-math.md, the table of departures); "graspd" is the defaults themselves.
#pragma once

#include <span>
#include <string_view>

#include "engine/model/params.hpp"

namespace graspd::engine {

/// One parameter of a profile, and why the profile sets it.
struct ProfileEntry {
  const char* key;
  double value;
  const char* why;
};

struct ProfileInfo {
  const char* name;
  const char* description;
};

/// The known profiles.
std::span<const ProfileInfo> profiles();

/// The entries of profile `name` (empty for "graspd"). Throws std::invalid_argument naming an
/// unknown profile and listing the known ones.
std::span<const ProfileEntry> profile_entries(std::string_view name);

/// Applies profile `name` to `params` (same errors; every key is checked by set_param).
void apply_profile(Params& params, std::string_view name);

}  // namespace graspd::engine
