#include "engine/loop/recording.hpp"

#include <gtest/gtest.h>

#include <sstream>

namespace graspd::engine {
namespace {

TEST(Recording, KeepsTheNewestRowsInOrder) {
  Recording r({"t", "x"}, 3);
  for (int i = 0; i < 5; ++i) {
    auto row = r.append();
    row[0] = i * 0.001;
    row[1] = i;
  }
  EXPECT_EQ(r.size(), 3u);
  EXPECT_EQ(r.total_rows(), 5u);
  EXPECT_EQ(r.at(0, 1), 2.0);
  EXPECT_EQ(r.at(2, 1), 4.0);
  std::ostringstream csv;
  r.write_csv(csv, 0.0025, 1.0);
  EXPECT_EQ(csv.str(), "t,x\n0.003,3\n0.004,4\n");
}

}  // namespace
}  // namespace graspd::engine
