// graspd: the command line. `run` drives a session headless; `params` and `scenarios` list
// what can be set and run. (`serve` joins when the server exists.)
#include <CLI/CLI.hpp>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <spdlog/spdlog.h>
#include <thread>

#include "engine/driver/plugin.hpp"
#include "engine/driver/simulation.hpp"
#include "engine/grasp/profile.hpp"
#include "engine/loop/runner.hpp"
#include "engine/scenario/scenario.hpp"
#include "server/bench_rt.hpp"
#include "server/cli_support.hpp"
#include "server/recordings_cli.hpp"
#include "server/server.hpp"
#include "server/study.hpp"

namespace {

namespace fs = std::filesystem;
using namespace graspd::engine;

struct RunOptions {
  std::string scenario = "fig12";
  std::string physics = "ode";
  bool realtime = false;
  bool no_realtime = false;  ///< --no-realtime: a paced run keeps ordinary scheduling
  double duration_s = 6.0;
  std::string csv_path, summary_path, object, config, mcap_path;
  std::uint64_t seed = 1;
  LoadLimits limits;
  std::vector<std::string> assignments;
  std::string profile = "graspd";
  std::string driver, driver_config;       ///< --driver NAME|PATH, --driver-config FILE
  std::vector<std::string> plugin_dirs;    ///< --plugin-dir (default: default_plugin_dirs())
};

/// The driver spec of --driver/--driver-config/--plugin-dir ("" or "sim": the simulation).
DriverSpec driver_spec(const std::string& driver, const std::string& config_file, const std::vector<std::string>& dirs) {
  DriverSpec spec;
  if (driver.empty() || driver == "sim") return spec;
  spec.name_or_path = driver;
  spec.plugin_dirs = dirs.empty() ? default_plugin_dirs() : dirs;
  if (!config_file.empty()) spec.config_json = read_text_file(config_file, 1u << 20);  // a driver configuration: at most 1 MiB
  return spec;
}

void ensure_parent(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  if (!parent.empty()) fs::create_directories(parent);
}

/// A paced run: 1 kHz on absolute deadlines by the same runner the server uses. Returns the
/// session (its events taken back from the runner's queue for the summary) and the timing figures.
nlohmann::json run_paced(const std::shared_ptr<const Model>& model, const RunOptions& o, double dt_s,
                         std::unique_ptr<SessionData>& session, std::unique_ptr<SessionRunner>& runner,
                         const SessionData*& data) {
  // Paced at 1 kHz on absolute deadlines by the same runner the server uses.
  const auto ticks = static_cast<std::int64_t>(std::llround(o.duration_s / dt_s));
  RunnerOptions ro;
  ro.realtime = !o.no_realtime;  // SCHED_FIFO and mlockall are tried; a failure is one warning
  runner = std::make_unique<SessionRunner>(model, std::move(session), ro);
  runner->start();
  while (runner->timing().ticks < ticks) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  runner->stop();
  const LoopTiming timing = runner->timing();
  SessionData& d = runner->data_for_tests();
  Event e;  // the runner hands the events to its queue: take them back for the summary
  d.events.clear();
  while (runner->events().try_pop(e)) d.events.push_back(e);
  data = &d;
  const double share = timing.ticks > 0 ? static_cast<double>(timing.missed_ticks) / static_cast<double>(timing.ticks) : 0.0;
  const nlohmann::json realtime = {{"ticks", timing.ticks},
              {"missed_ticks", timing.missed_ticks},
              {"missed_share", share},
              {"max_consecutive_missed", timing.max_consecutive_missed},
              {"lateness_p50_us", timing.lateness_p50_s * 1e6},
              {"lateness_p99_us", timing.lateness_p99_s * 1e6},
              {"lateness_max_us", timing.lateness_max_s * 1e6},
              {"tick_cost_mean_us", timing.tick_cost_mean_s * 1e6}};
  std::printf("realtime: %lld ticks, %lld missed (%.3f%%), longest run %lld, lateness p50 %.1f us, p99 %.1f us, "
              "max %.1f us, tick cost %.1f us\n",
              static_cast<long long>(timing.ticks), static_cast<long long>(timing.missed_ticks), share * 100,
              static_cast<long long>(timing.max_consecutive_missed), timing.lateness_p50_s * 1e6,
              timing.lateness_p99_s * 1e6, timing.lateness_max_s * 1e6, timing.tick_cost_mean_s * 1e6);
  return realtime;
}

/// The safety layer's state and limit hits: into the summary and on stdout.
nlohmann::json safety_summary(const SessionData& d) {
  const SafetyData& sd = d.safety;
  const nlohmann::json j = {{"state", safety_state_name(sd.state)},
                       {"fault", safety_fault_name(sd.fault)},
                       {"trips", sd.trips},
                       {"limit_hits", {{"position", sd.limit_hits[0]}, {"velocity", sd.limit_hits[1]},
                                       {"acceleration", sd.limit_hits[2]}, {"torque", sd.limit_hits[3]}}}};
  std::printf("safety: %s (fault %s), %lld trips, limit hits: position %lld, velocity %lld, acceleration %lld, torque %lld\n",
              safety_state_name(sd.state), safety_fault_name(sd.fault), static_cast<long long>(sd.trips),
              static_cast<long long>(sd.limit_hits[0]), static_cast<long long>(sd.limit_hits[1]),
              static_cast<long long>(sd.limit_hits[2]), static_cast<long long>(sd.limit_hits[3]));
  return j;
}

/// A robot driver's link statistics: into the summary and on stdout.
nlohmann::json driver_summary(const SessionData& d, const std::string& name) {
  const DriverStatistics st = d.hardware_driver->statistics();
  const nlohmann::json j = {{"name", name},        {"commands_sent", st.commands_sent},
                       {"states_received", st.states_received}, {"states_lost", st.states_lost},
                       {"states_out_of_order", st.states_out_of_order}, {"malformed", st.malformed},
                       {"rtt_samples", st.rtt_samples},    {"rtt_p50_us", st.rtt_p50_s * 1e6},
                       {"rtt_p99_us", st.rtt_p99_s * 1e6}, {"rtt_max_us", st.rtt_max_s * 1e6},
                       {"command_to_read_p50_us", st.command_to_read_p50_s * 1e6},
                       {"command_to_read_p99_us", st.command_to_read_p99_s * 1e6}};
  std::printf("driver %s: %lld commands, %lld states (%lld lost, %lld out of order, %lld malformed), "
              "round trip p50 %.1f us, p99 %.1f us, max %.1f us (%lld samples); command to its echo read by the loop "
              "p50 %.1f us, p99 %.1f us\n",
              name.c_str(), static_cast<long long>(st.commands_sent),
              static_cast<long long>(st.states_received), static_cast<long long>(st.states_lost),
              static_cast<long long>(st.states_out_of_order), static_cast<long long>(st.malformed), st.rtt_p50_s * 1e6,
              st.rtt_p99_s * 1e6, st.rtt_max_s * 1e6, static_cast<long long>(st.rtt_samples),
              st.command_to_read_p50_s * 1e6, st.command_to_read_p99_s * 1e6);
  return j;
}

/// The files the run was asked for: --csv, --mcap, --summary.
void write_run_outputs(const Model& model, const RunOptions& o, const SessionData& d, const nlohmann::json& summary) {
  if (!o.csv_path.empty()) {
    ensure_parent(o.csv_path);
    std::ofstream out(o.csv_path);
    if (!out) throw std::runtime_error(o.csv_path + ": cannot write the CSV");
    d.recording.write_csv(out);
    graspd::server::finish_output(out, o.csv_path, "the CSV");
    std::cout << "csv: " << fs::absolute(o.csv_path).string() << '\n';
  }
  if (!o.mcap_path.empty()) {
    ensure_parent(o.mcap_path);
    const std::size_t states = graspd::server::write_run_mcap(model, d, o.mcap_path);
    std::cout << "mcap: " << fs::absolute(o.mcap_path).string() << " (" << states << " states)\n";
  }
  if (!o.summary_path.empty()) {
    ensure_parent(o.summary_path);
    std::ofstream out(o.summary_path);
    if (!out) throw std::runtime_error(o.summary_path + ": cannot write the summary");
    out << summary.dump(2) << '\n';
    graspd::server::finish_output(out, o.summary_path, "the summary");
    std::cout << "summary: " << fs::absolute(o.summary_path).string() << '\n';
  }
}

/// The one line of the run's outcome on stdout; 1 when stdout cannot be written.
int print_run_result(const RunOptions& o, const nlohmann::json& summary, double dt_s) {
  const auto& conv = summary["convergence"];
  std::cout << "scenario " << o.scenario << ", object " << summary["object"].get<std::string>() << ": "
            << (summary["success"].get<bool>() ? "success" : "FAILED") << ", initial convergence "
            << graspd::server::seconds_text(conv["initial_s"], dt_s);
  for (const auto& r : conv["recoveries"])
    std::cout << ", " << r["event"].get<std::string>() << " recovery " << graspd::server::seconds_text(r["recovery_s"], dt_s);
  std::cout << '\n';
  const auto feasibility = summary.find("feasibility");
  if (feasibility != summary.end() && (*feasibility)["refused"].get<bool>())
    std::cout << "refused: " << (*feasibility)["reason"].get<std::string>() << '\n';
  std::cout.flush();
  if (!std::cout) {
    spdlog::error("graspd run: cannot write to the standard output");
    return 1;
  }
  return 0;
}

int run(const RunOptions& o) {
  if (o.physics != "none" && o.physics != "ode") {
    spdlog::error("graspd run: --physics must be 'ode' (the ODE world, default) or 'none' (the hand follows the plan)");
    return 2;
  }
  if (!(o.duration_s > 0.0) || o.duration_s > 3600.0) {
    spdlog::error("graspd run: --duration must be in (0, 3600] s");
    return 2;
  }
  const std::string config = o.config.empty() ? default_config_path() : o.config;
  auto model = load_model_with_object(config, o.object, o.limits);
  graspd::server::log_model_warnings(*model, model->default_object);
  Params params = model->defaults;
  apply_profile(params, o.profile);  // --profile paper: every departure off; --set overrides it
  for (const std::string& a : o.assignments) apply_assignment(params, a);
  const SessionSetup setup =
      make_setup(*model, o.scenario, params, model->object_index(model->default_object), o.seed, o.duration_s,
                 o.physics == "ode");
  const DriverSpec spec = driver_spec(o.driver, o.driver_config, o.plugin_dirs);
  std::unique_ptr<SessionData> session;
  if (!spec.name_or_path.empty()) {
    if (o.physics != "ode") throw std::runtime_error("--driver needs --physics ode (a physical session)");
    const SafetyConfig safety = safety_config_from_json(spec.config_json);
    auto driver = load_driver_shared(spec, driver_info_for(*model, params.dt_s));
    session = make_session(*model, setup, 0, std::move(driver), safety);
  } else {
    session = make_session(*model, setup);
  }
  const bool realtime_run = o.realtime || session->hardware();  // a robot runs in real time
  nlohmann::json realtime;
  std::unique_ptr<SessionRunner> runner;
  const SessionData* data = session.get();
  if (realtime_run) realtime = run_paced(model, o, params.dt_s, session, runner, data);
  else run_to_end(*model, *session);

  nlohmann::json summary = run_summary(*model, *data);
  if (!realtime.is_null()) summary["realtime"] = realtime;
  if (data->physics) summary["safety"] = safety_summary(*data);
  if (data->hardware()) summary["driver"] = driver_summary(*data, spec.name_or_path);
  write_run_outputs(*model, o, *data, summary);
  return print_run_result(o, summary, params.dt_s);
}


/// `graspd run`: its options into `o`.
/// The loaders' limits, the same for `run` and `serve`.
void add_load_limit_options(CLI::App& cmd, graspd::engine::LoadLimits& limits) {
  cmd.add_option("--max-file-bytes", limits.max_file_bytes, "largest file any loader reads (config, hand, URDF, mesh)")
      ->capture_default_str()->check(CLI::Range(std::uint64_t{1024}, std::uint64_t{1} << 32));
  cmd.add_option("--mesh-import-seconds", limits.mesh_import.max_seconds,
                 "time assimp may take to read one mesh file (in a child process, stopped after it)")
      ->capture_default_str()->check(graspd::server::finite_range(0.1, 600));
}

CLI::App* add_run_command(CLI::App& app, RunOptions& o) {
  CLI::App* run_cmd = app.add_subcommand("run", "run a scenario headless, as fast as it can (deterministic)");
  run_cmd->add_option("--scenario", o.scenario, "scenario name (graspd scenarios)")->capture_default_str();
  run_cmd->add_option("--physics", o.physics, "ode: the physical world; none: the hand follows the plan exactly, the object a script")
      ->capture_default_str();
  run_cmd->add_flag("--realtime", o.realtime,
                    "pace the loop at 1 kHz on absolute deadlines and report missed ticks and lateness (tries SCHED_FIFO and mlockall)");
  run_cmd->add_flag("--no-realtime", o.no_realtime, "a paced run keeps ordinary scheduling (no SCHED_FIFO, no mlockall)");
  run_cmd->add_option("--duration", o.duration_s, "simulated time (s)")->capture_default_str();
  run_cmd->add_option("--csv", o.csv_path, "write the telemetry, one row per 1 ms step");
  run_cmd->add_option("--summary", o.summary_path, "write the summary JSON");
  run_cmd->add_option("--mcap", o.mcap_path, "write an MCAP recording: state per step, events, params, scene, safety (docs/recordings.md)");
  run_cmd->add_option("--object", o.object, "built-in object name or a mesh file (OBJ, STL, PLY, glTF)");
  run_cmd->add_option("--seed", o.seed, "seed of every random source (an integer in [0, 2^64-1])")
      ->capture_default_str()->check(graspd::server::UnsignedInteger);
  add_load_limit_options(*run_cmd, o.limits);
  run_cmd->add_option("--set", o.assignments, "key=value (graspd params lists the keys)");
  run_cmd->add_option("--profile", o.profile, "graspd (default) or paper: Eqns (18)-(29) with every departure off (docs/grasp-math.md)");
  run_cmd->add_option("--config", o.config, "scene configuration (default: assets/config/default.json)");
  run_cmd->add_option("--driver", o.driver, "sim (default), or a robot driver plugin NAME or PATH (implies --realtime)");
  run_cmd->add_option("--driver-config", o.driver_config, "the driver's configuration (JSON; api/driver-udp.md)");
  run_cmd->add_option("--plugin-dir", o.plugin_dirs, "a folder driver plugins load from (repeat; default: $GRASPD_PLUGIN_DIR or the build's)");
  return run_cmd;
}

/// `graspd params`: the scene whose defaults it lists.
CLI::App* add_params_command(CLI::App& app, std::string& params_config) {
  auto* params_cmd = app.add_subcommand("params", "list every --set key with its default, unit and range");
  params_cmd->add_option("--config", params_config, "scene configuration");
  return params_cmd;
}

/// `graspd serve` (server/server.hpp): HTTP and WebSocket on one port.
struct ServeCommand {
  graspd::server::ServeOptions options;
  std::string token, driver, driver_config;
  std::vector<std::string> plugin_dirs;
};

CLI::App* add_serve_command(CLI::App& app, ServeCommand& c) {
  auto& serve_o = c.options;
  auto& serve_token = c.token;
  auto* serve_cmd = app.add_subcommand("serve", "serve live sessions over HTTP and WebSocket");
  serve_cmd->add_option("--host", serve_o.config.host, "address to listen on")->capture_default_str();
  serve_cmd->add_option("--port", serve_o.config.port, "port (0: any free port)")->capture_default_str();
  serve_cmd->add_option("--token", serve_token, "token for control (default: env GRASPD_TOKEN)");
  serve_cmd->add_option("--web", serve_o.config.web_dir, "folder of the built web client, served at /");
  serve_cmd->add_option("--max-sessions", serve_o.config.manager.max_sessions, "sessions at most")
      ->capture_default_str()->check(CLI::Range(1, 256));
  serve_cmd->add_option("--max-connections", serve_o.config.max_connections, "HTTP and WebSocket connections at most (beyond: 503)")
      ->capture_default_str()->check(CLI::Range(1, 4096));
  serve_cmd->add_option("--header-timeout", serve_o.config.header_timeout_s, "seconds for a request's header to arrive")
      ->capture_default_str()->check(graspd::server::finite_range(0.1, 300));
  add_load_limit_options(*serve_cmd, serve_o.limits);
  serve_cmd->add_option("--config", serve_o.scene_config, "scene configuration (default: assets/config/default.json)");
  serve_cmd->add_option("--allow-origin", serve_o.config.allowed_origins,
                        "WebSocket Origin allowed (repeat; default: the server's own)");
  serve_cmd->add_option("--idle-expiry", serve_o.config.manager.idle_expiry_s, "seconds before an idle session is deleted")
      ->capture_default_str()->check(graspd::server::finite_range(1, 7 * 86400.0));
  serve_cmd->add_option("--recording-window", serve_o.config.manager.recording_window_s,
                        "seconds of 1 kHz telemetry kept per session (at most 600: about 0.5 GB per session)")
      ->capture_default_str()->check(graspd::server::finite_range(1, 600));
  // As ros2_control: real-time scheduling and memory locking are tried by default (a failure is a
  // warning): the loops SCHED_FIFO 80, the io threads (publisher, sockets) SCHED_FIFO 10 below them.
  serve_o.config.manager.realtime = true;
  serve_o.config.io_realtime_priority = 10;
  serve_cmd->add_flag("--realtime", serve_o.config.manager.realtime, "try SCHED_FIFO and mlockall for the loops (the default)");
  serve_cmd->add_flag_function(
      "--no-realtime",
      [&serve_o](std::int64_t) {
        serve_o.config.manager.realtime = false;
        serve_o.config.io_realtime_priority = 0;
      },
      "the loops and io threads keep ordinary scheduling (no SCHED_FIFO, no mlockall)");
  serve_cmd->add_option("--workers", serve_o.config.manager.workers,
                        "loop worker threads that step the sessions (0: one per core)")
      ->capture_default_str()->check(CLI::Range(0, 256));
  serve_cmd->add_option("--instance", serve_o.config.manager.instance,
                        "this instance's name, prefixed to its session ids (NAME-s1) for a proxy to route by")
      ->check([](const std::string& v) {
        if (v.size() > 63) return std::string("at most 63 characters (a DNS label, as a pod name)");
        for (char ch : v)
          if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '-') return std::string("letters, digits and - only");
        return std::string();
      });
  serve_cmd->add_flag_function(
      "--no-measured-admission", [&serve_o](std::int64_t) { serve_o.config.manager.measured_admission = false; },
      "admit sessions up to --max-sessions (and --capacity) whatever the loops' measured load and missed ticks "
      "(soaks and tests on a shared machine)");
  auto& rec = serve_o.config.manager.recordings;  // docs/recordings.md
  serve_cmd->add_option("--data-dir", rec.data_dir, "write an MCAP recording of every session into this folder");
  serve_cmd->add_option_function<double>(
      "--data-max-mb", [&rec](double mb) { rec.max_total_bytes = static_cast<std::uint64_t>(mb * 1048576.0); },
      "the folder's recordings at most (MiB; the oldest finished ones are deleted; default 1024)")
      ->check(CLI::Range(1.0, 1e7));
  serve_cmd->add_option("--data-max-age", rec.max_age_s, "seconds a finished recording is kept")
      ->capture_default_str()->check(CLI::Range(1.0, 1e9));
  serve_cmd->add_flag_function(
      "--realtime-io", [&serve_o](std::int64_t) { serve_o.config.io_realtime_priority = 10; },
      "run the io threads (publisher, sockets) SCHED_FIFO, at priority 10 below the loops' 80 (the default)");
  serve_cmd->add_option("--capacity", serve_o.capacity_file,
                        "a `graspd bench-rt --find-max --json FILE` result: admit at most its max_sessions")
      ->check(CLI::ExistingFile);
  serve_cmd->add_option("--driver", c.driver, "sim (default), or a robot driver plugin NAME or PATH for physical sessions");
  serve_cmd->add_option("--driver-config", c.driver_config, "the driver's configuration (JSON; api/driver-udp.md)");
  serve_cmd->add_option("--plugin-dir", c.plugin_dirs, "a folder driver plugins load from (repeat)");
  return serve_cmd;
}

