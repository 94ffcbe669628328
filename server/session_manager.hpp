// The server's sessions: each owns a SessionRunner (its 1 kHz loop thread) and the server-side
// copies of what the loop hands over (the recording window, the event log, the latest
// snapshot), so REST export and late joiners never touch loop data. Admission control refuses
// sessions beyond the configured maximum or the measured capacity of the machine.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <variant>
#include <vector>

#include "engine/driver/plugin.hpp"
#include "engine/loop/runner.hpp"
#include "server/json_codec.hpp"
#include "server/recordings.hpp"

namespace graspd::server {

class WsSession;

struct ManagerOptions {
  std::size_t max_sessions = 4;
  std::size_t max_clients_per_session = 32;
  double recording_window_s = 60.0;
  double idle_expiry_s = 600.0;
  std::size_t event_log_size = 10000;
  bool realtime = false;
  bool measured_admission = true;  ///< false (serve --no-measured-admission): only --max-sessions and --capacity limit
  double max_cpu_load = 0.75;  ///< refuse a session when the loops' estimated share of all cores would exceed this
  /// Step cost (s) of a new session until it has measured its own: measured at startup
  /// (configure_admission), physical and kinematic sessions apart. 0: take the live sessions' largest.
  double physics_tick_cost_s = 0, kinematic_tick_cost_s = 0;
  std::size_t capacity_sessions = 0;  ///< paced sessions the machine holds (bench-rt --find-max); 0: unknown
  double loop_rate_hz = 1000.0;
  std::size_t workers = 0;     ///< loop worker threads stepping the sessions (0: one per core)
  std::string instance;        ///< prefixed to session ids (NAME-s1) so that a proxy can route by it
  std::shared_ptr<engine::LoopPool> pool;  ///< the loop workers; made by SessionManager when null
  engine::DriverSpec driver;   ///< a robot's driver for physical sessions (one at a time); empty name: the simulation
  RecordingOptions recordings;  ///< --data-dir: an MCAP recording per session (server/recordings.hpp)
};

/// Admission figures for `graspd serve`: the free-running step cost of a physical `lift` and a
/// kinematic `fig12` session measured now on this machine (about 0.1 s), and, from a
/// `graspd bench-rt --find-max --json` file when given, the number of paced sessions it holds.
void configure_admission(const engine::Model& model, const std::string& capacity_file, ManagerOptions& options);

/// Microsecond histogram for the snapshot-to-socket-write time (any thread).
class LatencyHistogram {
 public:
  static constexpr std::size_t kBins = 100000;  ///< 1 us bins up to 100 ms
  void add_us(double us);
  double quantile_us(double q) const;
  std::int64_t count() const { return count_.load(std::memory_order_relaxed); }
  void reset();

 private:
  std::unique_ptr<std::atomic<std::uint32_t>[]> bins_ = std::make_unique<std::atomic<std::uint32_t>[]>(kBins + 1);
  std::atomic<std::int64_t> count_{0};
};

class ServerSession {
 public:
  ServerSession(std::string id, std::shared_ptr<const engine::Model> model, std::unique_ptr<engine::SessionData> data,
                const ManagerOptions& options);
  ~ServerSession();

  const std::string id;
  const std::shared_ptr<const engine::Model> model;
  const std::string scenario;  ///< at creation; current_scenario() after resets
  std::string current_scenario();
  const int object;
  const bool physics;  ///< the ODE world and sensors, else the hand follows the plan exactly
  const bool hardware;  ///< on a robot's driver (pause, step, time scale, drag, moves refused)
  const std::string object_name;
  const std::chrono::steady_clock::time_point created;

  /// Moves the loop's new rows, events and snapshot into the server-side copies; returns the
  /// new events (for the publisher). Any thread; serialised inside.
  std::vector<std::pair<std::uint64_t, engine::Event>> pump();
  /// Queues a command for the loop; false when the mailbox is full.
  bool post(const engine::Command& c);
  /// Parses, validates (engine::parse_command with this session's context) and queues one command
  /// message: the one path of REST and the WebSocket. Returns the ack, or the refusal (codes of
  /// parse_command, plus "busy" when the mailbox is full).
  std::variant<nlohmann::json, ApiError> submit(const nlohmann::json& message);
  /// What parse_command knows of this session (its object, physics, the scenarios it may reset to).
  const engine::CommandContext& command_context() const { return command_context_; }

