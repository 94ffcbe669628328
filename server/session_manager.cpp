#include "server/session_manager.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>
#include <thread>

#include "engine/driver/simulation.hpp"
#include "engine/scenario/scenario.hpp"
#include "server/bench_rt.hpp"

namespace graspd::server {

using nlohmann::json;
using namespace graspd::engine;

void LatencyHistogram::add_us(double us) {
  const auto bin = us <= 0 ? 0 : (us >= static_cast<double>(kBins) ? kBins : static_cast<std::size_t>(us));
  bins_[bin].fetch_add(1, std::memory_order_relaxed);
  count_.fetch_add(1, std::memory_order_relaxed);
}

double LatencyHistogram::quantile_us(double q) const {
  const std::int64_t n = count();
  if (n == 0) return 0;
  const auto target = static_cast<std::int64_t>(std::ceil(q * static_cast<double>(n)));
  std::int64_t seen = 0;
  for (std::size_t i = 0; i <= kBins; ++i) {
    seen += bins_[i].load(std::memory_order_relaxed);
    if (seen >= target) return static_cast<double>(i) + 0.5;
  }
  return static_cast<double>(kBins);
}

void LatencyHistogram::reset() {
  for (std::size_t i = 0; i <= kBins; ++i) bins_[i].store(0, std::memory_order_relaxed);
  count_.store(0);
}

std::int64_t ServerSession::now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

ServerSession::ServerSession(std::string id_, std::shared_ptr<const Model> model_, std::unique_ptr<SessionData> data,
                             const ManagerOptions& options)
    : id(std::move(id_)),
      model(std::move(model_)),
      scenario(data->setup.scenario),
      object(data->setup.object),
      physics(data->setup.physics),
      hardware(data->hardware()),
      object_name(model->objects[static_cast<std::size_t>(data->setup.object)].name),
      created(std::chrono::steady_clock::now()),
      event_log_size_(options.event_log_size),
      latest_(make_snapshot(*model)),
      last_activity_ns_(now_ns()) {
  fill_snapshot(*model, *data, latest_);
  command_context_.model = model.get();
  command_context_.object_name = object_name;
  command_context_.physical = physics;
  command_context_.hardware = hardware;
  command_context_.check_scenario = [physical = physics](std::string_view name) -> std::optional<CommandProblem> {
    try {
      session_physics(name, physical);
    } catch (const std::invalid_argument& e) {
      if (!find_scenario(name)) return CommandProblem{"unknown_scenario", e.what()};
      return CommandProblem{"conflict", std::string(e.what()) + " (a session's physics is fixed when it is created)"};
    }
    return std::nullopt;
  };
  const auto rows = static_cast<std::size_t>(std::ceil(options.recording_window_s / data->params.dt_s));
  window_ = Recording(data->recording.columns(), std::max<std::size_t>(rows, 16));
  row_.resize(window_.column_count());
  RunnerOptions ro;
  ro.realtime = options.realtime;
  ro.pool = options.pool;
  ro.expected_cost_s = physics ? options.physics_tick_cost_s : options.kinematic_tick_cost_s;
  runner_ = std::make_unique<SessionRunner>(model, std::move(data), ro);
  runner_->start();
}

ServerSession::~ServerSession() {
  runner_->stop();
  pump();  // the last rows into the recording, which closes with the session
}

void ServerSession::attach_recorder(std::shared_ptr<Recorder> recorder) {
  std::lock_guard lock(mu_);
  recorder_ = std::move(recorder);  // its first params record is written by pump ("initial")
}

std::shared_ptr<Recorder> ServerSession::recorder() {
  std::lock_guard lock(mu_);
  return recorder_;
}

namespace {

SafetyRecord safety_record(const Snapshot& s) {
  SafetyRecord r;
  r.driver_present = s.driver_present;
  r.driver_hardware = s.driver_hardware;
  r.state = s.safety_state;
  r.fault = s.safety_fault;
  r.trips = s.safety_trips;
  r.limit_hits = s.limit_hits;
  r.watchdog_bad_cycles = s.watchdog_bad_cycles;
  return r;
}

}  // namespace

bool ServerSession::post(const Command& c) {
  const bool changes_params = std::holds_alternative<cmd::SetParams>(c) || std::holds_alternative<cmd::Reset>(c);
  // Counted before the push, so that a reader never waits for fewer changes than the loop applies.
  if (changes_params) params_changes_posted_.fetch_add(1);
  if (runner_->post(c)) {
    if (changes_params) {
      std::lock_guard lock(mu_);  // the recording names each change when the loop has applied it (pump)
      if (recorder_ && pending_params_reasons_.size() < 64)
        pending_params_reasons_.push_back(std::holds_alternative<cmd::Reset>(c) ? "reset" : "set_params");
    }
    return true;
  }
  if (changes_params) params_changes_posted_.fetch_sub(1);
  return false;
}

std::variant<json, ApiError> ServerSession::submit(const json& message) {
  auto parsed = parse_command(message, command_context_);
  if (auto* problem = std::get_if<CommandProblem>(&parsed)) return ApiError{problem->code, problem->message};
  const Command& c = std::get<Command>(parsed);
  if (!post(c)) return ApiError{"busy", "the session's command mailbox is full; retry shortly"};
  touch();
  json ack = {{"op", "ack"}, {"command", command_name(c)}};
  if (message.contains("id")) ack["id"] = message["id"];  // a string or an integer (parse_command checked)
  return ack;
}

void ServerSession::await_params_locked(std::unique_lock<std::mutex>& lock) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(50);
  for (;;) {
    if (runner_->snapshots().update()) latest_ = runner_->snapshots().front();
    if (latest_.params_version >= params_changes_posted_.load() || std::chrono::steady_clock::now() > deadline) return;
    lock.unlock();
    std::this_thread::sleep_for(std::chrono::microseconds(200));
    lock.lock();
  }
}

