#include "engine/recording/mcap_reader.hpp"

#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <zstd.h>

#include "engine/recording/mcap_format.hpp"
#include "engine/recording/mcap_writer.hpp"

namespace graspd::engine {

namespace {

/// Little-endian fields of one record's content; throws when a field runs past its end.
class Cursor {
 public:
  Cursor(const std::uint8_t* data, std::size_t size, std::uint64_t offset) : p_(data), n_(size), offset_(offset) {}
  std::uint64_t le(int bytes) {
    need(static_cast<std::size_t>(bytes));
    std::uint64_t v = 0;
    for (int i = 0; i < bytes; ++i) v |= static_cast<std::uint64_t>(p_[at_ + static_cast<std::size_t>(i)]) << (8 * i);
    at_ += static_cast<std::size_t>(bytes);
    return v;
  }
  std::uint8_t u8() { return static_cast<std::uint8_t>(le(1)); }
  std::uint16_t u16() { return static_cast<std::uint16_t>(le(2)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(le(4)); }
  std::uint64_t u64() { return le(8); }
  std::string bytes(std::size_t n) {
    need(n);
    std::string s(reinterpret_cast<const char*>(p_ + at_), n);
    at_ += n;
    return s;
  }
  std::string str() { return bytes(u32()); }
  std::map<std::string, std::string> string_map() {
    const std::size_t end = at_ + u32();
    std::map<std::string, std::string> m;
    while (at_ < end) {
      std::string k = str();
      m[k] = str();
    }
    return m;
  }
  std::string rest() { return bytes(n_ - at_); }
  std::size_t left() const { return n_ - at_; }

 private:
  void need(std::size_t k) const {
    if (k > n_ - at_)
      throw std::runtime_error("MCAP: a record at byte " + std::to_string(offset_) + " is shorter than its fields");
  }
  const std::uint8_t* p_;
  std::size_t n_, at_ = 0;
  std::uint64_t offset_;
};

McapMessage parse_message(Cursor& c) {
  McapMessage m;
  m.channel_id = c.u16();
  m.sequence = c.u32();
  m.log_time_ns = c.u64();
  m.publish_time_ns = c.u64();
  m.data = c.rest();
  return m;
}

void read_records(const std::uint8_t* data, std::size_t size, std::uint64_t base, McapContents& out, bool in_chunk);

void read_chunk(Cursor& c, std::uint64_t offset, McapContents& out) {
  c.u64(), c.u64();
  const std::uint64_t uncompressed_size = c.u64();
  const std::uint32_t crc = c.u32();
  const std::string compression = c.str();
  const std::string records = c.bytes(c.u64());
  std::string plain;
  if (compression.empty()) {
    plain = records;
  } else if (compression == "zstd") {
    if (uncompressed_size > (1ull << 32)) throw std::runtime_error("MCAP: a chunk claims more than 4 GiB");
    plain.resize(uncompressed_size);
    const std::size_t n = ZSTD_decompress(plain.data(), plain.size(), records.data(), records.size());
    if (ZSTD_isError(n) || n != uncompressed_size)
      throw std::runtime_error("MCAP: the chunk at byte " + std::to_string(offset) + " does not decompress");
  } else {
    throw std::runtime_error("MCAP: compression '" + compression + "' is not supported (zstd or none)");
  }
  const auto* p = reinterpret_cast<const std::uint8_t*>(plain.data());
  if (crc != 0 && crc32_update(0, {p, plain.size()}) != crc)
    throw std::runtime_error("MCAP: the chunk at byte " + std::to_string(offset) + " fails its CRC");
  read_records(p, plain.size(), 0, out, true);
  ++out.chunks;
}

/// One record's content; returns false at the Footer.
bool read_record(mcap::Op op, Cursor& c, std::uint64_t offset, McapContents& out) {
  switch (op) {
    case mcap::Op::Header: out.profile = c.str(), out.library = c.str(); break;
    case mcap::Op::Schema: {
      McapSchema s;
      s.id = c.u16(), s.name = c.str(), s.encoding = c.str(), s.data = c.str();
      out.schemas[s.id] = s;
      break;
    }
    case mcap::Op::Channel: {
      McapChannel ch;
      ch.id = c.u16(), ch.schema_id = c.u16(), ch.topic = c.str(), ch.message_encoding = c.str();
      ch.metadata = c.string_map();
      out.channels[ch.id] = ch;
      break;
    }
    case mcap::Op::Message: out.messages.push_back(parse_message(c)); break;
    case mcap::Op::Chunk: read_chunk(c, offset, out); break;
    case mcap::Op::Attachment: {
      McapAttachment a;
      a.log_time_ns = c.u64();
      c.u64();
      a.name = c.str(), a.media_type = c.str(), a.data = c.bytes(c.u64());
      out.attachments.push_back(std::move(a));
      break;
    }
    case mcap::Op::Metadata: {
      std::string name = c.str();
      out.metadata[name] = c.string_map();
      break;
    }
    case mcap::Op::ChunkIndex: ++out.summary_chunk_indexes; break;
    case mcap::Op::Statistics: out.statistics_message_count = c.u64(); break;
    case mcap::Op::Footer: return false;
    default: break;  // indexes, DataEnd, summary offsets and unknown records: skipped
  }
  return true;
}

void read_records(const std::uint8_t* data, std::size_t size, std::uint64_t base, McapContents& out, bool in_chunk) {
  std::size_t at = 0;
  bool in_summary = false;
  while (size - at >= 9) {
    const auto op = static_cast<mcap::Op>(data[at]);
    std::uint64_t length = 0;
    for (int i = 0; i < 8; ++i) length |= static_cast<std::uint64_t>(data[at + 1 + static_cast<std::size_t>(i)]) << (8 * i);
    if (length > size - at - 9) {
      if (in_chunk) throw std::runtime_error("MCAP: a record inside a chunk runs past the chunk's end");
      return;  // cut short: everything before it has been read
    }
    Cursor c(data + at + 9, length, base + at);
    // The summary repeats the schemas and channels: keep the data section's.
    if (!(in_summary && (op == mcap::Op::Schema || op == mcap::Op::Channel))) {
      if (!read_record(op, c, base + at, out)) {
        at += 9 + length;
        out.complete = size - at == mcap::kMagic.size() &&
                       std::memcmp(data + at, mcap::kMagic.data(), mcap::kMagic.size()) == 0;
        out.bytes_used = base + at;
        return;
      }
    }
    if (op == mcap::Op::DataEnd) in_summary = true;
    at += 9 + length;
    if (!in_chunk) out.bytes_used = base + at;
  }
}

}  // namespace

McapContents read_mcap(const std::string& bytes) {
  const auto* p = reinterpret_cast<const std::uint8_t*>(bytes.data());
  const std::size_t m = mcap::kMagic.size();
  if (bytes.size() < m) {
    if (std::memcmp(p, mcap::kMagic.data(), bytes.size()) != 0) throw std::runtime_error("MCAP: not an MCAP file");
    return {};
  }
  if (std::memcmp(p, mcap::kMagic.data(), m) != 0) throw std::runtime_error("MCAP: not an MCAP file (wrong magic)");
  McapContents out;
  read_records(p + m, bytes.size() - m, m, out, false);
  return out;
}

McapContents read_mcap_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot read");
  std::stringstream s;
  s << in.rdbuf();
  try {
    return read_mcap(s.str());
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
}

const McapChannel* find_channel(const McapContents& contents, const std::string& topic) {
  for (const auto& [id, ch] : contents.channels)
    if (ch.topic == topic) return &ch;
  return nullptr;
}

}  // namespace graspd::engine
