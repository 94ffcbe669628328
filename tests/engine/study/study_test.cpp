#include "engine/study/study.hpp"

#include <gtest/gtest.h>

#include <set>
#include <sstream>

namespace graspd::engine::study {
namespace {

using json = nlohmann::ordered_json;

const char* kYaml = R"(
name: small
scenario: lift
duration_s: 2.5
objects: [sphere, box]
seeds: {from: 1, to: 3}
set:
  grip.force_N: 4
grid:
  vision.rate_hz: [1000, 30]
  scenario.push_impulse_Ns: {from: 0.02, to: 0.06, count: 3}
figures:
  traces: {seeds: [2]}
)";

Study small() { return parse_study(yaml_to_json(kYaml), "/studies"); }

TEST(StudyYaml, ScalarsBecomeNumbersBooleansAndStrings) {
  const json j = yaml_to_json("a: 1\nb: 0.5\nc: true\nd: text\ne: ~\nf: '12'\n");
  EXPECT_EQ(j["a"], 1);
  EXPECT_DOUBLE_EQ(j["b"].get<double>(), 0.5);
  EXPECT_EQ(j["c"], true);
  EXPECT_EQ(j["d"], "text");
  EXPECT_TRUE(j["e"].is_null());
  EXPECT_EQ(j["f"], "12");  // quoted: stays a string
}

TEST(StudyYaml, SyntaxErrorNamesTheLine) {
  try {
    yaml_to_json("a: [1, 2\nb: 3\n");
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("line"), std::string::npos) << e.what();
  }
}

TEST(StudyParse, ReadsEveryField) {
  const Study s = small();
  EXPECT_EQ(s.name, "small");
  EXPECT_EQ(s.physics, "ode");
  EXPECT_DOUBLE_EQ(s.duration_s, 2.5);
  ASSERT_EQ(s.hands.size(), 1u);
  EXPECT_EQ(s.hands[0].name, "default");
  EXPECT_EQ(s.seeds, (std::vector<std::uint64_t>{1, 2, 3}));
  ASSERT_EQ(s.grid.size(), 2u);
  EXPECT_EQ(s.grid[1].values, (std::vector<std::string>{"0.02", "0.04", "0.06"}));
  EXPECT_EQ(s.fixed.at(0), (std::pair<std::string, std::string>{"grip.force_N", "4"}));
  EXPECT_EQ(s.traces.seeds, (std::vector<std::uint64_t>{2}));
}

TEST(StudyParse, BadInputNamesTheProblem) {
  auto error = [](const std::string& yaml) {
    try {
      parse_study(yaml_to_json(yaml), ".");
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error("name: x\ngird: {}\n").find("unknown field 'gird'"), std::string::npos);
  EXPECT_NE(error("grid: {vision.rate: [1]}\n").find("unknown parameter 'vision.rate'"), std::string::npos);
  EXPECT_NE(error("grid: {vision.rate_hz: [0]}\n").find("outside"), std::string::npos);
  EXPECT_NE(error("grid: {vision.rate_hz: []}\n").find("must not be empty"), std::string::npos);
  EXPECT_NE(error("seeds: [1.5]\n").find("seeds are integers"), std::string::npos);
  EXPECT_NE(error("physics: bullet\n").find("physics must be"), std::string::npos);
  EXPECT_NE(error("set: {vision.rate_hz: fast}\n").find("expected a number"), std::string::npos);
}

TEST(StudyExpand, FullFactorialWithStableIds) {
  const Study s = small();
  const auto runs = expand(s);
  ASSERT_EQ(runs.size(), 2u * 2 * 3 * 3);  // objects x rates x pushes x seeds
  std::set<std::string> ids;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    EXPECT_EQ(runs[i].index, i);
    ids.insert(runs[i].id);
    EXPECT_EQ(runs[i].keep_trace, runs[i].seed == 2);
    EXPECT_EQ(runs[i].varied.size(), 2u);
    EXPECT_EQ(runs[i].params.front().first, "grip.force_N");
  }
  EXPECT_EQ(ids.size(), runs.size());
  // Seeds vary fastest, then the last axis.
  EXPECT_EQ(runs[0].seed, 1u);
  EXPECT_EQ(runs[1].seed, 2u);
  EXPECT_EQ(runs[3].varied[1].second, "0.04");
  EXPECT_EQ(runs[9].varied[0].second, "30");
  EXPECT_EQ(runs[18].object, "box");
  // The id depends on the inputs only: reordering the grid keeps it.
  json j = yaml_to_json(kYaml);
  json reordered = j;
  reordered["grid"] = json::object();
  reordered["grid"]["scenario.push_impulse_Ns"] = j["grid"]["scenario.push_impulse_Ns"];
  reordered["grid"]["vision.rate_hz"] = json::array({30, 1000});
  std::set<std::string> ids2;
  for (const auto& r : expand(parse_study(reordered, "/studies"))) ids2.insert(r.id);
  EXPECT_EQ(ids, ids2);
}