std::string ServerSession::current_scenario() {
  std::unique_lock lock(mu_);
  await_params_locked(lock);
  return std::string(latest_.scenario.data());
}

Params ServerSession::params() {
  std::unique_lock lock(mu_);
  await_params_locked(lock);
  return latest_.params;
}

std::vector<std::pair<std::uint64_t, Event>> ServerSession::pump() {
  std::vector<std::pair<std::uint64_t, Event>> fresh;
  std::lock_guard lock(mu_);
  while (runner_->rows().try_pop(row_.data())) {
    const auto out = window_.append();
    std::copy(row_.begin(), row_.end(), out.begin());
    if (recorder_) recorder_->push_row(row_);
  }
  Event e;
  while (runner_->events().try_pop(e)) {
    fresh.emplace_back(++event_seq_, e);
    event_log_.emplace_back(event_seq_, e);
    if (event_log_.size() > event_log_size_) event_log_.pop_front();
    if (recorder_) recorder_->push_event(e, event_seq_);
  }
  if (runner_->snapshots().update()) latest_ = runner_->snapshots().front();
  if (recorder_) record_params_locked();
  if (recorder_) {
    // The safety state on every change of state, fault or trips, and once a second with its counters.
    const SafetyRecord now = safety_record(latest_);
    if (recorded_safety_t_s_ < 0 || now.state != recorded_safety_.state || now.fault != recorded_safety_.fault ||
        now.trips != recorded_safety_.trips || std::abs(latest_.t_s - recorded_safety_t_s_) >= 1.0) {
      recorder_->push_safety(latest_.t_s, now);
      recorded_safety_ = now;
      recorded_safety_t_s_ = latest_.t_s;
    }
  }
  return fresh;
}

void ServerSession::record_params_locked() {
  constexpr std::uint64_t kNone = ~std::uint64_t{0};
  if (latest_.params_version == kNone || latest_.params_version == recorded_params_version_) return;
  std::string reason = "initial";
  if (recorded_params_version_ != kNone) {
    reason = "changed";
    // One name per change the loop applied since the last record; the last one names the record.
    for (std::uint64_t v = recorded_params_version_; v < latest_.params_version && !pending_params_reasons_.empty(); ++v) {
      reason = pending_params_reasons_.front();
      pending_params_reasons_.pop_front();
    }
  }
  recorder_->push_params(latest_.t_s, latest_.params, std::move(reason));
  recorded_params_version_ = latest_.params_version;
}

Snapshot ServerSession::latest() {
  std::lock_guard lock(mu_);
  return latest_;
}

double ServerSession::idle_s() const { return static_cast<double>(now_ns() - last_activity_ns_.load()) * 1e-9; }