int run_serve(ServeCommand& c) {
  if (c.token.empty())
    if (const char* env = std::getenv("GRASPD_TOKEN")) c.token = env;
  c.options.config.token = c.token;
  c.options.config.manager.driver = driver_spec(c.driver, c.driver_config, c.plugin_dirs);
  if (!c.options.config.manager.driver.name_or_path.empty()) {
    safety_config_from_json(c.options.config.manager.driver.config_json);  // a bad configuration fails now
    resolve_driver_plugin(c.options.config.manager.driver.name_or_path, c.options.config.manager.driver.plugin_dirs);
  }
  return graspd::server::serve(c.options);
}

/// `graspd bench-rt` (server/bench_rt.hpp): N paced sessions side by side.
CLI::App* add_bench_command(CLI::App& app, graspd::server::BenchRtCommand& bench_o, std::string& bench_config) {
  auto* bench_cmd = app.add_subcommand("bench-rt", "run N paced 1 kHz sessions side by side and report their timing");
  bench_cmd->add_option("--sessions", bench_o.run.sessions, "sessions side by side")->capture_default_str()
      ->check(CLI::Range(1, 256));
  bench_cmd->add_option("--duration", bench_o.run.duration_s, "wall time of each run (s)")->capture_default_str()
      ->check(CLI::Range(0.5, 3600.0));
  bench_cmd->add_option("--scenario", bench_o.run.scenario, "lift or hold (any scenario works)")->capture_default_str();
  bench_cmd->add_flag("--find-max", bench_o.find_max,
                      "search the largest N whose sessions miss at most 0.1 percentage points more than the floor and never more than 5 in a row");
  bench_cmd->add_option("--max", bench_o.max_limit, "largest N --find-max tries")->capture_default_str()
      ->check(CLI::Range(1, 256));
  bench_cmd->add_option("--attempts", bench_o.attempts,
                        "--find-max: runs of a size before it counts as failed (one stall of a shared host fails a run)")
      ->capture_default_str()->check(CLI::Range(1, 10));
  bench_cmd->add_flag("--paused", bench_o.run.paused,
                      "keep the sessions paused: the paced loops and their snapshots only, what the host alone allows");
  bench_cmd->add_flag("--realtime", bench_o.run.realtime, "try SCHED_FIFO and mlockall for the loops (the default)");
  bench_cmd->add_flag_function(
      "--no-realtime", [&bench_o](std::int64_t) { bench_o.run.realtime = false; }, "ordinary scheduling for the loops");
  bench_cmd->add_option("--floor", bench_o.run.floor_sessions,
                        "paused loops on threads of their own beside the stepping sessions: the host's floor")
      ->capture_default_str()->check(CLI::Range(0, 16));
  bench_cmd->add_option("--workers", bench_o.run.workers, "loop worker threads of the pool (0: one per core)")
      ->capture_default_str()->check(CLI::Range(0, 256));
  bench_cmd->add_flag("--threads", bench_o.run.own_threads, "a thread per session instead of the pool (the old runner)");
  bench_cmd->add_option("--json", bench_o.json_path, "write the figures as JSON ('-': stdout)");
  bench_cmd->add_option("--config", bench_config, "scene configuration (default: assets/config/default.json)");
  return bench_cmd;
}

