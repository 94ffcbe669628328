// The MCAP writer, read back with the project's reader (the npm @mcap/core reader checks the
// same files in tests/recording): records, chunks with CRC, indexes, and files cut short.
#include "engine/recording/mcap_writer.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "engine/recording/mcap_reader.hpp"

namespace graspd::engine {
namespace {

namespace fs = std::filesystem;

std::string temp_path(const std::string& name) {
  return (fs::temp_directory_path() / ("graspd_mcap_" + std::to_string(::getpid()) + "_" + name)).string();
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string payload(int i) { return "{\"i\":" + std::to_string(i) + ",\"pad\":\"" + std::string(i % 97, 'x') + "\"}"; }

TEST(Crc32, MatchesTheStandardCheckValue) {
  const std::string s = "123456789";
  EXPECT_EQ(crc32_update(0, {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()}), 0xCBF43926u);
  // Continuing a CRC over two parts gives the CRC of the whole.
  const auto* p = reinterpret_cast<const std::uint8_t*>(s.data());
  EXPECT_EQ(crc32_update(crc32_update(0, {p, 4}), {p + 4, 5}), 0xCBF43926u);
}

TEST(McapWriter, WritesEveryRecordAndReadsBack) {
  for (McapCompression compression : {McapCompression::Zstd, McapCompression::None}) {
    const std::string path = temp_path("all.mcap");
    McapWriterOptions o;
    o.compression = compression;
    o.chunk_size_bytes = 8 * 1024;
    McapWriterStats stats;
    {
      McapWriter w(path, o);
      const auto schema = w.add_schema("S", "jsonschema", "{\"type\":\"object\"}");
      const auto a = w.add_channel(schema, "/a", "json", {{"k", "v"}});
      const auto b = w.add_channel(schema, "/b", "json");
      w.write_attachment("robot.urdf", "application/xml", 5, 6, "<robot name=\"r\"/>");
      w.write_metadata("graspd", {{"scenario", "lift"}});
      for (int i = 0; i < 3000; ++i) w.write_message(i % 3 == 0 ? b : a, static_cast<std::uint32_t>(i), 1000u * i, 1000u * i, payload(i));
      w.close();
      stats = w.stats();
    }
    const McapContents c = read_mcap_file(path);
    EXPECT_TRUE(c.complete);
    EXPECT_EQ(c.profile, "");
    EXPECT_EQ(c.library, "graspd");
    ASSERT_EQ(c.schemas.size(), 1u);
    EXPECT_EQ(c.schemas.at(1).data, "{\"type\":\"object\"}");
    ASSERT_EQ(c.channels.size(), 2u);
    EXPECT_EQ(c.channels.at(1).topic, "/a");
    EXPECT_EQ(c.channels.at(1).metadata.at("k"), "v");
    ASSERT_EQ(c.messages.size(), 3000u);
    for (int i = 0; i < 3000; ++i) {
      EXPECT_EQ(c.messages[static_cast<std::size_t>(i)].data, payload(i));
      EXPECT_EQ(c.messages[static_cast<std::size_t>(i)].log_time_ns, 1000u * i);
      EXPECT_EQ(c.messages[static_cast<std::size_t>(i)].channel_id, i % 3 == 0 ? 2 : 1);
    }
    EXPECT_GT(stats.chunks, 10u);  // 8 KiB chunks of ~100 KB of messages
    EXPECT_EQ(c.chunks, stats.chunks);
    EXPECT_EQ(c.summary_chunk_indexes, stats.chunks);
    EXPECT_EQ(c.statistics_message_count, 3000u);
    ASSERT_EQ(c.attachments.size(), 1u);
    EXPECT_EQ(c.attachments[0].data, "<robot name=\"r\"/>");
    EXPECT_EQ(c.metadata.at("graspd").at("scenario"), "lift");
    if (compression == McapCompression::Zstd) EXPECT_LT(stats.compressed_chunk_bytes, stats.uncompressed_chunk_bytes / 3);
    EXPECT_EQ(fs::file_size(path), stats.bytes_written);
    fs::remove(path);
  }
}

TEST(McapWriter, AFlushedFileIsReadableBeforeItIsClosed) {
  const std::string path = temp_path("open.mcap");
  McapWriter w(path);
  const auto ch = w.add_channel(0, "/x", "json");
  for (int i = 0; i < 100; ++i) w.write_message(ch, 0, i, i, payload(i));
  EXPECT_EQ(read_mcap_file(path).messages.size(), 0u);  // still in the open chunk
  w.flush();
  const McapContents c = read_mcap_file(path);
  EXPECT_FALSE(c.complete);
  EXPECT_EQ(c.messages.size(), 100u);
  EXPECT_EQ(c.channels.size(), 1u);
  w.close();
  EXPECT_TRUE(read_mcap_file(path).complete);
  fs::remove(path);
}

TEST(McapWriter, AFileCutAtRandomBytesYieldsEveryChunkBeforeTheCut) {
  const std::string path = temp_path("cut.mcap");
  std::vector<std::pair<std::uint64_t, std::size_t>> flushed;  // file size after each flush, messages in it
  {
    McapWriter w(path);
    const auto ch = w.add_channel(w.add_schema("S", "jsonschema", "{}"), "/x", "json");
    for (int i = 0; i < 2000; ++i) {
      w.write_message(ch, static_cast<std::uint32_t>(i), i, i, payload(i));
      if (i % 100 == 99) {
        w.flush();
        flushed.emplace_back(w.stats().bytes_written, static_cast<std::size_t>(i + 1));
      }
    }
    w.close();
  }
  const std::string whole = slurp(path);
  std::mt19937_64 rng(17);
  std::uniform_int_distribution<std::size_t> at(0, whole.size());
  for (int trial = 0; trial < 200; ++trial) {
    const std::size_t cut = at(rng);
    const McapContents c = read_mcap(whole.substr(0, cut));
    // Every chunk wholly before the cut is there; the chunk the cut falls into (or its indexes) may be.
    std::size_t before = 0, after = 2000;
    for (const auto& [end, n] : flushed) {
      if (end <= cut) before = n;
      else { after = n; break; }
    }
    EXPECT_GE(c.messages.size(), before) << "cut at " << cut;
    EXPECT_LE(c.messages.size(), after) << "cut at " << cut;
    EXPECT_EQ(c.messages.size() % 100, 0u) << "a chunk comes whole or not at all; cut at " << cut;
    for (std::size_t i = 0; i < c.messages.size(); ++i) ASSERT_EQ(c.messages[i].data, payload(static_cast<int>(i)));
    EXPECT_EQ(c.complete, cut == whole.size());
  }
  fs::remove(path);
}

TEST(McapReader, RefusesAFileThatIsNotMcapAndAChunkWithAWrongCrc) {
  EXPECT_THROW(read_mcap("not an mcap file at all"), std::runtime_error);
  const std::string path = temp_path("crc.mcap");
  {
    McapWriterOptions o;
    o.compression = McapCompression::None;
    McapWriter w(path, o);
    const auto ch = w.add_channel(0, "/x", "json");
    w.write_message(ch, 0, 1, 1, "{\"value\":12345}");
    w.close();
  }
  std::string bytes = slurp(path);
  const auto pos = bytes.find("12345");
  ASSERT_NE(pos, std::string::npos);
  bytes[pos] = '9';
  EXPECT_THROW(read_mcap(bytes), std::runtime_error);
  fs::remove(path);
}

TEST(McapWriter, ReportsAFileItCannotCreate) {
  try {
    McapWriter w("/nonexistent-dir/x.mcap");
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/x.mcap"), std::string::npos);
  }
}

}  // namespace
}  // namespace graspd::engine