json ServerSession::summary() {
  pump();
  const Snapshot s = latest();
  return {{"id", id},
          {"scenario", current_scenario()},
          {"object", object_name},
          {"physics", physics ? "ode" : "none"},
          {"hardware", hardware},
          {"t_s", s.t_s},
          {"tick", s.tick},
          {"paused", s.paused},
          {"time_scale", s.time_scale},
          {"clients", client_count()},
          {"age_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - created).count()},
          {"idle_s", idle_s()}};
}

std::string ServerSession::inspect() {
  json j = summary();
  json p = json::object();
  const Params values = params();
  for (const ParamSpec& spec : param_specs()) p[spec.key] = values.*(spec.member);
  j["params"] = p;
  j["columns"] = columns();
  {
    std::lock_guard lock(mu_);
    j["recording"] = {{"rows", window_.size()}, {"capacity_rows", window_.capacity()}, {"total_rows", window_.total_rows()}};
  }
  j["publish_latency_us"] = {{"count", publish_latency.count()},
                             {"p50", publish_latency.quantile_us(0.5)},
                             {"p99", publish_latency.quantile_us(0.99)},
                             {"pickup_p50", pickup_latency.quantile_us(0.5)},
                             {"pickup_p99", pickup_latency.quantile_us(0.99)}};
  j["rows_dropped"] = runner_->rows_dropped();
  j["events_dropped"] = runner_->events_dropped();
  j["recent_events"] = recent_events(50);
  return with_raw_member(j, "snapshot", snapshot_text(*model, latest()));
}

std::string ServerSession::export_csv(double from_s, double to_s) {
  pump();
  std::ostringstream out;
  std::lock_guard lock(mu_);
  window_.write_csv(out, from_s, to_s);
  return out.str();
}

json ServerSession::export_json(double from_s, double to_s) {
  pump();
  std::lock_guard lock(mu_);
  json rows = json::array();
  const int t_col = window_.column("t");
  for (std::size_t r = 0; r < window_.size(); ++r) {
    const auto v = window_.row(r);
    if (t_col >= 0 && (v[static_cast<std::size_t>(t_col)] < from_s || v[static_cast<std::size_t>(t_col)] > to_s)) continue;
    json row = json::array();
    for (double x : v) row.push_back(std::isfinite(x) ? json(x) : json(nullptr));
    rows.push_back(std::move(row));
  }
  return {{"columns", window_.columns()}, {"rows", rows}};
}

std::pair<std::uint64_t, std::uint64_t> ServerSession::recording_span() {
  std::lock_guard lock(mu_);
  return {window_.total_rows() - window_.size(), window_.total_rows()};
}

std::size_t ServerSession::copy_recording_rows(std::uint64_t& next_row, std::uint64_t max_rows, std::vector<double>& out) {
  pump();
  std::lock_guard lock(mu_);
  const std::uint64_t oldest = window_.total_rows() - window_.size();
  if (next_row < oldest) next_row = oldest;
  const std::uint64_t available = window_.total_rows() - next_row;
  const auto n = static_cast<std::size_t>(std::min(max_rows, available));
  const std::size_t cols = window_.column_count();
  out.resize(n * cols);
  for (std::size_t r = 0; r < n; ++r) {
    const auto v = window_.row(static_cast<std::size_t>(next_row - oldest) + r);
    std::copy(v.begin(), v.end(), out.begin() + static_cast<std::ptrdiff_t>(r * cols));
  }
  next_row += n;
  return n;
}

json ServerSession::history(double seconds, std::size_t every) {
  std::lock_guard lock(mu_);
  json rows = json::array();
  const int t_col = window_.column("t");
  const std::size_t n = window_.size();
  if (n > 0 && t_col >= 0) {
    const double t_end = window_.at(n - 1, t_col);
    for (std::size_t r = 0; r < n; r += std::max<std::size_t>(every, 1)) {
      if (window_.at(r, t_col) < t_end - seconds) continue;
      json row = json::array();
      for (double x : window_.row(r)) row.push_back(std::isfinite(x) ? json(x) : json(nullptr));
      rows.push_back(std::move(row));
    }
  }
  return {{"columns", window_.columns()}, {"rows", rows}, {"every_ticks", every}, {"seconds", seconds}};
}

std::uint64_t ServerSession::rows_since(std::uint64_t seen, std::size_t every, std::vector<double>& out) {
  std::lock_guard lock(mu_);
  const std::uint64_t total = window_.total_rows(), first = total - window_.size();
  every = std::max<std::size_t>(every, 1);
  for (std::uint64_t g = std::max(seen, first); g < total; ++g) {
    if (g % every != 0) continue;
    const auto row = window_.row(static_cast<std::size_t>(g - first));
    out.insert(out.end(), row.begin(), row.end());
  }
  return total;
}

json ServerSession::recent_events(std::size_t n) {
  std::lock_guard lock(mu_);
  json out = json::array();
  const std::size_t start = event_log_.size() > n ? event_log_.size() - n : 0;
  for (std::size_t i = start; i < event_log_.size(); ++i) out.push_back(event_json(event_log_[i].second, event_log_[i].first));
  return out;
}

bool ServerSession::add_client(const std::shared_ptr<WsSession>& c, std::size_t max_clients) {
  std::lock_guard lock(mu_);
  std::erase_if(clients_, [](const auto& w) { return w.expired(); });
  if (clients_.size() >= max_clients) return false;
  clients_.push_back(c);
  return true;
}

void ServerSession::remove_client(const WsSession* c) {
  std::lock_guard lock(mu_);
  std::erase_if(clients_, [c](const auto& w) {
    auto p = w.lock();
    return !p || p.get() == c;
  });
  touch();
}

std::vector<std::shared_ptr<WsSession>> ServerSession::clients() {
  std::lock_guard lock(mu_);
  std::vector<std::shared_ptr<WsSession>> out;
  for (const auto& w : clients_)
    if (auto p = w.lock()) out.push_back(std::move(p));
  return out;
}

std::size_t ServerSession::client_count() { return clients().size(); }

SessionManager::SessionManager(std::shared_ptr<const Model> model, ManagerOptions options)
    : model_(std::move(model)), options_(std::move(options)) {
  if (!options_.pool) {
    PoolOptions po;
    po.workers = options_.workers;
    po.period_s = 1.0 / options_.loop_rate_hz;
    po.realtime = options_.realtime;
    // serve --no-measured-admission: a worker takes any number of tasks (up to max_tasks_per_worker).
    po.max_busy_share = options_.measured_admission ? options_.max_cpu_load : std::numeric_limits<double>::infinity();
    options_.pool = std::make_shared<LoopPool>(po);
  }
  if (!options_.recordings.data_dir.empty()) recordings_ = std::make_unique<RecordingStore>(options_.recordings);
}

SessionManager::~SessionManager() { stop_all(); }

std::shared_ptr<ServerSession> SessionManager::create(const std::string& scenario, const Params& params,
                                                      const std::string& object, bool physics) {
  const int object_index = model_->object_index(object.empty() ? model_->default_object : object);
  if (object_index < 0) throw std::invalid_argument("object '" + object + "' does not exist in the scene");
  {
    std::lock_guard lock(mu_);
    const std::string why = refusal_locked(physics);
    if (!why.empty()) throw AdmissionError(why);
  }
  const SessionSetup setup = make_setup(*model_, scenario, params, object_index, 1, 3600.0, physics);
  std::unique_ptr<SessionData> data;
  if (physics && !options_.driver.name_or_path.empty()) {
    // One robot: one session drives it at a time.
    for (const auto& s : list())
      if (s->hardware)
        throw AdmissionError("the robot's driver '" + options_.driver.name_or_path + "' is in use by session " + s->id);
    try {
      const SafetyConfig safety = safety_config_from_json(options_.driver.config_json);
      auto driver = load_driver_shared(options_.driver, driver_info_for(*model_, setup.params.dt_s));
      data = make_session(*model_, setup, 64, std::move(driver), safety);
    } catch (const std::runtime_error& e) {
      throw std::invalid_argument(e.what());
    }
  } else {
    data = make_session(*model_, setup, 64);
  }
  std::lock_guard lock(mu_);
  std::string id = std::to_string(next_id_++);
  id.insert(0, 1, 's');
  if (!options_.instance.empty()) id.insert(0, options_.instance + "-");
  auto session = std::make_shared<ServerSession>(id, model_, std::move(data), options_);
  if (recordings_) {
    SessionMcapInfo info;
    info.scenario = scenario;
    info.object = session->object_name;
    info.scene_json = scene_json(*model_, object_index).dump();
    info.physics = physics;
    try {
      session->attach_recorder(recordings_->start(id, *model_, session->columns(), std::move(info)));
    } catch (const std::exception& e) {  // a full or read-only disk: the session runs unrecorded
      std::fprintf(stderr, "warning: session %s is not recorded: %s\n", id.c_str(), e.what());
    }
  }
  sessions_[id] = session;
  return session;
}

std::string SessionManager::refusal(bool physics) {
  std::lock_guard lock(mu_);
  return refusal_locked(physics);
}

std::string SessionManager::refusal_locked(bool physics) {
  if (sessions_.size() >= options_.max_sessions)
    return "the server runs " + std::to_string(sessions_.size()) + " sessions, the maximum (--max-sessions " +
           std::to_string(options_.max_sessions) + "); delete one first";
  if (options_.capacity_sessions > 0 && sessions_.size() >= options_.capacity_sessions)
    return "the machine cannot run another session in real time: it holds " + std::to_string(options_.capacity_sessions) +
           " paced sessions (graspd bench-rt --find-max)";
  // Measured capacity: the loop workers' busy share (each worker thread's CPU time over its wall
  // time, plus the startup step cost of sessions it has not measured yet; CPU time, not wall
  // time, which also counts the time other processes held the core), and the missed ticks.
  double cost = physics ? options_.physics_tick_cost_s : options_.kinematic_tick_cost_s;
  double worst_miss = 0;
  std::string worst;
  for (const auto& [id, s] : sessions_) {
    if (cost <= 0) cost = std::max(cost, s->tick_cost_mean_s());
    const LoopTiming t = s->loop_timing();
    if (t.ticks >= 2000) {
      const double miss = static_cast<double>(t.missed_ticks) / static_cast<double>(t.ticks);
      if (miss > worst_miss) worst_miss = miss, worst = id;
    }
  }
  char buf[320];
  if (!options_.measured_admission) return "";  // only --max-sessions and --capacity limit
  if (!sessions_.empty() && options_.pool->place(cost) < 0) {
    std::string shares;
    for (const WorkerFigures& w : options_.pool->figures())
      shares += (shares.empty() ? "" : ", ") + std::to_string(static_cast<int>(std::lround(w.expected_share * 100))) + "%";
    std::snprintf(buf, sizeof buf,
                  "the machine cannot run another session in real time: every loop worker would be over %.0f%% busy "
                  "(now %s; a session takes %.0f us a tick)",
                  options_.max_cpu_load * 100, shares.c_str(), cost * 1e6);
    return buf;
  }
  if (worst_miss > 0.02) {
    std::snprintf(buf, sizeof buf,
                  "the machine cannot run another session in real time: session %s already misses %.1f%% of its "
                  "1 kHz ticks",
                  worst.c_str(), worst_miss * 100);
    return buf;
  }
  return "";
}

std::shared_ptr<ServerSession> SessionManager::find(const std::string& id) {
  std::lock_guard lock(mu_);
  const auto it = sessions_.find(id);
  return it == sessions_.end() ? nullptr : it->second;
}

std::vector<std::shared_ptr<ServerSession>> SessionManager::list() {
  std::lock_guard lock(mu_);
  std::vector<std::shared_ptr<ServerSession>> out;
  for (const auto& [id, s] : sessions_) out.push_back(s);
  return out;
}

bool SessionManager::remove(const std::string& id) {
  std::shared_ptr<ServerSession> s;
  {
    std::lock_guard lock(mu_);
    const auto it = sessions_.find(id);
    if (it == sessions_.end()) return false;
    s = it->second;
    sessions_.erase(it);
  }
  s->stop();
  return true;
}

std::vector<std::string> SessionManager::expire_idle() {
  std::vector<std::string> ids;
  for (const auto& s : list())
    if (s->client_count() == 0 && s->idle_s() > options_.idle_expiry_s) ids.push_back(s->id);
  for (const auto& id : ids) remove(id);
  return ids;
}

void SessionManager::stop_all() {
  for (const auto& s : list()) s->stop();
}

}  // namespace graspd::server

