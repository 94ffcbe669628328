// The recording: fixed columns, one row per tick, in a preallocated ring (no allocation per row).
#pragma once

#include <cstddef>
#include <ostream>
#include <span>
#include <string>
#include <vector>

namespace graspd::engine {

class Recording {
 public:
  Recording() = default;
  /// Columns and the number of rows kept (the oldest rows are overwritten when full).
  Recording(std::vector<std::string> columns, std::size_t capacity_rows);

  const std::vector<std::string>& columns() const { return columns_; }
  std::size_t column_count() const { return columns_.size(); }
  std::size_t size() const { return size_; }
  std::size_t capacity() const { return capacity_; }
  std::size_t total_rows() const { return total_; }  ///< rows ever written
  int column(const std::string& name) const;          ///< -1 when absent

  /// Space for the next row (column_count() values), to be filled by the caller.
  std::span<double> append();
  /// Row i, 0 the oldest kept.
  std::span<const double> row(std::size_t i) const;
  double at(std::size_t row_index, int column) const { return row(row_index)[static_cast<std::size_t>(column)]; }

  /// CSV with a header line; rows with t in [from_s, to_s] (column "t").
  void write_csv(std::ostream& out, double from_s = -1e300, double to_s = 1e300) const;

 private:
  std::vector<std::string> columns_;
  std::vector<double> values_;
  std::size_t capacity_ = 0, size_ = 0, head_ = 0, total_ = 0;
};

}  // namespace graspd::engine
