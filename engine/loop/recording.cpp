#include "engine/loop/recording.hpp"

#include <cassert>
#include <charconv>
#include <string>

namespace graspd::engine {

Recording::Recording(std::vector<std::string> columns, std::size_t capacity_rows)
    : columns_(std::move(columns)), values_(columns_.size() * capacity_rows), capacity_(capacity_rows) {}

int Recording::column(const std::string& name) const {
  for (std::size_t i = 0; i < columns_.size(); ++i)
    if (columns_[i] == name) return static_cast<int>(i);
  return -1;
}

std::span<double> Recording::append() {
  assert(capacity_ > 0);
  const std::size_t slot = (head_ + size_) % capacity_;
  if (size_ < capacity_) ++size_;
  else head_ = (head_ + 1) % capacity_;
  ++total_;
  return {values_.data() + slot * columns_.size(), columns_.size()};
}

std::span<const double> Recording::row(std::size_t i) const {
  const std::size_t slot = (head_ + i) % capacity_;
  return {values_.data() + slot * columns_.size(), columns_.size()};
}

void Recording::write_csv(std::ostream& out, double from_s, double to_s) const {
  // Formatted into one buffer written in large blocks: std::to_chars with precision 9 gives the
  // same characters as printf's %.9g (the standard defines it so) at a fraction of the cost, and
  // the stream sees a few writes instead of two per value.
  std::string buf;
  for (std::size_t c = 0; c < columns_.size(); ++c) {
    if (c) buf += ',';
    buf += columns_[c];
  }
  buf += '\n';
  const int t_col = column("t");
  constexpr std::size_t kMaxValueChars = 32;  // "-1.23456789e-308" is 16
  constexpr std::size_t kFlushBytes = 1 << 16;
  for (std::size_t r = 0; r < size_; ++r) {
    const auto values = row(r);
    if (t_col >= 0 && (values[t_col] < from_s || values[t_col] > to_s)) continue;
    std::size_t at = buf.size();
    buf.resize(at + values.size() * (kMaxValueChars + 1) + 1);
    for (std::size_t c = 0; c < values.size(); ++c) {
      if (c) buf[at++] = ',';
      const auto res = std::to_chars(buf.data() + at, buf.data() + at + kMaxValueChars, values[c],
                                     std::chars_format::general, 9);
      at = static_cast<std::size_t>(res.ptr - buf.data());
    }
    buf[at++] = '\n';
    buf.resize(at);
    if (buf.size() >= kFlushBytes) {
      out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
      buf.clear();
    }
  }
  out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
}

}  // namespace graspd::engine