namespace graspd::server {

void configure_admission(const Model& model, const std::string& capacity_file, ManagerOptions& options) {
  try {
    options.physics_tick_cost_s = measure_tick_cost_s(model, "lift", true, 300, 300);
    options.kinematic_tick_cost_s = measure_tick_cost_s(model, "fig12", false, 100, 300);
  } catch (const std::exception& e) {  // a scene without these scenarios: the live sessions' costs only
    std::fprintf(stderr, "warning: admission: cannot measure the step cost (%s)\n", e.what());
  }
  if (!capacity_file.empty()) {
    std::ifstream in(capacity_file);
    json j;
    try {
      in >> j;
    } catch (const std::exception& e) {
      throw std::runtime_error(capacity_file + ": not a bench-rt JSON (" + e.what() + ")");
    }
    if (!j.contains("max_sessions") || !j["max_sessions"].is_number_unsigned())
      throw std::runtime_error(capacity_file + ": no max_sessions (write it with graspd bench-rt --find-max --json)");
    options.capacity_sessions = j["max_sessions"].get<std::size_t>();
  }
  const double workers = options.workers > 0 ? static_cast<double>(options.workers)
                                             : std::max(1u, std::thread::hardware_concurrency());
  std::printf("graspd serve: admission: step %.1f us (physics lift), %.1f us (kinematic), %g loop workers each at most %.0f%% busy",
              options.physics_tick_cost_s * 1e6, options.kinematic_tick_cost_s * 1e6, workers, options.max_cpu_load * 100);
  if (options.capacity_sessions > 0) std::printf(", at most %zu paced sessions (%s)", options.capacity_sessions, capacity_file.c_str());
  std::printf("\n");
  std::fflush(stdout);
}

}  // namespace graspd::server
