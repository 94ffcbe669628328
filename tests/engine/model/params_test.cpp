#include "engine/model/params.hpp"

#include <gtest/gtest.h>

#include <set>
#include <string>

namespace graspd::engine {
namespace {

TEST(Params, KeysAreUniqueAndDefaultsInRange) {
  std::set<std::string> keys;
  const Params defaults;
  for (const ParamSpec& s : param_specs()) {
    EXPECT_TRUE(keys.insert(s.key).second) << s.key;
    EXPECT_GE(defaults.*(s.member), s.min) << s.key;
    EXPECT_LE(defaults.*(s.member), s.max) << s.key;
    EXPECT_NE(std::string(s.unit), "") << s.key;
  }
  EXPECT_GT(keys.size(), 20u);
}

TEST(Params, AssignmentSetsTheMember) {
  Params p;
  apply_assignment(p, "planner.gamma_c=35.5");
  EXPECT_DOUBLE_EQ(p.gamma_c_per_s, 35.5);
  apply_assignment(p, "eval.weight_force_2=0");
  EXPECT_DOUBLE_EQ(p.weight_force_2, 0.0);
}

TEST(Params, BadAssignmentsNameTheProblem) {
  Params p;
  auto message = [&](const std::string& a) {
    try {
      apply_assignment(p, a);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("planner.nope=1").find("unknown parameter 'planner.nope'"), std::string::npos);
  EXPECT_NE(message("planner.gamma_c=abc").find("is not a number"), std::string::npos);
  EXPECT_NE(message("planner.gamma_c=1e5").find("outside"), std::string::npos);
  EXPECT_NE(message("planner.gamma_c=nan").find("planner.gamma_c"), std::string::npos);
  EXPECT_NE(message("gamma").find("key=value"), std::string::npos);
  EXPECT_NE(message("planner.gamma_c=").find("is not a number"), std::string::npos);
  EXPECT_DOUBLE_EQ(p.gamma_c_per_s, Params{}.gamma_c_per_s);  // nothing changed
  EXPECT_THROW(set_param(p, "planner.gamma_c", std::numeric_limits<double>::infinity()), std::invalid_argument);
}

}  // namespace
}  // namespace graspd::engine
