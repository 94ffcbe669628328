#include "engine/loop/recording.hpp"

#include <cassert>
#include <cstdio>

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
  for (std::size_t c = 0; c < columns_.size(); ++c) out << (c ? "," : "") << columns_[c];
  out << '\n';
  const int t_col = column("t");
  char buf[32];
  for (std::size_t r = 0; r < size_; ++r) {
    const auto values = row(r);
    if (t_col >= 0 && (values[t_col] < from_s || values[t_col] > to_s)) continue;
    for (std::size_t c = 0; c < values.size(); ++c) {
      std::snprintf(buf, sizeof buf, "%.9g", values[c]);
      if (c) out << ',';
      out << buf;
    }
    out << '\n';
  }
}

}  // namespace graspd::engine