  /// The newest snapshot (a copy).
  engine::Snapshot latest();
  nlohmann::json summary();
  /// GET /sessions/{id}: the summary, parameters, columns, figures and the snapshot, as JSON text.
  std::string inspect();
  /// The recording window as CSV or JSON, rows with t in [from, to].
  std::string export_csv(double from_s, double to_s);
  nlohmann::json export_json(double from_s, double to_s);
  /// For streamed exports: [oldest, end) absolute row numbers of the window now (rows ever
  /// written count from 0), its columns, and up to `max_rows` rows from `next_row` on copied into
  /// `out` (row-major; rows overwritten since are skipped), advancing `next_row`. Returns the rows copied.
  std::pair<std::uint64_t, std::uint64_t> recording_span();
  const std::vector<std::string>& recording_columns() const { return window_.columns(); }
  std::size_t copy_recording_rows(std::uint64_t& next_row, std::uint64_t max_rows, std::vector<double>& out);
  /// The last `seconds` of the recording, every `every`-th row (for hello).
  nlohmann::json history(double seconds, std::size_t every);
  nlohmann::json recent_events(std::size_t n);
  /// Appends to `out` the window's rows written after the first `seen` rows ever, those whose
  /// number is a multiple of `every`; returns the rows written so far (the next `seen`).
  std::uint64_t rows_since(std::uint64_t seen, std::size_t every, std::vector<double>& out);
  const std::vector<std::string>& columns() const { return runner_->columns(); }
  engine::LoopTiming loop_timing() const { return runner_->timing(); }
  /// wall_ns of the loop's newest snapshot (not yet pumped), 0 before the first.
  std::int64_t snapshot_wall_ns() const { return runner_->snapshot_wall_ns(); }
  double tick_cost_mean_s() const { return runner_->tick_cost_mean_s(); }
  /// The loop thread's CPU time over its wall time (share of one core); 0 before 0.2 s.
  double loop_cpu_share() const {
    const double wall = runner_->loop_wall_s();
    return wall >= 0.2 ? runner_->loop_cpu_s() / wall : 0.0;
  }
  /// The session's parameters, from its own data (through the snapshot): waits up to 50 ms for
  /// the loop to apply the parameter changes already posted, so a read after an ack sees them.
  engine::Params params();

  void touch() { last_activity_ns_.store(now_ns()); }
  double idle_s() const;

  // Clients (WebSocket sessions), managed by the ws code.
  bool add_client(const std::shared_ptr<WsSession>& c, std::size_t max_clients);
  void remove_client(const WsSession* c);
  std::vector<std::shared_ptr<WsSession>> clients();
  std::size_t client_count();

  LatencyHistogram publish_latency;  ///< snapshot filled (by the loop) -> telemetry frame written to a socket
  LatencyHistogram pickup_latency;   ///< snapshot taken by the publisher -> telemetry frame written to a socket
  std::atomic<std::uint64_t> telemetry_seq{0};

  static std::int64_t now_ns();
  void stop() { runner_->stop(); }
  /// Feeds the session's on-disk recording from now on (rows, events, parameters, safety).
  void attach_recorder(std::shared_ptr<engine::Recorder> recorder);
  std::shared_ptr<engine::Recorder> recorder();

 private:
  std::unique_ptr<engine::SessionRunner> runner_;
  std::mutex mu_;  // guards everything below (never taken by the loop thread)
  engine::Recording window_;
  std::vector<double> row_;
  std::deque<std::pair<std::uint64_t, engine::Event>> event_log_;
  std::uint64_t event_seq_ = 0;
  std::size_t event_log_size_;
  engine::Snapshot latest_;
  engine::CommandContext command_context_;
  std::atomic<std::uint64_t> params_changes_posted_{0};  // set_params and reset commands in the mailbox or applied
  /// Pumps until the snapshot's params_version counts every change posted (at most 50 ms).
  void await_params_locked(std::unique_lock<std::mutex>& lock);
  std::vector<std::weak_ptr<WsSession>> clients_;
  std::atomic<std::int64_t> last_activity_ns_;
  std::shared_ptr<engine::Recorder> recorder_;  // guarded by mu_; null without --data-dir
  engine::SafetyRecord recorded_safety_;
  std::deque<std::string> pending_params_reasons_;  // guarded by mu_: set_params or reset, as posted
  std::uint64_t recorded_params_version_ = ~std::uint64_t{0};
  void record_params_locked();  // mu_ held: a params record when the loop applied a change
  double recorded_safety_t_s_ = -1;
};

/// Thrown by create() when admission control refuses; `what()` says why.
struct AdmissionError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class SessionManager {
 public:
  SessionManager(std::shared_ptr<const engine::Model> model, ManagerOptions options);
  ~SessionManager();

  /// Creates and starts a session. Throws std::invalid_argument for a bad scenario/params/object
  /// and AdmissionError when refused.
  std::shared_ptr<ServerSession> create(const std::string& scenario, const engine::Params& params,
                                        const std::string& object, bool physics = false);
  std::shared_ptr<ServerSession> find(const std::string& id);
  std::vector<std::shared_ptr<ServerSession>> list();
  bool remove(const std::string& id);
  /// Deletes sessions idle (no clients, no requests) for longer than the expiry; returns their ids.
  std::vector<std::string> expire_idle();
  void stop_all();

  const engine::Model& model() const { return *model_; }
  const std::shared_ptr<const engine::Model>& model_ptr() const { return model_; }
  const ManagerOptions& options() const { return options_; }
  /// The data folder's recordings; null without --data-dir.
  RecordingStore* recordings() { return recordings_.get(); }
  /// Why a new session would be refused now ("" when one fits): readiness for a load balancer.
  std::string refusal(bool physics);

 private:
  std::shared_ptr<const engine::Model> model_;
  ManagerOptions options_;
  std::unique_ptr<RecordingStore> recordings_;
  std::mutex mu_;
  std::string refusal_locked(bool physics);  // mu_ held
  std::map<std::string, std::shared_ptr<ServerSession>> sessions_;
  std::uint64_t next_id_ = 1;
};

}  // namespace graspd::server
