#include "server/static_files.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "server/safe_text.hpp"

namespace graspd::server {
namespace {

namespace fs = std::filesystem;

StaticResult error(unsigned status, const char* code, const std::string& message) {
  return {status, dump_json({{"error", {{"code", code}, {"message", message}}}}), "application/json"};
}

bool percent_decode(const std::string& in, std::string& out) {
  out.clear();
  for (std::size_t i = 0; i < in.size(); ++i) {
    if (in[i] == '%') {
      if (i + 2 >= in.size()) return false;
      const auto hex = [](char c) -> int {
        if (c >= '0' && c <= '9') return c - '0';
        if (c >= 'a' && c <= 'f') return c - 'a' + 10;
        if (c >= 'A' && c <= 'F') return c - 'A' + 10;
        return -1;
      };
      const int hi = hex(in[i + 1]), lo = hex(in[i + 2]);
      if (hi < 0 || lo < 0) return false;
      out.push_back(static_cast<char>(hi * 16 + lo));
      i += 2;
    } else {
      out.push_back(in[i]);
    }
  }
  return true;
}

}  // namespace

const char* mime_type(const std::string& path) {
  const std::string ext = fs::path(path).extension().string();
  if (ext == ".html" || ext == ".htm") return "text/html; charset=utf-8";
  if (ext == ".js" || ext == ".mjs") return "text/javascript; charset=utf-8";
  if (ext == ".css") return "text/css; charset=utf-8";
  if (ext == ".json" || ext == ".map") return "application/json";
  if (ext == ".svg") return "image/svg+xml";
  if (ext == ".png") return "image/png";
  if (ext == ".jpg" || ext == ".jpeg") return "image/jpeg";
  if (ext == ".gif") return "image/gif";
  if (ext == ".ico") return "image/vnd.microsoft.icon";
  if (ext == ".wasm") return "application/wasm";
  if (ext == ".woff2") return "font/woff2";
  if (ext == ".woff") return "font/woff";
  if (ext == ".txt") return "text/plain; charset=utf-8";
  if (ext == ".glb") return "model/gltf-binary";
  if (ext == ".gltf") return "model/gltf+json";
  if (ext == ".stl") return "model/stl";
  if (ext == ".obj") return "model/obj";
  return "application/octet-stream";
}

StaticResult serve_static(const std::string& root, const std::string& target) {
  std::string path = target.substr(0, target.find_first_of("?#"));
  std::string decoded;
  if (!percent_decode(path, decoded)) return error(400, "bad_path", "malformed percent-encoding in the path");
  if (decoded.empty() || decoded[0] != '/') return error(400, "bad_path", "the path must start with /");
  if (decoded.find('\0') != std::string::npos || decoded.find('\\') != std::string::npos)
    return error(400, "bad_path", "the path contains a NUL or a backslash");
  // No `..` segment at all.
  std::stringstream segments(decoded);
  for (std::string seg; std::getline(segments, seg, '/');)
    if (seg == "..") return error(400, "bad_path", "the path contains '..'");
  if (decoded.back() == '/') decoded += "index.html";

  std::error_code ec;
  const fs::path base = fs::canonical(root, ec);
  if (ec) return error(404, "not_found", "no web client is installed");
  const fs::path resolved = fs::weakly_canonical(base / fs::path(decoded.substr(1)), ec);
  if (ec) return error(404, "not_found", "not found: " + printable(decoded));
  // The resolved path (symlinks followed) must stay inside the root.
  const std::string b = base.string(), r = resolved.string();
  if (r.size() < b.size() || r.compare(0, b.size(), b) != 0 || (r.size() > b.size() && r[b.size()] != '/'))
    return error(403, "forbidden", "the path leaves the web folder");
  if (!fs::is_regular_file(resolved, ec)) return error(404, "not_found", "not found: " + printable(decoded));
  const auto size = fs::file_size(resolved, ec);
  if (ec || size > 64u * 1024u * 1024u) return error(403, "forbidden", "file too large to serve");
  std::ifstream in(resolved, std::ios::binary);
  std::string body(static_cast<std::size_t>(size), '\0');
  in.read(body.data(), static_cast<std::streamsize>(size));
  if (!in) return error(404, "not_found", "cannot read " + printable(decoded));
  return {200, std::move(body), mime_type(r)};
}

}  // namespace graspd::server
