#include "engine/grasp/profile.hpp"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

namespace graspd::engine {
namespace {

TEST(Profile, PaperSetsEveryDepartureAndNothingElse) {
  const Params defaults;
  Params p = defaults;
  apply_profile(p, "paper");
  const auto entries = profile_entries("paper");
  ASSERT_FALSE(entries.empty());
  for (const ParamSpec& spec : param_specs()) {
    const ProfileEntry* entry = nullptr;
    for (const ProfileEntry& e : entries)
      if (std::string(e.key) == spec.key) entry = &e;
    if (entry != nullptr) EXPECT_EQ(p.*(spec.member), entry->value) << spec.key;
    else EXPECT_EQ(p.*(spec.member), defaults.*(spec.member)) << spec.key << " is not a departure";
  }
  // The departures of eps_grasp are off: it is the linear sum of Eqn (18) on the frictionless map.
  EXPECT_EQ(p.eval_friction, 0.0);
  EXPECT_EQ(p.weight_equilibrium, 0.0);
  EXPECT_EQ(p.pad_alignment_weight, 0.0);
  EXPECT_EQ(p.grip_balance_weight, 0.0);
}

TEST(Profile, EveryEntryNamesAKnownParameter) {
  for (const ProfileInfo& info : profiles())
    for (const ProfileEntry& e : profile_entries(info.name)) EXPECT_NE(find_param(e.key), nullptr) << info.name << " " << e.key;
}

TEST(Profile, GraspdIsTheDefaultsAndUnknownNamesAreRefused) {
  Params p;
  apply_profile(p, "graspd");
  EXPECT_EQ(p.eval_friction, Params{}.eval_friction);
  try {
    apply_profile(p, "papers");
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("papers"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("paper"), std::string::npos);
  }
}

}  // namespace
}  // namespace graspd::engine
