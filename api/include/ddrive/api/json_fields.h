// The one reader of JSON input fields (configs, suites, calibration options, request bodies):
// an object's members checked against the names it knows, each read as the type it must
// have. Every refusal is a ConfigError naming the field by its JSON pointer (RFC 6901),
// which the API answers as 422 problem+json with that pointer (problem.h).
#pragma once

#include <array>
#include <cmath>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <string_view>
#include <utility>

#include "ddrive/api/json_input.h"
#include "ddrive/core/config.h"

namespace ddrive::api {

// The JSON names of an enum's values, e.g. {{"clip", Allocation::kClip}, ...}.
template <typename Enum>
using Names = std::span<const std::pair<std::string_view, Enum>>;

// `value` itself. @throws ConfigError at `pointer` unless it is an object.
const nlohmann::json& json_object(const nlohmann::json& value, const std::string& pointer);

class JsonFields {
 public:
  // @throws ConfigError at `pointer` unless `value` is an object.
  // @throws ConfigError at pointer/KEY ("unknown field") for a member not in `known`.
  JsonFields(const nlohmann::json& value, std::string pointer,
             std::initializer_list<std::string_view> known);

  // The member, or null when absent.
  const nlohmann::json* find(std::string_view name) const;
  // @throws ConfigError "is required" when absent.
  const nlohmann::json& require(std::string_view name) const;
  std::string pointer(std::string_view name) const;

  // Each reader leaves `out` as it is when the member is absent.
  // @throws ConfigError unless the member is a finite number.
  void number(std::string_view name, double& out) const;
  // A number within [low, high]; `unit` follows the range in the message ("s", "rad/s").
  // @throws ConfigError unless finite and within the range.
  void number_in(std::string_view name, double& out, double low, double high,
                 std::string_view unit = {}) const;
  // A whole number in [low, high]: a JSON integer, or a float with no fractional part.
  // @throws ConfigError otherwise.
  template <typename Integer>
  void integer(std::string_view name, Integer& out, double low, double high) const;
  // A fixed number of numbers, e.g. [left, right].
  // @throws ConfigError unless an array of N finite numbers.
  template <std::size_t N>
  void numbers(std::string_view name, std::array<double, N>& out) const;
  // One of an enum's names. @throws ConfigError naming the choices otherwise.
  template <typename Enum>
  void choice(std::string_view name, Enum& out, Names<Enum> names) const;
  // @throws ConfigError unless true or false.
  void boolean(std::string_view name, bool& out) const;
  // A required object member. @throws ConfigError when absent or not an object.
  const nlohmann::json& object(std::string_view name) const;

  // @throws ConfigError at `pointer` unless `value` is a finite number.
  static double as_number(const nlohmann::json& value, const std::string& pointer);

 private:
  // "must be in [low, high]<unit>, got value"
  [[noreturn]] void out_of_range(std::string_view name, double value, double low, double high,
                                 std::string_view unit) const;

  const nlohmann::json& value_;
  std::string pointer_;
};

template <typename Integer>
void JsonFields::integer(std::string_view name, Integer& out, double low, double high) const {
  const nlohmann::json* member = find(name);
  if (!member) return;
  const double value = as_number(*member, pointer(name));
  if (value != std::floor(value)) throw ConfigError(pointer(name), "must be a whole number");
  if (value < low || value > high) out_of_range(name, value, low, high, {});
  out = static_cast<Integer>(value);
}

template <std::size_t N>
void JsonFields::numbers(std::string_view name, std::array<double, N>& out) const {
  const nlohmann::json* member = find(name);
  if (!member) return;
  if (!member->is_array() || member->size() != N) {
    throw ConfigError(pointer(name), "must be an array of " + std::to_string(N) + " numbers");
  }
  for (std::size_t i = 0; i < N; ++i) {
    out[i] = as_number((*member)[i], pointer(name) + "/" + std::to_string(i));
  }
}

template <typename Enum>
void JsonFields::choice(std::string_view name, Enum& out, Names<Enum> names) const {
  const nlohmann::json* member = find(name);
  if (!member) return;
  std::string list;
  for (const auto& [text, value] : names) {
    if (member->is_string() && member->get_ref<const std::string&>() == text) {
      out = value;
      return;
    }
    list.append(list.empty() ? "\"" : ", \"").append(text).append("\"");
  }
  throw ConfigError(pointer(name), "must be one of " + list);
}

}  // namespace ddrive::api
