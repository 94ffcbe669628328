// The background recorder: what is pushed reaches the file within the flush period while it is
// still open (readable as a crash would leave it), a close writes the summary, a size bound closes
// the file, and a full queue drops rows instead of growing.
#include "engine/recording/recorder.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include "engine/recording/mcap_reader.hpp"
#include "support/test_support.hpp"

namespace graspd::engine {
namespace {

namespace fs = std::filesystem;

std::string temp_path(const std::string& name) {
  return (fs::temp_directory_path() / ("graspd_recorder_" + std::to_string(::getpid()) + "_" + name)).string();
}

std::size_t states_in(const std::string& path) {
  const McapContents c = read_mcap_file(path);
  const McapChannel* state = find_channel(c, "/graspd/state");
  std::size_t n = 0;
  for (const McapMessage& m : c.messages) n += state && m.channel_id == state->id ? 1 : 0;
  return n;
}

const Model& model() {
  static auto m = load_model(test::default_config());
  return *m;
}

TEST(Recorder, FlushesWithinThePeriodWhileOpenAndClosesWithASummary) {
  const std::string path = temp_path("flush.mcap");
  {
    RecorderOptions o;
    o.flush_period_s = 0.2;
    Recorder r(std::make_unique<SessionMcap>(path, model(), std::vector<std::string>{"t", "x"}, SessionMcapInfo{}), o);
    for (int i = 0; i < 500; ++i) {
      const double row[2] = {0.001 * (i + 1), static_cast<double>(i)};
      r.push_row(row);
    }
    r.push_event(Event{0.1, EventType::Touch, {}}, 1);
    r.push_params(0.0, model().defaults, "initial");
    std::this_thread::sleep_for(std::chrono::milliseconds(600));
    EXPECT_EQ(states_in(path), 500u) << "the rows reach the file within the flush period";
    EXPECT_FALSE(read_mcap_file(path).complete);
    EXPECT_TRUE(r.open());
    EXPECT_EQ(r.rows_written(), 500u);
  }
  const McapContents c = read_mcap_file(path);
  EXPECT_TRUE(c.complete);
  EXPECT_EQ(c.summary_chunk_indexes, c.chunks);
  EXPECT_EQ(states_in(path), 500u);
  fs::remove(path);
}

TEST(Recorder, ASizeBoundClosesTheFileAndAFullQueueDropsRows) {
  const std::string path = temp_path("bound.mcap");
  RecorderOptions o;
  o.flush_period_s = 0.05;
  o.max_file_bytes = 64 * 1024;
  o.max_queued_rows = 100000;
  Recorder r(std::make_unique<SessionMcap>(path, model(), std::vector<std::string>{"t", "x", "y"}, SessionMcapInfo{}), o);
  for (int k = 0; k < 200 && r.open(); ++k) {
    for (int i = 0; i < 500; ++i) {
      const double row[3] = {0.001 * (k * 500 + i), 1.0 / (i + 1), static_cast<double>(k)};
      r.push_row(row);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_TRUE(r.closed_for_size());
  EXPECT_FALSE(r.open());
  EXPECT_TRUE(read_mcap_file(path).complete);
  EXPECT_LT(fs::file_size(path), 2u * 64 * 1024);
  fs::remove(path);

  const std::string path2 = temp_path("queue.mcap");
  RecorderOptions q;
  q.flush_period_s = 10.0;  // the thread sleeps: the queue fills
  q.max_queued_rows = 50;
  Recorder small(std::make_unique<SessionMcap>(path2, model(), std::vector<std::string>{"t"}, SessionMcapInfo{}), q);
  for (int i = 0; i < 80; ++i) {
    const double row[1] = {0.001 * i};
    small.push_row(row);
  }
  EXPECT_EQ(small.rows_dropped(), 30u);
  small.close();
  EXPECT_EQ(states_in(path2), 50u);
  fs::remove(path2);
}

}  // namespace
}  // namespace graspd::engine
