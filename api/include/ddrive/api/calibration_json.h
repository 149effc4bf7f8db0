// Motor calibrations as JSON: the result of GET /api/v1/robots/{id}/calibration, the options of
// POST, and the form stored by the persistence layer.
#pragma once

#include <nlohmann/json.hpp>

#include "ddrive/core/calibration.h"

namespace ddrive::api {

// {"left": {"forward": {"omega_255", "deadband", "slope", "intercept", "residual", "samples"},
//           "reverse": {...}}, "right": {...}}
nlohmann::json calibration_to_json(const CalibrationResult& result);

// The inverse of calibration_to_json; every direction must give a usable motor map.
// @throws ddrive::ConfigError naming the offending field by JSON pointer.
CalibrationResult calibration_from_json(const nlohmann::json& document);

// The optional body of POST .../calibration: {"settle_time", "measure_time", "fit_points",
// "stall_speed", "min_omega_255"}, each optional, unknown fields rejected.
// @throws ddrive::ConfigError naming the offending field by JSON pointer.
CalibrationOptions decode_calibration_options(const nlohmann::json& document);

}  // namespace ddrive::api
