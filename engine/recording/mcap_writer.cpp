#include "engine/recording/mcap_writer.hpp"

#include <array>
#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <stdexcept>
#include <unistd.h>
#include <zstd.h>

#include "engine/recording/mcap_format.hpp"

namespace graspd::engine {

namespace {

std::array<std::uint32_t, 256> make_crc_table() {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    table[i] = c;
  }
  return table;
}

const std::array<std::uint32_t, 256> kCrcTable = make_crc_table();

using mcap::Bytes;
using mcap::put_u8;
using mcap::put_u16;
using mcap::put_u32;
using mcap::put_u64;
using mcap::put_string;

void put_string_map(Bytes& b, const std::map<std::string, std::string>& m) {
  Bytes entries;
  for (const auto& [k, v] : m) put_string(entries, k), put_string(entries, v);
  put_u32(b, static_cast<std::uint32_t>(entries.size()));
  b.insert(b.end(), entries.begin(), entries.end());
}

/// Appends a whole record: opcode, content length, content.
void put_record(Bytes& out, mcap::Op op, const Bytes& content) {
  put_u8(out, static_cast<std::uint8_t>(op));
  put_u64(out, content.size());
  out.insert(out.end(), content.begin(), content.end());
}

}  // namespace

std::uint32_t crc32_update(std::uint32_t crc, std::span<const std::uint8_t> data) {
  std::uint32_t c = ~crc;
  for (std::uint8_t byte : data) c = kCrcTable[(c ^ byte) & 0xFFu] ^ (c >> 8);
  return ~c;
}

McapWriter::McapWriter(const std::string& path, McapWriterOptions options) : path_(path), options_(std::move(options)) {
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error(path + ": cannot write the MCAP file (" + std::strerror(errno) + ")");
  out_.insert(out_.end(), mcap::kMagic.begin(), mcap::kMagic.end());
  Bytes header;
  put_string(header, options_.profile);
  put_string(header, options_.library);
  put_record(out_, mcap::Op::Header, header);
  drain();
}

McapWriter::~McapWriter() {
  try {
    if (!closed()) close();
  } catch (...) {
    if (fd_ >= 0) ::close(fd_);
  }
}

std::uint16_t McapWriter::add_schema(std::string_view name, std::string_view encoding, std::string_view data) {
  const std::uint16_t id = next_schema_++;
  Bytes content;
  put_u16(content, id);
  put_string(content, name);
  put_string(content, encoding);
  put_u32(content, static_cast<std::uint32_t>(data.size()));
  content.insert(content.end(), data.begin(), data.end());
  put_record(out_, mcap::Op::Schema, content);
  put_record(schemas_, mcap::Op::Schema, content);
  return id;
}

std::uint16_t McapWriter::add_channel(std::uint16_t schema_id, std::string_view topic, std::string_view message_encoding,
                                      const std::map<std::string, std::string>& metadata) {
  const std::uint16_t id = next_channel_++;
  Bytes content;
  put_u16(content, id);
  put_u16(content, schema_id);
  put_string(content, topic);
  put_string(content, message_encoding);
  put_string_map(content, metadata);
  put_record(out_, mcap::Op::Channel, content);
  put_record(channels_, mcap::Op::Channel, content);
  channel_counts_[id];  // listed in the statistics even with no message
  return id;
}

void McapWriter::write_message(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
                               std::uint64_t publish_time_ns, std::string_view data) {
  if (chunk_.empty()) chunk_start_ns_ = log_time_ns, chunk_end_ns_ = log_time_ns;
  chunk_start_ns_ = std::min(chunk_start_ns_, log_time_ns);
  chunk_end_ns_ = std::max(chunk_end_ns_, log_time_ns);
  chunk_index_[channel_id].emplace_back(log_time_ns, chunk_.size());
  put_u8(chunk_, static_cast<std::uint8_t>(mcap::Op::Message));
  put_u64(chunk_, 2 + 4 + 8 + 8 + data.size());
  put_u16(chunk_, channel_id);
  put_u32(chunk_, sequence);
  put_u64(chunk_, log_time_ns);
  put_u64(chunk_, publish_time_ns);
  chunk_.insert(chunk_.end(), data.begin(), data.end());
  ++stats_.messages;
  ++channel_counts_[channel_id];
  message_start_ns_ = std::min(message_start_ns_, log_time_ns);
  message_end_ns_ = std::max(message_end_ns_, log_time_ns);
  if (chunk_.size() >= options_.chunk_size_bytes) {
    write_chunk();
    drain();
  }
}

