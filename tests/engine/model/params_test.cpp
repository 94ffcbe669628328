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

TEST(Params, EveryKeyResolvesToTheIdOfItsSpec) {
  const auto specs = param_specs();
  for (std::size_t i = 0; i < specs.size(); ++i) {
    const auto id = param_id(specs[i].key);
    ASSERT_TRUE(id.has_value()) << specs[i].key;
    EXPECT_EQ(static_cast<std::size_t>(*id), i) << "the id is the index into param_specs()";
    EXPECT_EQ(&param_spec(*id), &specs[i]);
    EXPECT_EQ(find_param(specs[i].key), &specs[i]);
  }
  EXPECT_FALSE(param_id("planner.nope").has_value());
  EXPECT_FALSE(param_id("").has_value());
  EXPECT_FALSE(param_id("planner.gamma_c ").has_value());
  Params p;
  set_param(p, *param_id("grip.force_N"), 4.5);
  EXPECT_EQ(p.grip_force_N, 4.5);
  EXPECT_EQ(param_value(p, *param_id("grip.force_N")), 4.5);
  EXPECT_THROW(set_param(p, *param_id("grip.force_N"), -1.0), std::invalid_argument);
  EXPECT_NE(param_value_problem(*param_id("grip.force_N"), 1e9)->find("grip.force_N"), std::string::npos);
}

TEST(Params, ARangeErrorWritesEachNumberAsItReadsBack) {
  // std::to_string wrote 1e308 as 309 digits and a bound of 1e-9 as "0.000000".
  for (const ParamSpec& spec : param_specs()) {
    const double above = spec.max > 0 ? spec.max * 10 + 1 : spec.max + 1;
    const auto problem = param_value_problem(*param_id(spec.key), above);
    ASSERT_TRUE(problem.has_value()) << spec.key;
    EXPECT_LT(problem->size(), 200u) << *problem;
    if (spec.min != 0) {
      EXPECT_EQ(problem->find("0.000000"), std::string::npos) << *problem;
    }
  }
  const auto huge = param_value_problem(*param_id("grip.force_N"), 1e308);
  ASSERT_TRUE(huge.has_value());
  EXPECT_NE(huge->find("= 1e+308 is outside"), std::string::npos) << *huge;
}

TEST(Params, EveryKeyBelongsToTheGroupOfItsPrefix) {
  for (const ParamSpec& spec : param_specs()) {
    const std::string key = spec.key;
    const ParamGroup g = param_group(*param_id(key));
    if (key.rfind("sim.", 0) == 0) EXPECT_EQ(g, ParamGroup::Sim) << key;
    else EXPECT_NE(g, ParamGroup::Sim) << key << ": a key without a group (add its prefix to kGroupPrefixes)";
  }
  EXPECT_EQ(param_group(*param_id("world.friction")), ParamGroup::World);
  EXPECT_EQ(param_group(*param_id("grip.force_N")), ParamGroup::Grip);
  EXPECT_EQ(param_group(*param_id("approach.speed_m_s")), ParamGroup::Planner);
  EXPECT_EQ(param_group(*param_id("vision.rate_hz")), ParamGroup::Sensors);
  EXPECT_EQ(param_group(*param_id("fig12.jump_m")), ParamGroup::Scenario);
  EXPECT_STREQ(param_group_name(ParamGroup::World), "world");
}

}  // namespace
}  // namespace graspd::engine
