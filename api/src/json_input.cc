#include "ddrive/api/json_input.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <string>
#include <vector>

#include "ddrive/api/problem.h"

namespace ddrive::api {

std::string escape_pointer_token(std::string_view key) {
  std::string out;
  out.reserve(key.size());
  for (const char c : key) {
    if (c == '~') {
      out += "~0";
    } else if (c == '/') {
      out += "~1";
    } else {
      out += c;
    }
  }
  return out;
}

namespace {

using nlohmann::json;

// Builds the document like nlohmann's own DOM parser, but refuses depth beyond the limit
// before building it, and remembers where it is so errors can name the field.
class BoundedDomBuilder final : public nlohmann::json_sax<json> {
 public:
  explicit BoundedDomBuilder(std::size_t max_depth) : max_depth_(max_depth) {}

  bool null() override { return add(json(nullptr)); }
  bool boolean(bool value) override { return add(json(value)); }
  bool number_integer(number_integer_t value) override { return add(json(value)); }
  bool number_unsigned(number_unsigned_t value) override { return add(json(value)); }
  bool number_float(number_float_t value, const string_t& /*text*/) override {
    if (!std::isfinite(value)) {
      fail(422, "not a finite number (out of the range of a double)", current_pointer());
      return false;
    }
    return add(json(value));
  }
  bool string(string_t& value) override { return add(json(std::move(value))); }
  bool binary(binary_t& /*value*/) override { return add(json(nullptr)); }

  bool start_object(std::size_t /*elements*/) override { return open(json::object()); }
  bool key(string_t& name) override {
    json& object = *stack_.back();
    if (object.contains(name)) {
      fail(422, "duplicate field", current_pointer_with(name));
      return false;
    }
    slot_ = &object[name];
    keys_.back() = name;
    return true;
  }
  bool end_object() override { return close(); }
  bool start_array(std::size_t /*elements*/) override { return open(json::array()); }
  bool end_array() override { return close(); }

  bool parse_error(std::size_t position, const std::string& last_token,
                   const nlohmann::detail::exception& error) override {
    error_position_ = position;
    error_token_ = last_token;
    if (status_ == 0 && error.id == 406) {
      // A number beyond double's range (1e309): a value, not a syntax error.
      fail(422, "not a finite number (out of the range of a double)", current_pointer());
    } else if (status_ == 0) {
      status_ = 400;
      detail_ = error.what();
    }
    return false;
  }

  json take() { return std::move(root_); }
  int status() const { return status_; }
  const std::string& detail() const { return detail_; }
  const std::string& pointer() const { return pointer_; }
  std::size_t error_position() const { return error_position_; }
  const std::string& error_token() const { return error_token_; }

  // The pointer of the value being read when the parser stopped.
  std::string current_pointer() const {
    std::string pointer;
    for (std::size_t i = 0; i < stack_.size(); ++i) {
      pointer += '/';
      if (stack_[i]->is_array()) {
        pointer += std::to_string(stack_[i]->size());
      } else {
        append_escaped(pointer, keys_[i]);
      }
    }
    return pointer;
  }

 private:
  std::string current_pointer_with(const std::string& name) const {
    std::string pointer;
    for (std::size_t i = 0; i + 1 < stack_.size(); ++i) {
      pointer += '/';
      if (stack_[i]->is_array()) {
        pointer += std::to_string(stack_[i]->size());
      } else {
        append_escaped(pointer, keys_[i]);
      }
    }
    pointer += '/';
    append_escaped(pointer, name);
    return pointer;
  }

  static void append_escaped(std::string& out, const std::string& name) {
    out += escape_pointer_token(name);
  }

  void fail(int status, std::string detail, std::string pointer) {
    status_ = status;
    detail_ = std::move(detail);
    pointer_ = std::move(pointer);
  }

  json* place(json&& value) {
    if (stack_.empty()) {
      root_ = std::move(value);
      return &root_;
    }
    json& parent = *stack_.back();
    if (parent.is_array()) {
      parent.push_back(std::move(value));
      return &parent.back();
    }
    *slot_ = std::move(value);
    return slot_;
  }

  bool add(json&& value) {
    place(std::move(value));
    return true;
  }

  bool open(json&& container) {
    if (stack_.size() >= max_depth_) {
      fail(400, "JSON nested deeper than " + std::to_string(max_depth_) + " levels",
           current_pointer());
      return false;
    }
    json* placed = place(std::move(container));
    stack_.push_back(placed);
    keys_.emplace_back();
    return true;
  }

  bool close() {
    stack_.pop_back();
    keys_.pop_back();
    return true;
  }

  std::size_t max_depth_;
  json root_;
  std::vector<json*> stack_;
  std::vector<std::string> keys_;  // per level: the key being read (objects only)
  json* slot_ = nullptr;
  int status_ = 0;
  std::string detail_;
  std::string pointer_;
  std::size_t error_position_ = 0;
  std::string error_token_;
};

bool starts_with_non_finite(std::string_view text) {
  std::string lower;
  for (std::size_t i = 0; i < text.size() && i < 5; ++i) {
    lower += static_cast<char>(std::tolower(static_cast<unsigned char>(text[i])));
  }
  if (!lower.empty() && (lower[0] == '-' || lower[0] == '+')) lower.erase(0, 1);
  return lower.starts_with("nan") || lower.starts_with("inf");
}

}  // namespace

nlohmann::json parse_json(std::string_view text, std::size_t max_depth) {
  BoundedDomBuilder builder(max_depth);
  const bool ok = json::sax_parse(text.begin(), text.end(), &builder,
                                  nlohmann::detail::input_format_t::json, true, false);
  if (ok && builder.status() == 0) return builder.take();
  if (builder.status() == 400 && builder.pointer().empty()) {
    // A syntax error: NaN and Infinity are not JSON, but a client sending them means a
    // non-finite value for a field, which deserves the field's name.
    // The offending character is just before the error position; its word starts at the
    // first letter or sign before it.
    std::size_t begin = std::min(builder.error_position(), text.size());
    if (begin > 0) --begin;
    while (begin > 0 && (std::isalpha(static_cast<unsigned char>(text[begin - 1])) ||
                         text[begin - 1] == '-' || text[begin - 1] == '+')) {
      --begin;
    }
    if (begin < text.size() && starts_with_non_finite(text.substr(begin))) {
      throw ApiError(422, "not a finite number (NaN and Infinity are not allowed)",
                     builder.current_pointer());
    }
    throw ApiError(400, "malformed JSON: " + builder.detail());
  }
  throw ApiError(builder.status(), builder.detail(), builder.pointer());
}

void append_json_number(std::string& out, double value) {
  if (!std::isfinite(value)) value = 0.0;
  char buffer[32];
  const std::to_chars_result result = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, result.ptr);
}

void append_json_string_or_null(std::string& out, const std::optional<std::string>& text) {
  if (text) {
    append_json_string(out, *text);
  } else {
    out += "null";
  }
}

void append_json_string(std::string& out, std::string_view text) {
  bool plain = true;
  for (char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u >= 0x7f || c == '"' || c == '\\') {
      plain = false;
      break;
    }
  }
  if (plain) {
    out += '"';
    out += text;
    out += '"';
    return;
  }
  // Reuse nlohmann's escaping, which also replaces invalid UTF-8.
  out += json(std::string(text)).dump(-1, ' ', false, json::error_handler_t::replace);
}

std::string dump(const nlohmann::json& value) {
  return value.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace ddrive::api
