// An on-disk recording written by a thread of its own: the server hands it rows, events,
// parameters and the safety state (copies of what the loop already handed over: the loop never
// waits on it) through a bounded queue; the thread formats them into a SessionMcap and flushes a
// whole chunk every `flush_period_s`, so a crash or `kill -9` loses at most that much.
#pragma once

#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "engine/recording/session_mcap.hpp"

namespace graspd::engine {

struct RecorderOptions {
  double flush_period_s = 0.5;              ///< a chunk reaches the OS at least this often
  std::size_t max_queued_rows = 30000;      ///< rows waiting beyond this are dropped (and counted)
  std::uint64_t max_file_bytes = 0;         ///< > 0: the file is closed (with its summary) once this large
};

class Recorder {
 public:
  /// Takes the file over and starts the writer thread.
  Recorder(std::unique_ptr<SessionMcap> file, RecorderOptions options = {});
  /// Writes what is queued, closes the file (summary, footer) and joins the thread.
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  // Any thread; never blocks on I/O (a short lock on the queue).
  void push_row(std::span<const double> row);
  void push_event(const Event& event, std::uint64_t seq);
  void push_params(double t_s, const Params& params, std::string reason);
  void push_safety(double t_s, const SafetyRecord& safety);

  /// Writes what is queued, closes the file and stops; later pushes are ignored.
  void close();

  const std::string& path() const { return path_; }
  bool open() const { return !closed_.load(); }
  std::uint64_t bytes_written() const { return bytes_.load(); }
  std::uint64_t rows_written() const { return rows_written_.load(); }
  std::uint64_t rows_dropped() const { return rows_dropped_.load(); }
  /// Set when the file was closed for reaching max_file_bytes.
  bool closed_for_size() const { return closed_for_size_.load(); }

 private:
  enum class Kind : std::uint8_t { Row, Event, Params, Safety };
  struct Item {
    Kind kind = Kind::Row;
    double t_s = 0;
    std::size_t row_offset = 0;  // into rows_
    Event event;
    std::uint64_t seq = 0;
    std::shared_ptr<const Params> params;
    std::string reason;
    SafetyRecord safety;
  };
  void run();
  bool write(const std::vector<Item>& items, const std::vector<double>& rows);  ///< true: past max_file_bytes

  std::unique_ptr<SessionMcap> file_;
  const RecorderOptions options_;
  const std::string path_;
  const std::size_t columns_;
  std::mutex mu_;
  std::condition_variable wake_;
  std::vector<Item> items_;      // guarded by mu_
  std::vector<double> rows_;     // guarded by mu_
  std::size_t queued_rows_ = 0;  // guarded by mu_
  bool stop_ = false;            // guarded by mu_
  std::atomic<bool> closed_{false}, closed_for_size_{false};
  std::atomic<std::uint64_t> bytes_{0}, rows_written_{0}, rows_dropped_{0};
  std::thread thread_;
};

}  // namespace graspd::engine
