// Studies: a file that names a scenario, hands, objects, seeds and a grid of parameter values;
// its expansion into runs, the split of the runs into shards, and the results table that merges
// what the runs wrote. Pure logic: no processes, no clocks (server/study.cpp runs the runs).
#pragma once

#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace graspd::engine::study {

/// One axis of the grid: a `--set` key and the values it takes (the text each value is passed as).
struct Axis {
  std::string key;
  std::vector<std::string> values;
};

/// A scene configuration the runs use (a hand with its scene); name "default": graspd's default.
struct Hand {
  std::string name;
  std::string config_path;  ///< "" : graspd's default configuration
};

/// Which runs keep their telemetry for the report's example traces.
struct TraceSelection {
  std::vector<std::uint64_t> seeds;  ///< runs with these seeds keep a trace (empty: none)
  double decimate_s = 0.01;          ///< one trace row per this much simulated time
};

/// A parsed study file. Paths inside it are resolved against the file's folder.
struct Study {
  std::string name;
  std::string scenario = "lift";
  std::string physics = "ode";
  double duration_s = 6.0;
  double timeout_s = 300.0;            ///< a run still going after this wall time is killed
  std::vector<Hand> hands;             ///< at least one
  std::vector<std::string> objects;    ///< at least one ("" : the scene's default object)
  std::vector<std::uint64_t> seeds;    ///< at least one
  std::vector<std::pair<std::string, std::string>> fixed;  ///< `set`: every run gets these
  std::vector<Axis> grid;              ///< full factorial over these axes
  std::vector<std::vector<std::pair<std::string, std::string>>> cases;  ///< each case crosses the grid
  TraceSelection traces;
  nlohmann::ordered_json figures = nlohmann::ordered_json::object();  ///< the `figures` section, for the report
  nlohmann::ordered_json source;       ///< the whole file as JSON, keys in file order (the grid's axes keep theirs)
};

/// One run of a study: everything `graspd run` needs, and a stable id made from its inputs.
struct RunSpec {
  std::size_t index = 0;  ///< position in the expansion (hands, objects, cases, grid, seeds)
  std::string id;         ///< "r" + 16 hex digits of a hash of the inputs (independent of order)
  std::string scenario, physics, hand, config_path, object;
  std::uint64_t seed = 1;
  double duration_s = 6.0;
  std::vector<std::pair<std::string, std::string>> params;  ///< fixed, then case, then grid (in file order)
  std::vector<std::pair<std::string, std::string>> varied;  ///< the case and grid keys only (the table's inputs)
  bool keep_trace = false;
};

/// Parses a study from JSON (as read from YAML or JSON). Throws std::invalid_argument naming the
/// field that is wrong (unknown fields too, so that a typo is not silently ignored).
Study parse_study(const nlohmann::ordered_json& source, const std::filesystem::path& base_dir);

/// Reads a study file: YAML (.yaml, .yml) or JSON (.json). Throws std::runtime_error naming the
/// file and the problem.
Study load_study_file(const std::filesystem::path& path);

/// Converts YAML text to JSON (scalars that read as numbers or booleans become those; ~ and
/// null become null). Throws std::invalid_argument with the line of a syntax error.
nlohmann::ordered_json yaml_to_json(const std::string& text);

/// All runs of the study, in a fixed order.
std::vector<RunSpec> expand(const Study& study);

/// A shard "i/N" (0 <= i < N).
struct Shard {
  int index = 0, count = 1;
};
/// Parses "i/N"; throws std::invalid_argument for anything else.
Shard parse_shard(const std::string& text);
/// The runs of `shard`: every N-th run starting at i (so shards get a similar mix of the grid).
std::vector<RunSpec> select_shard(const std::vector<RunSpec>& runs, Shard shard);

/// The arguments of `graspd run` for `run` (after the program name), writing the summary and,
/// when the run keeps a trace, the CSV to the given paths.
std::vector<std::string> run_arguments(const RunSpec& run, const std::string& summary_path,
                                       const std::string& csv_path);

/// The figures of a run's summary JSON as flat columns ("grasp.pushes.0.estimate_recovery_s"):
/// every number, boolean and string under "grasp" and "convergence" (arrays by index); null
/// (a time that never came) stays null.
std::map<std::string, nlohmann::json> flatten_summary(const nlohmann::json& summary);

/// What a run produced. status: "ok", "error" (nonzero exit), "crash" (signal), "timeout".
struct RunResult {
  RunSpec spec;
  std::string status = "ok", error;
  int exit_code = 0;
  double wall_s = 0;
  bool success = false;
  std::map<std::string, nlohmann::json> figures;  ///< flatten_summary of the run's summary
};

/// A result as the JSON of its file (runs/<id>.json), and back. from_json throws
/// std::invalid_argument for a file that is not one.
nlohmann::json result_to_json(const RunResult& r);
RunResult result_from_json(const nlohmann::json& j);

/// Merges results from several places: one per id (a later "ok" replaces an earlier failure;
/// two different ok results of one id throw std::runtime_error), sorted by index then id.
std::vector<RunResult> merge_results(const std::vector<std::vector<RunResult>>& parts);

/// The results table: one row per run. Columns: run_id, index, scenario, hand, object, seed, the
/// varied keys (sorted), status, error, exit_code, success, the figures (sorted), wall_s (last).
void write_results_csv(const std::vector<RunResult>& results, std::ostream& out);

/// Per group of runs that differ only in their seed: runs, successes, failures of the process,
/// success rate and the median of the main recovery and estimate-error figures.
nlohmann::json summarise(const std::vector<RunResult>& results);
/// The same as CSV, one row per group.
void write_summary_csv(const nlohmann::json& summary, std::ostream& out);

/// Quotes a CSV field when it needs it (RFC 4180).
std::string csv_field(const std::string& text);
/// Splits one CSV record (RFC 4180 quoting; the record holds no newline inside quotes).
std::vector<std::string> csv_split(const std::string& line);

/// Reads a run's CSV (the recording) and keeps `columns` (plus t), one row per `step_s`.
/// Missing columns are left out. Throws std::runtime_error when there is no t column.
std::string decimate_trace(std::istream& csv, const std::vector<std::string>& columns, double step_s);

}  // namespace graspd::engine::study
