#include "ddrive/api/calibration_json.h"

#include <cmath>
#include <string>

#include "ddrive/api/json_fields.h"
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
  // The wheels, and what a robot's calibration document adds beside them (read-only, ignored)
  // so that what GET gives can be PUT back.
  const JsonFields root(document, "", {kWheels[0], kWheels[1], "robot", "id", "created", "age_s"});
  CalibrationResult result;
  WheelCalibration* wheels[] = {&result.left, &result.right};
  for (int w = 0; w < 2; ++w) {
    const JsonFields wheel(root.object(kWheels[w]), root.pointer(kWheels[w]),
                           {kDirections[0], kDirections[1]});
    DirectionCalibration* directions[] = {&wheels[w]->forward, &wheels[w]->reverse};
    for (int d = 0; d < 2; ++d) {
      const JsonFields direction(
          wheel.object(kDirections[d]), wheel.pointer(kDirections[d]),
          {"slope", "deadband", "omega_255", "intercept", "residual", "samples"});
      DirectionCalibration& out = *directions[d];
      direction.require("slope");
      direction.require("deadband");
      direction.number("slope", out.slope);
      direction.number("deadband", out.deadband);
      out.omega_255 = MotorDirection{out.slope, out.deadband}.omega_255();
      direction.number("omega_255", out.omega_255);
      out.intercept = out.deadband;
      direction.number("intercept", out.intercept);
      out.residual = 0.0;
      direction.number("residual", out.residual);
      out.samples = 0;
      direction.integer("samples", out.samples, 0.0, 1e9);
      if (const auto problem = check_motor_direction(MotorDirection{out.slope, out.deadband})) {
        throw ConfigError(direction.pointer(problem->field), problem->reason);
      }
    }
  }
  return result;
}

CalibrationOptions decode_calibration_options(const json& document) {
  CalibrationOptions options;
  if (document.is_null()) return options;
  const JsonFields fields(
      document, "", {"settle_time", "measure_time", "fit_points", "stall_speed", "min_omega_255"});
  fields.number_in("settle_time", options.settle_time, 0.05, 10.0, "s");
  fields.number_in("measure_time", options.measure_time, 0.1, 10.0, "s");
  fields.integer("fit_points", options.fit_points, 2.0, 64.0);
  // Open below: a speed of 0 would count every wheel as turning.
  fields.number("stall_speed", options.stall_speed);
  if (options.stall_speed <= 0.0 || options.stall_speed > 5.0) {
    throw ConfigError("/stall_speed", "must be in (0, 5] rad/s");
  }
  fields.number("min_omega_255", options.min_omega_255);
  if (options.min_omega_255 <= 0.0 || options.min_omega_255 > 100.0) {
    throw ConfigError("/min_omega_255", "must be in (0, 100] rad/s");
  }
  return options;
}

}  // namespace ddrive::api