void McapWriter::write_attachment(std::string_view name, std::string_view media_type, std::uint64_t log_time_ns,
                                  std::uint64_t create_time_ns, std::string_view data) {
  const std::uint64_t offset = stats_.bytes_written + out_.size();
  Bytes content;
  put_u64(content, log_time_ns);
  put_u64(content, create_time_ns);
  put_string(content, name);
  put_string(content, media_type);
  put_u64(content, data.size());
  content.insert(content.end(), data.begin(), data.end());
  put_u32(content, crc32_update(0, content));
  put_record(out_, mcap::Op::Attachment, content);
  Bytes index;
  put_u64(index, offset);
  put_u64(index, 1 + 8 + content.size());
  put_u64(index, log_time_ns);
  put_u64(index, create_time_ns);
  put_u64(index, data.size());
  put_string(index, name);
  put_string(index, media_type);
  put_record(attachment_indexes_, mcap::Op::AttachmentIndex, index);
  ++stats_.attachments;
  drain();
}

void McapWriter::write_metadata(std::string_view name, const std::map<std::string, std::string>& metadata) {
  const std::uint64_t offset = stats_.bytes_written + out_.size();
  Bytes content;
  put_string(content, name);
  put_string_map(content, metadata);
  put_record(out_, mcap::Op::Metadata, content);
  Bytes index;
  put_u64(index, offset);
  put_u64(index, 1 + 8 + content.size());
  put_string(index, name);
  put_record(metadata_indexes_, mcap::Op::MetadataIndex, index);
  ++stats_.metadata;
}

void McapWriter::write_chunk() {
  if (chunk_.empty()) return;
  std::string_view compression;
  std::span<const std::uint8_t> records = chunk_;
  if (options_.compression == McapCompression::Zstd) {
    compressed_.resize(ZSTD_compressBound(chunk_.size()));
    const std::size_t n = ZSTD_compress(compressed_.data(), compressed_.size(), chunk_.data(), chunk_.size(),
                                        options_.zstd_level);
    if (ZSTD_isError(n)) throw std::runtime_error(path_ + ": zstd: " + ZSTD_getErrorName(n));
    compressed_.resize(n);
    records = compressed_;
    compression = "zstd";
  }
  const std::uint64_t chunk_offset = stats_.bytes_written + out_.size();
  Bytes content;
  put_u64(content, chunk_start_ns_);
  put_u64(content, chunk_end_ns_);
  put_u64(content, chunk_.size());
  put_u32(content, crc32_update(0, chunk_));
  put_string(content, compression);
  put_u64(content, records.size());
  content.insert(content.end(), records.begin(), records.end());
  put_record(out_, mcap::Op::Chunk, content);
  const std::uint64_t chunk_length = 1 + 8 + content.size();
  // The message indexes, one record per channel, right after the chunk.
  std::map<std::uint16_t, std::uint64_t> index_offsets;
  const std::uint64_t indexes_start = stats_.bytes_written + out_.size();
  for (const auto& [channel, entries] : chunk_index_) {
    index_offsets[channel] = stats_.bytes_written + out_.size();
    Bytes index;
    put_u16(index, channel);
    put_u32(index, static_cast<std::uint32_t>(entries.size() * 16));
    for (const auto& [t, off] : entries) put_u64(index, t), put_u64(index, off);
    put_record(out_, mcap::Op::MessageIndex, index);
  }
  const std::uint64_t indexes_length = stats_.bytes_written + out_.size() - indexes_start;
  Bytes ci;
  put_u64(ci, chunk_start_ns_);
  put_u64(ci, chunk_end_ns_);
  put_u64(ci, chunk_offset);
  put_u64(ci, chunk_length);
  put_u32(ci, static_cast<std::uint32_t>(index_offsets.size() * 10));
  for (const auto& [channel, off] : index_offsets) put_u16(ci, channel), put_u64(ci, off);
  put_u64(ci, indexes_length);
  put_string(ci, compression);
  put_u64(ci, records.size());
  put_u64(ci, chunk_.size());
  put_record(chunk_indexes_, mcap::Op::ChunkIndex, ci);
  ++stats_.chunks;
  stats_.uncompressed_chunk_bytes += chunk_.size();
  stats_.compressed_chunk_bytes += records.size();
  chunk_.clear();
  chunk_index_.clear();
}

