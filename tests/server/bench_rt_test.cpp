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

}  // namespace
}  // namespace graspd::server
