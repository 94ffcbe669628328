// A graspd session as an MCAP file: JSON-encoded channels with JSON schemas.
//   /graspd/state   one message per 1 kHz tick, its fields the recording schema's columns
//   /graspd/events  every event of the session (touch, push, fault, ...)
//   /graspd/params  every parameter at the start and after each change
//   /graspd/scene   the hand and object description (the scene the web client gets)
//   /graspd/safety  the safety layer's state, at the start and on every change
// plus the robot's URDF and the mesh files as attachments and a "graspd" metadata record
// (scenario, object, seed, physics). Log times are ns: the session's time plus `time_base_ns`,
// kept increasing across resets (a reset restarts the session's clock at 0).
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "engine/loop/session.hpp"
#include "engine/recording/mcap_writer.hpp"

namespace graspd::engine {

/// The safety layer's state as recorded (codes as the engine's enums).
struct SafetyRecord {
  bool driver_present = false, driver_hardware = false;
  SafetyState state = SafetyState::Unconfigured;
  SafetyFault fault = SafetyFault::None;
  std::int64_t trips = 0;
  std::array<std::int64_t, kLimitKindCount> limit_hits{};
  int watchdog_bad_cycles = 0;
  bool operator==(const SafetyRecord&) const = default;
};

/// What the file says about the session (metadata and the scene).
struct SessionMcapInfo {
  std::string scenario, object;
  std::string scene_json;   ///< the hand and object description (server/json_codec scene_json)
  std::uint64_t seed = 1;
  bool physics = false;
  std::uint64_t time_base_ns = 0;  ///< added to every log time (Unix time of the start in `serve`, 0 in `run`)
  std::map<std::string, std::string> extra_metadata;
};

class SessionMcap {
 public:
  /// Creates `path` and writes the schemas, channels, metadata, attachments and the scene.
  SessionMcap(const std::string& path, const Model& model, std::vector<std::string> columns, SessionMcapInfo info,
              McapWriterOptions options = {});

  /// One state message from a recording row (columns() values; "t" is the session time, s).
  void write_row(std::span<const double> row);
  void write_event(const Event& event, std::uint64_t seq);
  /// Every parameter; `reason` "initial", "set_params" or "reset".
  void write_params(double t_s, const Params& params, const std::string& reason);
  void write_safety(double t_s, const SafetyRecord& safety);

  void flush() { writer_.flush(); }
  void close() { writer_.close(); }
  const McapWriter& writer() const { return writer_; }
  const std::vector<std::string>& columns() const { return columns_; }
  std::uint64_t state_messages() const { return state_seq_; }

 private:
  std::uint64_t log_time_ns(double t_s, bool row);
  void write_scene(const Model& model);

  McapWriter writer_;
  std::vector<std::string> columns_;
  std::vector<std::string> field_prefix_;  // ",\"name\":" per column
  SessionMcapInfo info_;
  int t_column_ = -1;
  std::uint16_t state_ = 0, events_ = 0, params_ = 0, scene_ = 0, safety_ = 0;
  std::uint32_t state_seq_ = 0, event_seq_ = 0, params_seq_ = 0, safety_seq_ = 0;
  double last_row_t_s_ = 0, t_offset_s_ = 0;  // newest row's log time (s); offset added after resets
  std::string text_;  // scratch for one message
};

/// The JSON Schema of the state channel for `columns` (every field a number or null, with its
/// unit and description from the recording schema).
std::string state_json_schema(const Model& model, const std::vector<std::string>& columns);

/// Writes the state channel of an MCAP file (`graspd export`) as CSV: the columns of the schema,
/// one row per message (rows of a file cut short: up to the last whole chunk). Returns the rows.
std::size_t export_state_csv(const std::string& mcap_path, std::ostream& out);

}  // namespace graspd::engine
