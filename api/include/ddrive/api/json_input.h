// Parsing of request bodies: strict JSON with a nesting limit and errors that name the field.
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

namespace ddrive::api {

inline constexpr std::size_t kMaxJsonDepth = 64;

// Parses a JSON document without recursion beyond `max_depth` levels (nlohmann-json copies and
// destroys recursively, so a deeper document is never built).
// @throws ApiError 400 for malformed JSON or nesting deeper than `max_depth`.
// @throws ApiError 422 naming the field for NaN, Infinity, a number out of double's range
//         (1e309) or a duplicate key.
nlohmann::json parse_json(std::string_view text, std::size_t max_depth = kMaxJsonDepth);

// RFC 6901's escaping of one JSON pointer reference token: "~" -> "~0", "/" -> "~1".
std::string escape_pointer_token(std::string_view key);

// Appends `text` as a JSON string literal (quoted, escaped). Invalid UTF-8 becomes U+FFFD.
void append_json_string(std::string& out, std::string_view text);
// The same for an optional text: null when absent.
void append_json_string_or_null(std::string& out, const std::optional<std::string>& text);

// Appends `value` as the shortest JSON number that reads back to it; a non-finite value (never
// meant to be sent) is written as 0 rather than as invalid JSON.
void append_json_number(std::string& out, double value);

// Serializes a json value compactly; invalid UTF-8 in strings becomes U+FFFD (never throws
// for that reason).
std::string dump(const nlohmann::json& value);

}  // namespace ddrive::api
