// The HTTP request path without sockets: bytes through Beast's parser, the refusals, REST and the
// static client (answer_bytes). Every answer has a status in 100..599 and, when JSON, a body that
// is valid UTF-8 and parses.
#include <fstream>
#include <nlohmann/json.hpp>

#include "engine/model/model.hpp"
#include "server/context.hpp"
#include "server/http_request.hpp"
#include "server/safe_text.hpp"
#include "tests/fuzz/fuzz_target.hpp"

namespace {
graspd::server::ServerContext& context() {
  static graspd::server::ServerContext* ctx = [] {
    graspd::server::ServerConfig c;
    c.token = "fuzz-token";
    c.manager.max_sessions = 0;  // POST /sessions is refused (no loop threads while fuzzing)
    const auto web = graspd::fuzz::work_dir() / "web";
    std::filesystem::create_directories(web / "assets");
    std::ofstream(web / "index.html") << "<!doctype html><title>graspd</title>";
    std::ofstream(web / "assets" / "app.js") << "console.log(1);";
    c.web_dir = web.string();
    return new graspd::server::ServerContext(c, graspd::engine::load_model(GRASPD_FUZZ_SCENE));
  }();
  return *ctx;
}
}  // namespace

GRASPD_FUZZ_TARGET(http_request) {
  using namespace graspd::server;
  const StringResponse res =
      answer_bytes(context(), std::string_view(reinterpret_cast<const char*>(data), size));
  graspd::fuzz::require(res.result_int() >= 100 && res.result_int() <= 599, "a status outside 100..599");
  const auto type = res.find(boost::beast::http::field::content_type);
  if (type != res.end() && type->value() == "application/json" && !res.body().empty()) {
    graspd::fuzz::require(is_valid_utf8(res.body()), "a JSON answer is not valid UTF-8");
    graspd::fuzz::require(!nlohmann::json::parse(res.body(), nullptr, false).is_discarded(), "a JSON answer does not parse");
  }
  return 0;
}
