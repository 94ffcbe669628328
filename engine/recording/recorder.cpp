#include "engine/recording/recorder.hpp"

#include <chrono>
#include <cstdio>

namespace graspd::engine {

Recorder::Recorder(std::unique_ptr<SessionMcap> file, RecorderOptions options)
    : file_(std::move(file)),
      options_(options),
      path_(file_->writer().path()),
      columns_(file_->columns().size()) {
  bytes_ = file_->writer().stats().bytes_written;
  thread_ = std::thread([this] { run(); });
}

Recorder::~Recorder() { close(); }

void Recorder::push_row(std::span<const double> row) {
  std::lock_guard lock(mu_);
  if (stop_) return;
  if (queued_rows_ >= options_.max_queued_rows) {
    ++rows_dropped_;
    return;
  }
  Item item;
  item.row_offset = rows_.size();
  rows_.insert(rows_.end(), row.begin(), row.begin() + static_cast<std::ptrdiff_t>(std::min(row.size(), columns_)));
  rows_.resize(item.row_offset + columns_, 0.0);
  ++queued_rows_;
  items_.push_back(std::move(item));
}

void Recorder::push_event(const Event& event, std::uint64_t seq) {
  std::lock_guard lock(mu_);
  if (stop_) return;
  Item item;
  item.kind = Kind::Event;
  item.event = event;
  item.seq = seq;
  items_.push_back(std::move(item));
}

void Recorder::push_params(double t_s, const Params& params, std::string reason) {
  std::lock_guard lock(mu_);
  if (stop_) return;
  Item item;
  item.kind = Kind::Params;
  item.t_s = t_s;
  item.params = std::make_shared<const Params>(params);
  item.reason = std::move(reason);
  items_.push_back(std::move(item));
}

void Recorder::push_safety(double t_s, const SafetyRecord& safety) {
  std::lock_guard lock(mu_);
  if (stop_) return;
  Item item;
  item.kind = Kind::Safety;
  item.t_s = t_s;
  item.safety = safety;
  items_.push_back(std::move(item));
}

void Recorder::close() {
  {
    std::lock_guard lock(mu_);
    stop_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

bool Recorder::write(const std::vector<Item>& items, const std::vector<double>& rows) {
  // With a size bound the file is flushed (its chunk closed and compressed) every kBoundCheckRows
  // rows, so that a batch of one flush period cannot carry it far past the bound.
  constexpr std::uint64_t kBoundCheckRows = 256;
  for (const Item& item : items) {
    switch (item.kind) {
      case Kind::Row:
        file_->write_row({rows.data() + item.row_offset, columns_});
        ++rows_written_;
        if (options_.max_file_bytes > 0 && rows_written_ % kBoundCheckRows == 0) {
          file_->flush();
          if (file_->writer().stats().bytes_written >= options_.max_file_bytes) return true;
        }
        break;
      case Kind::Event: file_->write_event(item.event, item.seq); break;
      case Kind::Params: file_->write_params(item.t_s, *item.params, item.reason); break;
      case Kind::Safety: file_->write_safety(item.t_s, item.safety); break;
    }
  }
  return false;
}

void Recorder::run() {
  using clock = std::chrono::steady_clock;
  const auto period = std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(options_.flush_period_s));
  auto next_flush = clock::now() + period;
  std::vector<Item> items;
  std::vector<double> rows;
  bool stopping = false;
  while (!stopping) {
    {
      std::unique_lock lock(mu_);
      wake_.wait_until(lock, next_flush, [this] { return stop_; });
      stopping = stop_;
      items.swap(items_);
      rows.swap(rows_);
      queued_rows_ = 0;
    }
    try {
      const bool over_bound = write(items, rows);
      if (stopping) {
        file_->close();
      } else if (clock::now() >= next_flush) {
        file_->flush();
        next_flush = clock::now() + period;
      }
      bytes_ = file_->writer().stats().bytes_written;
      if (!stopping && options_.max_file_bytes > 0 && (over_bound || bytes_.load() >= options_.max_file_bytes)) {
        file_->close();
        bytes_ = file_->writer().stats().bytes_written;
        closed_for_size_ = true;
        std::lock_guard lock(mu_);
        stop_ = stopping = true;
      }
    } catch (const std::exception& e) {  // a full disk: the recording ends, the session goes on
      std::fprintf(stderr, "warning: recording %s stopped: %s\n", path_.c_str(), e.what());
      std::lock_guard lock(mu_);
      stop_ = stopping = true;
    }
    items.clear();
    rows.clear();
  }
  closed_ = true;
}

}  // namespace graspd::engine
