// The built web client at /, confined to its folder: no `..`, no symlink escape, MIME types.
#pragma once

#include <boost/beast/http.hpp>
#include <string>

namespace graspd::server {

/// MIME type of a file name by its extension.
const char* mime_type(const std::string& path);

struct StaticResult {
  unsigned status = 200;           ///< 200, 400, 403, 404
  std::string body;                ///< the file, or an error JSON
  std::string content_type;
};

/// Resolves the URL path `target` (query stripped, percent-decoded here) under `root`.
StaticResult serve_static(const std::string& root, const std::string& target);

}  // namespace graspd::server