void McapWriter::write_out(std::span<const std::uint8_t> bytes) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw std::runtime_error(path_ + ": cannot write the MCAP file (" + std::strerror(errno) + ")");
    done += static_cast<std::size_t>(n);
  }
  if (!in_summary_) data_crc_ = crc32_update(data_crc_, bytes);
  stats_.bytes_written += bytes.size();
}

void McapWriter::drain() {
  write_out(out_);
  out_.clear();
}

void McapWriter::flush() {
  if (closed()) return;
  write_chunk();
  drain();
  if (options_.sync_on_flush) ::fdatasync(fd_);
}

void McapWriter::close() {
  if (closed()) return;
  flush();
  Bytes data_end;
  put_u32(data_end, data_crc_);
  put_record(out_, mcap::Op::DataEnd, data_end);
  drain();
  in_summary_ = true;
  // The summary: each group's position for the summary offsets.
  const std::uint64_t summary_start = stats_.bytes_written;
  Bytes summary;
  std::vector<std::tuple<mcap::Op, std::uint64_t, std::uint64_t>> groups;
  auto group = [&](mcap::Op op, const Bytes& records) {
    if (records.empty()) return;
    groups.emplace_back(op, summary_start + summary.size(), records.size());
    summary.insert(summary.end(), records.begin(), records.end());
  };
  group(mcap::Op::Schema, schemas_);
  group(mcap::Op::Channel, channels_);
  Bytes st, stats_record;
  put_u64(st, stats_.messages);
  put_u16(st, static_cast<std::uint16_t>(next_schema_ - 1));
  put_u32(st, static_cast<std::uint32_t>(next_channel_ - 1));
  put_u32(st, static_cast<std::uint32_t>(stats_.attachments));
  put_u32(st, static_cast<std::uint32_t>(stats_.metadata));
  put_u32(st, static_cast<std::uint32_t>(stats_.chunks));
  put_u64(st, stats_.messages ? message_start_ns_ : 0);
  put_u64(st, stats_.messages ? message_end_ns_ : 0);
  put_u32(st, static_cast<std::uint32_t>(channel_counts_.size() * 10));
  for (const auto& [channel, count] : channel_counts_) put_u16(st, channel), put_u64(st, count);
  put_record(stats_record, mcap::Op::Statistics, st);
  group(mcap::Op::Statistics, stats_record);
  group(mcap::Op::ChunkIndex, chunk_indexes_);
  group(mcap::Op::AttachmentIndex, attachment_indexes_);
  group(mcap::Op::MetadataIndex, metadata_indexes_);
  const std::uint64_t offsets_start = summary_start + summary.size();
  for (const auto& [op, start, length] : groups) {
    Bytes so;
    put_u8(so, static_cast<std::uint8_t>(op));
    put_u64(so, start);
    put_u64(so, length);
    put_record(summary, mcap::Op::SummaryOffset, so);
  }
  // The footer; its CRC covers the summary, the offsets and the footer up to the CRC itself.
  put_u8(summary, static_cast<std::uint8_t>(mcap::Op::Footer));
  put_u64(summary, 8 + 8 + 4);
  put_u64(summary, summary_start);
  put_u64(summary, offsets_start);
  put_u32(summary, crc32_update(0, summary));
  summary.insert(summary.end(), mcap::kMagic.begin(), mcap::kMagic.end());
  write_out(summary);
  if (options_.sync_on_flush) ::fdatasync(fd_);
  ::close(fd_);
  fd_ = -1;
}

}  // namespace graspd::engine
