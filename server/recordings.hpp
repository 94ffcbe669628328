// `serve --data-dir DIR`: an MCAP recording per session on disk (engine/recording/recorder.hpp:
// written by a thread of its own, a chunk flushed at least every second, readable after a crash
// up to the last flushed chunk), kept within a total size and an age; and the REST routes that
// list, download and delete them, plus the API specifications the server serves.
#pragma once

#include <boost/beast/http.hpp>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "engine/recording/recorder.hpp"

namespace graspd::server {

struct RecordingOptions {
  std::string data_dir;                      ///< empty: no on-disk recordings
  std::uint64_t max_total_bytes = 1ull << 30;  ///< the folder's recordings at most (oldest deleted first)
  double max_age_s = 7 * 24 * 3600.0;        ///< recordings older than this are deleted
  double flush_period_s = 0.5;               ///< a chunk reaches the OS at least this often
};

/// One file of the data folder.
struct RecordingFile {
  std::string name;        ///< "<session>-<UTC time>.mcap"
  std::string session;     ///< the session id it recorded
  std::uint64_t bytes = 0;
  double age_s = 0;        ///< since its last write
  bool live = false;       ///< still being written
};

/// The data folder: creates the per-session recorders, lists and deletes files, and keeps the
/// folder within its bounds (checked every few seconds on a thread of its own).
class RecordingStore {
 public:
  /// Creates the folder if needed; throws std::runtime_error naming it when it cannot.
  explicit RecordingStore(RecordingOptions options);
  ~RecordingStore();

  /// A recorder for a new session: its file in the folder, the scene and metadata written.
  std::shared_ptr<engine::Recorder> start(const std::string& session_id, const engine::Model& model,
                                          std::vector<std::string> columns, engine::SessionMcapInfo info);
  std::vector<RecordingFile> list();
  /// The file's full path when `name` is one of the folder's recordings, else empty.
  std::string path_of(const std::string& name);
  /// Deletes a finished recording: 0 done, 404 not there, 409 still being written.
  int remove(const std::string& name);
  /// Deletes recordings older than the age bound, then the oldest finished ones until the folder
  /// is within its size; returns the names deleted.
  std::vector<std::string> enforce_bounds();
  const RecordingOptions& options() const { return options_; }

 private:
  bool is_live(const std::string& path);
  RecordingOptions options_;
  std::mutex mu_;
  std::vector<std::weak_ptr<engine::Recorder>> live_;
  std::condition_variable wake_;
  bool stop_ = false;
  std::thread janitor_;
};

/// True when `name` is a plain recording file name (no path: letters, digits, '-', '_', '.').
bool valid_recording_name(const std::string& name);

}  // namespace graspd::server
