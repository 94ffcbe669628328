// Text from the network echoed back safely: error messages quote paths, ids and headers that a
// client sent, and those bytes need not be UTF-8 (nlohmann's dump() throws type_error.316 on
// them). Everything the server turns into JSON or a close reason goes through these.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

namespace graspd::server {

/// `text` as valid UTF-8 of at most `max_bytes` bytes: each byte that is not part of a valid
/// UTF-8 sequence becomes the four characters "\xNN", control characters become "\xNN" too, and a
/// cut never splits a character (an ellipsis "..." marks one).
std::string printable(std::string_view text, std::size_t max_bytes = 200);

/// `j.dump()` that never throws on invalid UTF-8 in strings (replaced by U+FFFD).
std::string dump_json(const nlohmann::json& j, int indent = -1);

/// True when `text` is valid UTF-8 (no overlongs, no surrogates, at most U+10FFFF).
bool is_valid_utf8(std::string_view text);

}  // namespace graspd::server
