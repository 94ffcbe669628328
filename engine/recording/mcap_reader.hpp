// A streaming MCAP reader for graspd's own files (`graspd export`, the tests): reads the records
// in file order, decompresses chunks (zstd or none; CRC checked), and stops quietly at a cut
// (a recording a crash or `kill -9` left without its summary yields every whole chunk before
// the cut). Malformed data throws std::runtime_error naming the offset.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace graspd::engine {

struct McapSchema {
  std::uint16_t id = 0;
  std::string name, encoding, data;
};

struct McapChannel {
  std::uint16_t id = 0, schema_id = 0;
  std::string topic, message_encoding;
  std::map<std::string, std::string> metadata;
};

struct McapMessage {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time_ns = 0, publish_time_ns = 0;
  std::string data;
};

struct McapAttachment {
  std::string name, media_type, data;
  std::uint64_t log_time_ns = 0;
};

struct McapContents {
  std::string profile, library;
  std::map<std::uint16_t, McapSchema> schemas;
  std::map<std::uint16_t, McapChannel> channels;
  std::vector<McapMessage> messages;  ///< file order
  std::vector<McapAttachment> attachments;
  std::map<std::string, std::map<std::string, std::string>> metadata;
  std::size_t chunks = 0;
  bool complete = false;       ///< DataEnd, summary, Footer and the closing magic all read
  std::uint64_t summary_chunk_indexes = 0;  ///< ChunkIndex records in the summary
  std::uint64_t statistics_message_count = 0;
  std::uint64_t bytes_used = 0;  ///< bytes up to the last whole record read
};

/// Reads `bytes` (a whole file, or a file cut short). Throws on a wrong magic or a malformed record.
McapContents read_mcap(const std::string& bytes);
/// Reads the file at `path`.
McapContents read_mcap_file(const std::string& path);

/// The channel on `topic`, or nullptr.
const McapChannel* find_channel(const McapContents& contents, const std::string& topic);

}  // namespace graspd::engine
