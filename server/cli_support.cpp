#include "server/cli_support.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

namespace graspd::server {

const CLI::Validator UnsignedInteger(
    [](std::string& text) -> std::string {
      std::uint64_t value = 0;
      const char* end = text.data() + text.size();
      const auto [ptr, ec] = std::from_chars(text.data(), end, value);
      if (text.empty() || ec != std::errc() || ptr != end)
        return "must be an integer in [0, 18446744073709551615], not '" + text + "'";
      return {};
    },
    "UINT64");

CLI::Validator finite_range(double lo, double hi) {
  char description[96];
  std::snprintf(description, sizeof description, "FINITE in [%g, %g]", lo, hi);
  return CLI::Validator(
      [lo, hi](std::string& text) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        char message[160];
        if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v) || v < lo || v > hi) {
          std::snprintf(message, sizeof message, "must be a finite number in [%g, %g], not '%.40s'", lo, hi, text.c_str());
          return message;
        }
        return {};
      },
      description);
}

void finish_output(std::ofstream& out, const std::string& path, const std::string& what) {
  out.flush();
  const bool ok = static_cast<bool>(out);
  out.close();
  if (!ok || out.fail()) throw std::runtime_error(path + ": cannot write " + what + " (disk full or not writable)");
}

std::string seconds_text(const nlohmann::json& seconds, double resolution_s) {
  if (!seconds.is_number() || seconds.get<double>() < 0 || !std::isfinite(seconds.get<double>())) return "never";
  const int decimals =
      resolution_s > 0 ? std::clamp(static_cast<int>(std::ceil(-std::log10(resolution_s) - 1e-9)), 0, 9) : 3;
  char text[64];
  std::snprintf(text, sizeof text, "%.*f s", decimals, seconds.get<double>());
  return text;
}

void configure_logging(const std::string& level) {
  auto logger = spdlog::stderr_color_mt("graspd");
  logger->set_pattern("%Y-%m-%d %H:%M:%S.%e [%l] %v");
  const auto l = spdlog::level::from_str(level);
  if (l == spdlog::level::off && level != "off") throw std::invalid_argument("--log-level: unknown level '" + level + "'");
  logger->set_level(l);
  logger->flush_on(spdlog::level::warn);
  spdlog::set_default_logger(logger);
}

void log_model_warnings(const engine::Model& model, const std::string& object_in_use) {
  std::string prefix;
  if (const int i = model.object_index(object_in_use); i >= 0) prefix = model.objects[static_cast<std::size_t>(i)].mesh_path;
  for (const std::string& w : model.warnings) {
    const bool relevant = object_in_use.empty() || (!prefix.empty() && w.rfind(prefix, 0) == 0);
    if (relevant) spdlog::warn("{}", w);
    else spdlog::debug("{} (not used by this command)", w);
  }
}

}  // namespace graspd::server
