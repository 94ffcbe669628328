// An MCAP writer (https://mcap.dev/spec, major version 0), written from the specification: the
// magic, a Header, Schema and Channel records in the data section, messages in zstd-compressed
// Chunks (CRC32 of the uncompressed records) each followed by its MessageIndex records,
// Attachments and Metadata, then DataEnd, a Summary section (schemas, channels, Statistics,
// ChunkIndex, AttachmentIndex, MetadataIndex), SummaryOffset records, the Footer and the magic.
//
// Crash safety: a chunk is written whole (with its message indexes) by `flush()`; a file cut
// anywhere (a crash, `kill -9`) still yields every chunk written before the cut to a streaming
// reader. Not thread-safe: one thread writes.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace graspd::engine {

enum class McapCompression { None, Zstd };

struct McapWriterOptions {
  McapCompression compression = McapCompression::Zstd;
  int zstd_level = 3;                        ///< 1 (fastest) .. 19
  std::size_t chunk_size_bytes = 4u << 20;   ///< a chunk is closed once its records reach this size
  bool sync_on_flush = false;                ///< fdatasync after every flush (survives a power loss, not only a crash)
  std::string profile;                       ///< the Header's profile ("" : none)
  std::string library = "graspd";
};

/// Byte offsets of what was written, for tests and readers.
struct McapWriterStats {
  std::uint64_t messages = 0, chunks = 0, attachments = 0, metadata = 0;
  std::uint64_t bytes_written = 0;           ///< file size so far
  std::uint64_t uncompressed_chunk_bytes = 0, compressed_chunk_bytes = 0;
};

/// CRC-32 (ISO-HDLC, the zlib one) of `data`, continuing from `crc` (0 to start).
std::uint32_t crc32_update(std::uint32_t crc, std::span<const std::uint8_t> data);

class McapWriter {
 public:
  /// Creates (truncates) `path` and writes the magic and the Header. Throws std::runtime_error
  /// naming the file when it cannot be written.
  McapWriter(const std::string& path, McapWriterOptions options = {});
  ~McapWriter();  ///< closes (writes the summary) unless already closed; never throws
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  /// A schema (e.g. name "graspd.State", encoding "jsonschema", data its JSON Schema); ids from 1.
  std::uint16_t add_schema(std::string_view name, std::string_view encoding, std::string_view data);
  /// A channel on `topic` (schema 0: none); ids from 1. Written at once (before any message on it).
  std::uint16_t add_channel(std::uint16_t schema_id, std::string_view topic, std::string_view message_encoding,
                            const std::map<std::string, std::string>& metadata = {});
  /// A message into the current chunk; times in ns. Closes the chunk once it is large enough.
  void write_message(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
                     std::uint64_t publish_time_ns, std::string_view data);
  /// A file embedded in the data section (outside chunks), e.g. the URDF or a mesh.
  void write_attachment(std::string_view name, std::string_view media_type, std::uint64_t log_time_ns,
                        std::uint64_t create_time_ns, std::string_view data);
  /// A named string map in the data section.
  void write_metadata(std::string_view name, const std::map<std::string, std::string>& metadata);

  /// Writes the open chunk (if any) and its message indexes, and hands every byte to the OS.
  void flush();
  /// Flushes, writes DataEnd, the summary, the summary offsets, the Footer and the magic.
  void close();
  bool closed() const { return fd_ < 0; }

  const McapWriterStats& stats() const { return stats_; }
  const std::string& path() const { return path_; }

 private:
  void write_out(std::span<const std::uint8_t> bytes);
  void drain();  // writes out_ and empties it
  void write_chunk();

  std::string path_;
  McapWriterOptions options_;
  int fd_ = -1;
  bool in_summary_ = false;
  std::uint32_t data_crc_ = 0;  // running CRC of the data section (from the first magic byte)
  McapWriterStats stats_;
  std::vector<std::uint8_t> out_;  // records waiting to be written
  std::vector<std::uint8_t> schemas_, channels_;  // their records again, for the summary
  std::uint16_t next_schema_ = 1, next_channel_ = 1;
  // The open chunk.
  std::vector<std::uint8_t> chunk_;
  std::uint64_t chunk_start_ns_ = 0, chunk_end_ns_ = 0;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_index_;  // channel -> (time, offset)
  std::vector<std::uint8_t> compressed_;
  // Statistics and indexes for the summary.
  std::uint64_t message_start_ns_ = UINT64_MAX, message_end_ns_ = 0;
  std::map<std::uint16_t, std::uint64_t> channel_counts_;
  std::vector<std::uint8_t> chunk_indexes_, attachment_indexes_, metadata_indexes_;
};

}  // namespace graspd::engine
