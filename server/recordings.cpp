#include "server/recordings.hpp"

#include <algorithm>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include "server/api_specs.hpp"
#include "server/recordings_rest.hpp"

namespace graspd::server {

namespace fs = std::filesystem;
namespace http = boost::beast::http;
using nlohmann::json;

bool valid_recording_name(const std::string& name) {
  if (name.empty() || name.size() > 128 || name.front() == '.') return false;
  for (char c : name)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.')) return false;
  return name.size() > 5 && name.compare(name.size() - 5, 5, ".mcap") == 0;
}

RecordingStore::RecordingStore(RecordingOptions options) : options_(std::move(options)) {
  std::error_code ec;
  fs::create_directories(options_.data_dir, ec);
  if (ec || !fs::is_directory(options_.data_dir))
    throw std::runtime_error("--data-dir " + options_.data_dir + ": cannot create the folder (" + ec.message() + ")");
  janitor_ = std::thread([this] {
    std::unique_lock lock(mu_);
    while (!stop_) {
      lock.unlock();
      enforce_bounds();
      lock.lock();
      wake_.wait_for(lock, std::chrono::seconds(5), [this] { return stop_; });
    }
  });
}

RecordingStore::~RecordingStore() {
  {
    std::lock_guard lock(mu_);
    stop_ = true;
  }
  wake_.notify_all();
  janitor_.join();
}

std::shared_ptr<engine::Recorder> RecordingStore::start(const std::string& session_id, const engine::Model& model,
                                                        std::vector<std::string> columns, engine::SessionMcapInfo info) {
  const auto now = std::chrono::system_clock::now();
  const std::time_t t = std::chrono::system_clock::to_time_t(now);
  std::tm utc{};
  gmtime_r(&t, &utc);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y%m%dT%H%M%SZ", &utc);
  std::string name = session_id + "-" + stamp + ".mcap";
  for (int k = 2; fs::exists(fs::path(options_.data_dir) / name); ++k)
    name = session_id + "-" + stamp + "-" + std::to_string(k) + ".mcap";
  info.time_base_ns = static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(now.time_since_epoch()).count());
  info.extra_metadata["session"] = session_id;
  info.extra_metadata["started_utc"] = stamp;
  engine::McapWriterOptions wo;
  wo.zstd_level = 1;  // the writer thread keeps up with 1 kHz JSON states at a few percent of a core
  auto file = std::make_unique<engine::SessionMcap>((fs::path(options_.data_dir) / name).string(), model,
                                                    std::move(columns), std::move(info), wo);
  engine::RecorderOptions ro;
  ro.flush_period_s = options_.flush_period_s;
  ro.max_file_bytes = options_.max_total_bytes;
  auto recorder = std::make_shared<engine::Recorder>(std::move(file), ro);
  std::lock_guard lock(mu_);
  std::erase_if(live_, [](const auto& w) { return w.expired(); });
  live_.push_back(recorder);
  return recorder;
}

bool RecordingStore::is_live(const std::string& path) {
  std::lock_guard lock(mu_);
  for (const auto& w : live_)
    if (auto r = w.lock(); r && r->open() && fs::path(r->path()).filename() == fs::path(path).filename()) return true;
  return false;
}