/// `graspd export`: an MCAP recording's state channel as CSV.
CLI::App* add_export_command(CLI::App& app, std::string& export_mcap, std::string& export_csv) {
  auto* export_cmd = app.add_subcommand("export", "write the state channel of an MCAP recording as CSV (for pandas)");
  export_cmd->add_option("file", export_mcap, "the .mcap file (from run --mcap or serve --data-dir)")->required();
  export_cmd->add_option("--csv", export_csv, "the CSV to write ('-': stdout)")->required();
  return export_cmd;
}

/// `graspd params`: every key with its default in the scene, unit, range and meaning.
int print_params(const std::string& params_config) {
  const Params defaults = load_model(params_config.empty() ? default_config_path() : params_config)->defaults;
  std::printf("%-36s %12s  %-6s %-22s %s\n", "key", "default", "unit", "range", "meaning");
  for (const ParamSpec& s : param_specs()) {
    char range[64];
    std::snprintf(range, sizeof range, "[%g, %g]", s.min, s.max);
    std::printf("%-36s %12g  %-6s %-22s %s\n", s.key, defaults.*(s.member), s.unit, range, s.help);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"graspd: sensor-feedback grasping after Namiki and Ishikawa (1996)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("graspd ") + GRASPD_VERSION);
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "diagnostics on stderr at this level and above: trace, debug, info, warn, error, off")
      ->capture_default_str()->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}));
  app.fallthrough();  // --log-level also after the subcommand: graspd serve --log-level debug

  RunOptions o;
  CLI::App* run_cmd = add_run_command(app, o);
  std::string params_config;
  CLI::App* params_cmd = add_params_command(app, params_config);
  app.add_subcommand("scenarios", "list the scenarios");
  ServeCommand serve;
  CLI::App* serve_cmd = add_serve_command(app, serve);
  graspd::server::BenchRtCommand bench_o;
  std::string bench_config;
  CLI::App* bench_cmd = add_bench_command(app, bench_o, bench_config);
  std::string export_mcap, export_csv;
  CLI::App* export_cmd = add_export_command(app, export_mcap, export_csv);
  graspd::server::StudyCommands study_commands;  // graspd study run|collect|slurm|report (server/study.hpp)
  graspd::server::add_study_commands(app, study_commands);

  CLI11_PARSE(app, argc, argv);
  graspd::server::configure_logging(log_level);
  try {
    if (export_cmd->parsed()) return graspd::server::export_mcap_csv(export_mcap, export_csv);

    if (const int rc = graspd::server::dispatch_study(study_commands); rc >= 0) return rc;
    if (run_cmd->parsed()) return run(o);
    if (bench_cmd->parsed())
      return graspd::server::bench_rt(load_model(bench_config.empty() ? default_config_path() : bench_config), bench_o);
    if (serve_cmd->parsed()) return run_serve(serve);
    if (params_cmd->parsed()) return print_params(params_config);
    if (app.got_subcommand("scenarios")) {
      for (const ScenarioInfo& s : scenarios()) std::printf("%-8s %s\n", s.name, s.description);
      return 0;
    }
  } catch (const std::exception& e) {
    spdlog::error("graspd: {}", e.what());
    return 1;
  }
  return 0;
}
