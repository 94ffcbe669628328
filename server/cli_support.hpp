// Small pieces of the command line shared by its subcommands: option validators (integers that
// do not wrap, finite ranges), checked output files, the printout of figures and the logging
// setup (spdlog on stderr with a timestamp and a level; machine output stays on stdout).
#pragma once

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>

#include "engine/model/loader.hpp"

namespace graspd::server {

/// Accepts a decimal integer in [0, 2^64-1] only: no sign, no wrap-around ("-1", "1e3" and
/// "99999999999999999999999" are refused with a message).
extern const CLI::Validator UnsignedInteger;

/// Accepts a finite number in [lo, hi] (NaN and infinities are refused, unlike CLI::Range).
CLI::Validator finite_range(double lo, double hi);

/// Flushes and closes `out`; throws naming `path` when anything failed to be written (a full
/// disk, /dev/full).
void finish_output(std::ofstream& out, const std::string& path, const std::string& what);

/// A duration in seconds rounded to the resolution `resolution_s` ("0.834 s"), or "never" for
/// null or a negative value.
std::string seconds_text(const nlohmann::json& seconds, double resolution_s);

/// The default logger: stderr, "2026-12-16 15:36:56.123 [warning] ..." at `level` and above
/// (trace, debug, info, warn, error, critical, off). Throws on an unknown level.
void configure_logging(const std::string& level);

/// The model's load-time warnings: those about `object_in_use` (or all, when it is empty) at warn
/// level, the others (assets this command does not use) at debug level.
void log_model_warnings(const engine::Model& model, const std::string& object_in_use);

}  // namespace graspd::server
