#include "ddrive/api/calibration_json.h"

#include <cmath>
#include <string>

#include "ddrive/core/config.h"

namespace ddrive::api {
namespace {

using nlohmann::json;

constexpr const char* kWheels[] = {"left", "right"};
constexpr const char* kDirections[] = {"forward", "reverse"};

json direction_to_json(const DirectionCalibration& d) {
  return {{"omega_255", d.omega_255}, {"deadband", d.deadband}, {"slope", d.slope},
          {"intercept", d.intercept}, {"residual", d.residual}, {"samples", d.samples}};
}

double number_at(const json& object, const char* key, const std::string& pointer, bool required,
                 double fallback) {
  const auto it = object.find(key);
  if (it == object.end()) {
    if (required) throw ConfigError(pointer + "/" + key, "is required");
    return fallback;
  }
  if (!it->is_number()) throw ConfigError(pointer + "/" + key, "must be a number");
  const double value = it->get<double>();
  if (!std::isfinite(value)) throw ConfigError(pointer + "/" + key, "must be finite");
  return value;
}

const json& object_at(const json& parent, const char* key, const std::string& pointer) {
  const auto it = parent.find(key);
  if (it == parent.end()) throw ConfigError(pointer + "/" + key, "is required");
  if (!it->is_object()) throw ConfigError(pointer + "/" + key, "must be an object");
  return *it;
}

}  // namespace

json calibration_to_json(const CalibrationResult& result) {
  json out = json::object();
  const WheelCalibration* wheels[] = {&result.left, &result.right};
  for (int w = 0; w < 2; ++w) {
    out[kWheels[w]] = {{"forward", direction_to_json(wheels[w]->forward)},
                       {"reverse", direction_to_json(wheels[w]->reverse)}};
  }
  return out;
}

CalibrationResult calibration_from_json(const json& document) {
  if (!document.is_object()) throw ConfigError("", "must be an object");
  CalibrationResult result;
  WheelCalibration* wheels[] = {&result.left, &result.right};
  for (int w = 0; w < 2; ++w) {
    const json& wheel = object_at(document, kWheels[w], "");
    DirectionCalibration* directions[] = {&wheels[w]->forward, &wheels[w]->reverse};
    for (int d = 0; d < 2; ++d) {
      const std::string pointer = std::string("/") + kWheels[w];
      const json& direction = object_at(wheel, kDirections[d], pointer);
      const std::string at = pointer + "/" + kDirections[d];
      DirectionCalibration& out = *directions[d];
      out.slope = number_at(direction, "slope", at, true, 0.0);
      out.deadband = number_at(direction, "deadband", at, true, 0.0);
      out.omega_255 = number_at(direction, "omega_255", at, false,
                                MotorDirection{out.slope, out.deadband}.omega_255());
      out.intercept = number_at(direction, "intercept", at, false, out.deadband);
      out.residual = number_at(direction, "residual", at, false, 0.0);
      out.samples = static_cast<int>(number_at(direction, "samples", at, false, 0.0));
      if (const auto problem = check_motor_direction(MotorDirection{out.slope, out.deadband})) {
        throw ConfigError(at, *problem);
      }
    }
  }
  return result;
}

CalibrationOptions decode_calibration_options(const json& document) {
  CalibrationOptions options;
  if (document.is_null()) return options;
  if (!document.is_object()) throw ConfigError("", "must be an object");
  for (const auto& [key, value] : document.items()) {
    if (key != "settle_time" && key != "measure_time" && key != "fit_points" &&
        key != "stall_speed" && key != "min_omega_255") {
      throw ConfigError("/" + key, "is not a calibration option");
    }
    (void)value;
  }
  options.settle_time = number_at(document, "settle_time", "", false, options.settle_time);
  options.measure_time = number_at(document, "measure_time", "", false, options.measure_time);
  options.stall_speed = number_at(document, "stall_speed", "", false, options.stall_speed);
  options.min_omega_255 = number_at(document, "min_omega_255", "", false, options.min_omega_255);
  const double fit_points =
      number_at(document, "fit_points", "", false, static_cast<double>(options.fit_points));
  if (options.settle_time < 0.05 || options.settle_time > 10.0) {
    throw ConfigError("/settle_time", "must be in [0.05, 10] s");
  }
  if (options.measure_time < 0.1 || options.measure_time > 10.0) {
    throw ConfigError("/measure_time", "must be in [0.1, 10] s");
  }
  if (fit_points != std::floor(fit_points) || fit_points < 2 || fit_points > 64) {
    throw ConfigError("/fit_points", "must be an integer in [2, 64]");
  }
  options.fit_points = static_cast<int>(fit_points);
  if (options.stall_speed <= 0.0 || options.stall_speed > 5.0) {
    throw ConfigError("/stall_speed", "must be in (0, 5] rad/s");
  }
  if (options.min_omega_255 <= 0.0 || options.min_omega_255 > 100.0) {
    throw ConfigError("/min_omega_255", "must be in (0, 100] rad/s");
  }
  return options;
}

}  // namespace ddrive::api