TEST(StudyExpand, CasesCrossTheGridAndRepeatsAreRejected) {
  json j = yaml_to_json(kYaml);
  j["cases"] = json::array({{{"scenario.push_direction_deg", 90}}, {{"scenario.push_direction_deg", 0}}});
  EXPECT_EQ(expand(parse_study(j, ".")).size(), 72u);
  j["grid"]["vision.rate_hz"] = json::array({30, 30});
  EXPECT_THROW(expand(parse_study(j, ".")), std::invalid_argument);
}

TEST(StudyShard, ShardsPartitionTheRuns) {
  const auto runs = expand(small());
  std::multiset<std::string> seen;
  for (int i = 0; i < 5; ++i)
    for (const auto& r : select_shard(runs, parse_shard(std::to_string(i) + "/5"))) seen.insert(r.id);
  EXPECT_EQ(seen.size(), runs.size());
  for (const auto& r : runs) EXPECT_EQ(seen.count(r.id), 1u);
  EXPECT_EQ(select_shard(runs, parse_shard("1/5")).front().index, 1u);
  for (const char* bad : {"5/5", "-1/2", "1", "a/b", "1/0", "1/2x"}) EXPECT_THROW(parse_shard(bad), std::invalid_argument) << bad;
}

TEST(StudyRunArguments, PassEveryInput) {
  const auto runs = expand(small());
  const auto a = run_arguments(runs[1], "s.json", "c.csv");
  const std::vector<std::string> expected = {"run", "--scenario", "lift", "--physics", "ode", "--seed", "2", "--duration",
                                             "2.5", "--summary", "s.json", "--object", "sphere", "--set", "grip.force_N=4",
                                             "--set", "vision.rate_hz=1000", "--set", "scenario.push_impulse_Ns=0.02", "--csv", "c.csv"};
  EXPECT_EQ(a, expected);
  EXPECT_EQ(run_arguments(runs[0], "s.json", "c.csv").back(), "scenario.push_impulse_Ns=0.02");  // seed 1: no trace
}

nlohmann::json fake_summary(bool success, double recovery) {
  using json = nlohmann::json;
  return {{"success", success},
          {"final", {{"t", 2.5}}},
          {"grasp", {{"success", success}, {"criteria", {{"lifted", true}, {"ends_within_drift", success}}},
                     {"pushes", json::array({{{"estimate_recovery_s", recovery < 0 ? json(nullptr) : json(recovery)},
                                              {"impulse_Ns", {0.0, 0.04, 0.0}}}})}}}};
}

TEST(StudyResults, FlattenKeepsGraspAndConvergenceFigures) {
  const auto f = flatten_summary(fake_summary(true, 0.3));
  EXPECT_EQ(f.at("grasp.criteria.lifted"), true);
  EXPECT_DOUBLE_EQ(f.at("grasp.pushes.0.estimate_recovery_s").get<double>(), 0.3);
  EXPECT_DOUBLE_EQ(f.at("grasp.pushes.0.impulse_Ns.1").get<double>(), 0.04);
  EXPECT_EQ(f.count("final.t"), 0u);
  EXPECT_TRUE(flatten_summary(fake_summary(false, -1)).at("grasp.pushes.0.estimate_recovery_s").is_null());
}

RunResult result_of(const RunSpec& spec, bool success, const std::string& status = "ok") {
  RunResult r;
  r.spec = spec;
  r.success = success;
  r.status = status;
  r.wall_s = 1.25;
  if (status == "ok") r.figures = flatten_summary(fake_summary(success, success ? 0.2 : -1));
  else r.error = "killed by signal 11 (Segmentation fault), \"core\"";
  return r;
}

