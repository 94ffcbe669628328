#include "server/recordings_cli.hpp"

#include <algorithm>
#include <fstream>
#include <iostream>

#include "engine/recording/session_mcap.hpp"
#include "server/json_codec.hpp"

namespace graspd::server {

using namespace graspd::engine;

namespace {

SafetyRecord initial_safety(const SessionData& d) {
  SafetyRecord s;
  s.driver_present = d.physics != nullptr || d.hardware();
  s.driver_hardware = d.hardware();
  return s;
}

}  // namespace

std::size_t write_run_mcap(const Model& model, const SessionData& d, const std::string& path) {
  SessionMcapInfo info;
  info.scenario = d.setup.scenario;
  info.object = model.objects[static_cast<std::size_t>(d.setup.object)].name;
  info.scene_json = scene_json(model, d.setup.object).dump();
  info.seed = d.setup.seed;
  info.physics = d.setup.physics;
  McapWriterOptions options;
  options.chunk_size_bytes = 1u << 20;
  SessionMcap file(path, model, d.recording.columns(), info, options);
  file.write_params(0.0, d.setup.params, "initial");
  SafetyRecord safety = initial_safety(d);
  file.write_safety(0.0, safety);
  // Rows and events merged in time order; the safety state follows its events.
  std::vector<Event> events = d.events;
  std::stable_sort(events.begin(), events.end(), [](const Event& a, const Event& b) { return a.t_s < b.t_s; });
  const int t_col = d.recording.column("t");
  std::size_t next_event = 0;
  auto write_events_until = [&](double t_s) {
    for (; next_event < events.size() && events[next_event].t_s <= t_s; ++next_event) {
      const Event& e = events[next_event];
      file.write_event(e, next_event + 1);
      if (e.type == EventType::SafetyState) {
        safety.state = static_cast<SafetyState>(static_cast<int>(e.values[0]));
        safety.fault = static_cast<SafetyFault>(static_cast<int>(e.values[1]));
        file.write_safety(e.t_s, safety);
      }
    }
  };
  for (std::size_t r = 0; r < d.recording.size(); ++r) {
    const auto row = d.recording.row(r);
    write_events_until(t_col >= 0 ? row[static_cast<std::size_t>(t_col)] : 0.0);
    file.write_row(row);
  }
  write_events_until(1e300);
  // The final state of the safety layer, with its counters.
  if (d.physics || d.hardware()) {
    safety.state = d.safety.state;
    safety.fault = d.safety.fault;
    safety.trips = d.safety.trips;
    safety.limit_hits = d.safety.limit_hits;
    safety.watchdog_bad_cycles = d.safety.bad_cycles;
    file.write_safety(d.t_s, safety);
  }
  file.close();
  return file.state_messages();
}

int export_mcap_csv(const std::string& mcap_path, const std::string& csv_path) {
  try {
    std::size_t rows = 0;
    if (csv_path == "-") {
      rows = export_state_csv(mcap_path, std::cout);
    } else {
      std::ofstream out(csv_path);
      if (!out) throw std::runtime_error(csv_path + ": cannot write the CSV");
      rows = export_state_csv(mcap_path, out);
      std::cout << "csv: " << csv_path << " (" << rows << " rows)\n";
    }
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "graspd export: " << e.what() << '\n';
    return 1;
  }
}

}  // namespace graspd::server