std::vector<RecordingFile> RecordingStore::list() {
  std::vector<RecordingFile> out;
  std::error_code ec;
  const auto now = fs::file_time_type::clock::now();
  for (const auto& entry : fs::directory_iterator(options_.data_dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (!entry.is_regular_file() || !valid_recording_name(name)) continue;
    RecordingFile f;
    f.name = name;
    f.session = name.substr(0, name.find('-'));
    f.bytes = entry.file_size(ec);
    f.age_s = std::chrono::duration<double>(now - entry.last_write_time(ec)).count();
    f.live = is_live(name);
    out.push_back(std::move(f));
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
  return out;
}

std::string RecordingStore::path_of(const std::string& name) {
  if (!valid_recording_name(name)) return {};
  const fs::path p = fs::path(options_.data_dir) / name;
  return fs::is_regular_file(p) ? p.string() : std::string();
}

int RecordingStore::remove(const std::string& name) {
  const std::string p = path_of(name);
  if (p.empty()) return 404;
  if (is_live(name)) return 409;
  std::error_code ec;
  fs::remove(p, ec);
  return ec ? 404 : 0;
}

std::vector<std::string> RecordingStore::enforce_bounds() {
  std::vector<std::string> removed;
  std::vector<RecordingFile> files = list();
  std::uint64_t total = 0;
  for (const auto& f : files) total += f.bytes;
  // Oldest first (the largest age), finished ones only.
  std::sort(files.begin(), files.end(), [](const auto& a, const auto& b) { return a.age_s > b.age_s; });
  for (const auto& f : files) {
    if (f.live) continue;
    if (f.age_s > options_.max_age_s || total > options_.max_total_bytes) {
      if (remove(f.name) == 0) {
        total -= f.bytes;
        removed.push_back(f.name);
      }
    }
  }
  return removed;
}

// --- REST ------------------------------------------------------------------------------------

namespace {

StringResponse json_reply(const StringRequest& req, unsigned status, const json& body) {
  StringResponse res{static_cast<http::status>(status), req.version()};
  res.set(http::field::server, "graspd");
  res.set(http::field::content_type, "application/json");
  res.set(http::field::cache_control, "no-store");
  res.keep_alive(req.keep_alive());
  res.body() = body.dump();
  res.prepare_payload();
  return res;
}

json file_json(const RecordingFile& f) {
  return {{"name", f.name}, {"session", f.session}, {"bytes", f.bytes}, {"age_s", f.age_s}, {"live", f.live},
          {"url", "/api/v1/recordings/" + f.name}};
}

StringResponse list_reply(const StringRequest& req, RecordingStore& store, const std::string& session) {
  json files = json::array();
  for (const auto& f : store.list())
    if (session.empty() || f.session == session) files.push_back(file_json(f));
  return json_reply(req, 200, {{"data_dir", store.options().data_dir}, {"recordings", files}});
}

StringResponse download_reply(const StringRequest& req, RecordingStore& store, const std::string& name) {
  const std::string path = store.path_of(name);
  if (path.empty()) return error_response(req, 404, "not_found", "no recording '" + name.substr(0, 140) + "'");
  std::ifstream in(path, std::ios::binary);
  std::string body((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  StringResponse res{http::status::ok, req.version()};
  res.set(http::field::server, "graspd");
  res.set(http::field::content_type, "application/x-mcap");
  res.set(http::field::content_disposition, "attachment; filename=\"" + name + "\"");
  res.set(http::field::cache_control, "no-store");
  res.keep_alive(req.keep_alive());
  if (req.method() != http::verb::head) res.body() = std::move(body);
  res.prepare_payload();
  return res;
}

StringResponse spec_reply(const StringRequest& req, const std::string& text) {
  StringResponse res{http::status::ok, req.version()};
  res.set(http::field::server, "graspd");
  res.set(http::field::content_type, "application/yaml");
  res.set(http::field::cache_control, "max-age=60");
  res.keep_alive(req.keep_alive());
  res.body() = text;
  res.prepare_payload();
  return res;
}

}  // namespace

std::optional<StringResponse> handle_recording_routes(ServerContext& ctx, const StringRequest& req, const std::string& p) {
  const auto method = req.method();
  const bool get = method == http::verb::get || method == http::verb::head;
  if (p == "/openapi.yaml" || p == "/asyncapi.yaml") {
    if (!get) return error_response(req, 405, "method_not_allowed", "use GET");
    return spec_reply(req, p == "/openapi.yaml" ? openapi_yaml() : asyncapi_yaml());
  }
  static const std::string all = "/recordings", one = "/recordings/", sessions = "/sessions/", mine = "/recordings";
  const bool is_all = p == all, is_one = p.rfind(one, 0) == 0;
  const bool is_session = p.rfind(sessions, 0) == 0 && p.size() > sessions.size() + mine.size() &&
                          p.compare(p.size() - mine.size(), mine.size(), mine) == 0;
  if (!is_all && !is_one && !is_session) return std::nullopt;
  RecordingStore* store = ctx.sessions.recordings();
  if (!store) return error_response(req, 404, "no_recordings", "the server keeps no recordings (start it with --data-dir DIR)");
  if (is_all) {
    if (!get) return error_response(req, 405, "method_not_allowed", "use GET");
    return list_reply(req, *store, "");
  }
  if (is_session) {
    if (!get) return error_response(req, 405, "method_not_allowed", "use GET");
    const std::string id = p.substr(sessions.size(), p.size() - sessions.size() - mine.size());
    return list_reply(req, *store, id);
  }
  const std::string name = p.substr(one.size());
  if (!valid_recording_name(name))
    return error_response(req, 400, "bad_name", "'" + name.substr(0, 140) + "' is not a recording name (<session>-<time>.mcap)");
  if (get) return download_reply(req, *store, name);
  if (method == http::verb::delete_) {
    const int r = store->remove(name);
    if (r == 404) return error_response(req, 404, "not_found", "no recording '" + name + "'");
    if (r == 409) return error_response(req, 409, "live", "the recording '" + name + "' is still being written (delete its session first)");
    return json_reply(req, 200, {{"deleted", name}});
  }
  return error_response(req, 405, "method_not_allowed", "use GET or DELETE");
}

}  // namespace graspd::server