TEST(StudyResults, JsonRoundTrip) {
  const auto runs = expand(small());
  const RunResult r = result_of(runs[3], true);
  const RunResult back = result_from_json(result_to_json(r));
  EXPECT_EQ(back.spec.id, r.spec.id);
  EXPECT_EQ(back.spec.varied, r.spec.varied);
  EXPECT_EQ(back.figures, r.figures);
  EXPECT_THROW(result_from_json(nlohmann::json{{"id", "x"}}), std::invalid_argument);
}

TEST(StudyResults, MergeDedupesSortsAndPrefersSuccessOverFailure) {
  const auto runs = expand(small());
  const std::vector<RunResult> a = {result_of(runs[5], true), result_of(runs[1], false, "crash")};
  const std::vector<RunResult> b = {result_of(runs[1], true), result_of(runs[0], false)};
  const auto merged = merge_results({a, b});
  ASSERT_EQ(merged.size(), 3u);
  EXPECT_EQ(merged[0].spec.index, 0u);
  EXPECT_EQ(merged[1].spec.index, 1u);
  EXPECT_EQ(merged[1].status, "ok");
  EXPECT_EQ(merged[2].spec.index, 5u);
  EXPECT_THROW(merge_results({{result_of(runs[0], true)}, {result_of(runs[0], false)}}), std::runtime_error);
}

TEST(StudyResults, TableHasOneRowPerRunWithQuotedErrors) {
  const auto runs = expand(small());
  std::ostringstream out;
  write_results_csv({result_of(runs[0], true), result_of(runs[1], false, "crash")}, out);
  std::istringstream in(out.str());
  std::string header, row0, row1, extra;
  std::getline(in, header);
  std::getline(in, row0);
  std::getline(in, row1);
  EXPECT_FALSE(std::getline(in, extra));
  const auto h = csv_split(header);
  EXPECT_EQ(h.front(), "run_id");
  EXPECT_EQ(h.back(), "wall_s");
  EXPECT_NE(std::find(h.begin(), h.end(), "vision.rate_hz"), h.end());
  EXPECT_NE(std::find(h.begin(), h.end(), "grasp.criteria.ends_within_drift"), h.end());
  const auto r1 = csv_split(row1);
  ASSERT_EQ(r1.size(), h.size());
  const auto col = [&](const char* n) { return static_cast<std::size_t>(std::find(h.begin(), h.end(), n) - h.begin()); };
  EXPECT_EQ(r1[col("status")], "crash");
  EXPECT_EQ(r1[col("error")], "killed by signal 11 (Segmentation fault), \"core\"");
  EXPECT_EQ(r1[col("grasp.criteria.lifted")], "");
  EXPECT_EQ(csv_split(row0)[col("grasp.criteria.lifted")], "1");
  EXPECT_EQ(csv_split(row0)[col("success")], "1");
}

TEST(StudyResults, SummaryGroupsOverSeeds) {
  const auto runs = expand(small());
  // runs 0..2: one point, seeds 1..3; two held, one lost.
  const nlohmann::json s = summarise({result_of(runs[0], true), result_of(runs[1], true), result_of(runs[2], false), result_of(runs[3], true)});
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0]["runs"], 3);
  EXPECT_EQ(s[0]["successes"], 2);
  EXPECT_NEAR(s[0]["success_rate"].get<double>(), 2.0 / 3.0, 1e-12);
  EXPECT_DOUBLE_EQ(s[0]["median.grasp.pushes.0.estimate_recovery_s"].get<double>(), 0.2);
  EXPECT_EQ(s[0]["inputs"]["vision.rate_hz"], "1000");
  std::ostringstream csv;
  write_summary_csv(s, csv);
  EXPECT_NE(csv.str().find("success_rate"), std::string::npos);
}

TEST(StudyTrace, DecimatesToTheStep) {
  std::ostringstream csv;
  csv << "t,eps_grasp,other,eps_contact\n";
  for (int i = 0; i <= 100; ++i) csv << i * 0.001 << ',' << i << ",x," << 2 * i << '\n';
  std::istringstream in(csv.str());
  const std::string out = decimate_trace(in, {"eps_grasp", "eps_contact", "missing"}, 0.01);
  std::istringstream lines(out);
  std::string line;
  std::getline(lines, line);
  EXPECT_EQ(line, "t,eps_grasp,eps_contact");
  int rows = 0;
  while (std::getline(lines, line)) ++rows;
  EXPECT_EQ(rows, 11);
  std::istringstream none("a,b\n1,2\n");
  EXPECT_THROW(decimate_trace(none, {"a"}, 0.01), std::runtime_error);
}

}  // namespace
}  // namespace graspd::engine::study
