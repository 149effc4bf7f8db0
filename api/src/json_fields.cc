#include "ddrive/api/json_fields.h"

#include <sstream>

namespace ddrive::api {

using nlohmann::json;

const json& json_object(const json& value, const std::string& pointer) {
  if (!value.is_object()) throw ConfigError(pointer, "must be an object");
  return value;
}

JsonFields::JsonFields(const json& value, std::string pointer,
                       std::initializer_list<std::string_view> known)
    : value_(json_object(value, pointer)), pointer_(std::move(pointer)) {
  for (auto it = value.begin(); it != value.end(); ++it) {
    bool found = false;
    for (const std::string_view name : known) found = found || it.key() == name;
    if (!found) throw ConfigError(pointer_ + "/" + escape_pointer_token(it.key()), "unknown field");
  }
}

const json* JsonFields::find(std::string_view name) const {
  const auto it = value_.find(name);
  return it == value_.end() ? nullptr : &*it;
}

const json& JsonFields::require(std::string_view name) const {
  const json* member = find(name);
  if (!member) throw ConfigError(pointer(name), "is required");
  return *member;
}

std::string JsonFields::pointer(std::string_view name) const {
  std::string out = pointer_;
  out.append("/").append(escape_pointer_token(name));
  return out;
}

void JsonFields::number(std::string_view name, double& out) const {
  if (const json* member = find(name)) out = as_number(*member, pointer(name));
}

void JsonFields::number_in(std::string_view name, double& out, double low, double high,
                           std::string_view unit) const {
  const json* member = find(name);
  if (!member) return;
  const double value = as_number(*member, pointer(name));
  if (value < low || value > high) out_of_range(name, value, low, high, unit);
  out = value;
}

void JsonFields::boolean(std::string_view name, bool& out) const {
  if (const json* member = find(name)) {
    if (!member->is_boolean()) throw ConfigError(pointer(name), "must be true or false");
    out = member->get<bool>();
  }
}

const json& JsonFields::object(std::string_view name) const {
  return json_object(require(name), pointer(name));
}

double JsonFields::as_number(const json& value, const std::string& pointer) {
  if (!value.is_number()) throw ConfigError(pointer, "must be a number");
  const double number = value.get<double>();
  if (!std::isfinite(number)) throw ConfigError(pointer, "must be a finite number");
  return number;
}

void JsonFields::out_of_range(std::string_view name, double value, double low, double high,
                              std::string_view unit) const {
  std::ostringstream message;
  message << "must be in [" << low << ", " << high << "]";
  if (!unit.empty()) message << ' ' << unit;
  message << ", got " << value;
  throw ConfigError(pointer(name), message.str());
}

}  // namespace ddrive::api
