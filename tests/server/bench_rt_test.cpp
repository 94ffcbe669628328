// The capacity search of `graspd bench-rt --find-max` (server/bench_rt.hpp), with stand-in runs:
// which sizes it tries, what it answers, and what the attempts per size change.
#include "server/bench_rt.hpp"

#include <gtest/gtest.h>

#include <map>
#include <vector>

namespace graspd::server {
namespace {

PacedRunResult run_of(std::size_t n, bool holds) {
  PacedRunResult r;
  r.options.sessions = n;
  r.holds = holds;
  return r;
}

TEST(BenchRtCapacity, DoublesThenBisectsToTheLargestSizeThatHolds) {
  std::vector<std::size_t> tried;
  const CapacityResult c = search_capacity(64, 1, [&](std::size_t n) {
    tried.push_back(n);
    return run_of(n, n <= 11);
  });
  EXPECT_EQ(c.max_sessions, 11u);
  EXPECT_EQ(tried, (std::vector<std::size_t>{1, 2, 4, 8, 16, 12, 10, 11}));
  EXPECT_EQ(c.trials.size(), tried.size());
}

TEST(BenchRtCapacity, AllSizesHoldingAnswersTheLimitAndNoneAnswersZero) {
  EXPECT_EQ(search_capacity(6, 1, [](std::size_t n) { return run_of(n, true); }).max_sessions, 6u);
  EXPECT_EQ(search_capacity(6, 3, [](std::size_t n) { return run_of(n, false); }).max_sessions, 0u);
}

// A host stall fails the first run of every size: one attempt answers 0, two find the real size;
// a size that held is not run again.
TEST(BenchRtCapacity, AnotherAttemptGetsPastOneStalledRun) {
  auto flaky = [](std::map<std::size_t, int>& runs) {
    return [&runs](std::size_t n) { return run_of(n, ++runs[n] >= 2 && n <= 5); };
  };
  std::map<std::size_t, int> once, twice;
  EXPECT_EQ(search_capacity(16, 1, flaky(once)).max_sessions, 0u);
  const CapacityResult c = search_capacity(16, 2, flaky(twice));
  EXPECT_EQ(c.max_sessions, 5u);
  EXPECT_EQ(c.attempts, 2u);
  for (const auto& [n, runs] : twice) EXPECT_EQ(runs, 2) << "size " << n;
}

PacedSessionFigures session(double missed_share, std::int64_t run) {
  PacedSessionFigures f;
  f.ticks = 10000;
  f.missed_share = missed_share;
  f.max_consecutive_missed = run;
  return f;
}

// A size is judged by the difference to the host's floor measured in the same run: at most 0.1
// percentage points more missed ticks than the paused loops, and never more than 5 in a row.
TEST(BenchRtJudge, AgainstTheFloorOfTheSameRun) {
  std::vector<PacedSessionFigures> s{session(0.0108, 2), session(0.0105, 5)};
  EXPECT_TRUE(judge_against_floor(s, 0.0100)) << "1.08% and 1.05% beside a floor of 1.0%";
  EXPECT_TRUE(s[0].holds && s[1].holds);
  s.push_back(session(0.0112, 1));
  EXPECT_FALSE(judge_against_floor(s, 0.0100)) << "1.12% is 0.12 points over the floor";
  EXPECT_FALSE(s[2].holds);
  EXPECT_TRUE(s[0].holds);
  EXPECT_TRUE(judge_against_floor(s, 0.0105)) << "a worse floor lets the same sessions hold";
  std::vector<PacedSessionFigures> run{session(0.0, 6)};
  EXPECT_FALSE(judge_against_floor(run, 0.05)) << "a run of 6 missed ticks fails whatever the floor";
  std::vector<PacedSessionFigures> none;
  EXPECT_FALSE(judge_against_floor(none, 0.0)) << "no session: nothing held";
}

}  // namespace
}  // namespace graspd::server
