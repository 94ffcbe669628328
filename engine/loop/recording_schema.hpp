// The recording schema: one table of column groups (name, unit, description, how the value is
// read from the session, where it appears in the telemetry frame). The CSV header, the
// recording's rows, the server's history window, the telemetry fields that mirror columns (their
// names and order) and the column list the web client reads from the scene all come from it;
// nothing else lists columns or their offsets.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "engine/loop/session.hpp"

namespace graspd::engine {

/// One column of the recording.
struct ColumnSpec {
  std::string name;         ///< e.g. "l_thumb_pad", "palm_x"
  const char* unit;         ///< SI unit, or "1" for dimensionless, "bool" for 0/1, "enum" for codes
  const char* description;
  std::string telemetry;    ///< JSON pointer of the value in a telemetry frame ("/eps/grasp"), or empty
};

/// How a group of columns repeats.
enum class ColumnRepeat {
  One,             ///< one column, named by the group
  Xyz,             ///< three columns: the group's name + "x", "y", "z"
  PerPad,          ///< one per pad: the group's name + the pad's name
  PerFingerJoint,  ///< one per finger joint: the group's name + the joint's name
  PerEvaluation,   ///< one per evaluation function: kEvaluationNames
};

/// Where a group's values appear in the telemetry frame (server/json_codec.cpp writes them in
/// the schema's order): a member `key` of the frame's object `object` ("" the frame itself,
/// "eps", "pads"); a group of several columns is an array there, a "bool" column true/false. A
/// null key (PerEvaluation only): one member per column, named as the column. A null object: the
/// group is not in telemetry.
struct TelemetryPlace {
  const char* object = nullptr;
  const char* key = nullptr;
};

/// A group of columns and how its values are read from the session after a tick: `write` fills
/// one value per column of the group (per axis, pad, finger joint or evaluation function).
struct ColumnGroup {
  const char* name;
  ColumnRepeat repeat;
  const char* unit;
  const char* description;
  void (*write)(const Model& model, const SessionData& data, std::span<double> out);
  TelemetryPlace telemetry{};
};

/// The groups, in column order.
std::span<const ColumnGroup> recording_groups();

/// How many columns the group has for `model`.
int group_width(const Model& model, const ColumnGroup& group);

/// The columns of the recording for `model`, in order.
std::vector<ColumnSpec> recording_schema(const Model& model);
/// Their names (the CSV header).
std::vector<std::string> recording_column_names(const Model& model);

/// Writes this tick's row (recording_schema(model).size() values). No allocation.
void write_recording_row(const Model& model, const SessionData& data, std::span<double> row);

}  // namespace graspd::engine
