// The recording commands of the command line: `graspd run --mcap FILE` (a finished headless run
// as an MCAP file) and `graspd export FILE.mcap --csv OUT` (its state channel as CSV for pandas).
#pragma once

#include <string>

#include "engine/loop/session.hpp"

namespace graspd::server {

/// Writes a finished run (every row of its recording, its events, its parameters, the scene and
/// the safety state) to `path`. Returns the state messages written.
std::size_t write_run_mcap(const engine::Model& model, const engine::SessionData& data, const std::string& path);

/// `graspd export`: the state channel of `mcap_path` as CSV at `csv_path` ("-": stdout).
/// Returns the process exit code; errors name the file.
int export_mcap_csv(const std::string& mcap_path, const std::string& csv_path);

}  // namespace graspd::server
