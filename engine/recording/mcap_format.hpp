// The MCAP wire format (https://mcap.dev/spec): record opcodes, the magic and little-endian
// primitives (strings and byte arrays carry a uint32 length prefix).
#pragma once

#include <array>
#include <cstdint>
#include <string_view>
#include <vector>

namespace graspd::engine::mcap {

using Bytes = std::vector<std::uint8_t>;

enum class Op : std::uint8_t {
  Header = 0x01,
  Footer = 0x02,
  Schema = 0x03,
  Channel = 0x04,
  Message = 0x05,
  Chunk = 0x06,
  MessageIndex = 0x07,
  ChunkIndex = 0x08,
  Attachment = 0x09,
  AttachmentIndex = 0x0A,
  Statistics = 0x0B,
  Metadata = 0x0C,
  MetadataIndex = 0x0D,
  SummaryOffset = 0x0E,
  DataEnd = 0x0F,
};

/// "\x89MCAP0\r\n": at the start and at the end of every file (0x30: major version 0).
inline constexpr std::array<std::uint8_t, 8> kMagic = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};

inline void put_u8(Bytes& b, std::uint8_t v) { b.push_back(v); }
inline void put_le(Bytes& b, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
inline void put_u16(Bytes& b, std::uint16_t v) { put_le(b, v, 2); }
inline void put_u32(Bytes& b, std::uint32_t v) { put_le(b, v, 4); }
inline void put_u64(Bytes& b, std::uint64_t v) { put_le(b, v, 8); }
inline void put_string(Bytes& b, std::string_view s) {
  put_u32(b, static_cast<std::uint32_t>(s.size()));
  b.insert(b.end(), s.begin(), s.end());
}

}  // namespace graspd::engine::mcap
