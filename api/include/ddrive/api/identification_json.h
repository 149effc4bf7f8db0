// System identification as JSON: the result (GET /api/v1/robots/{id}/identification,
// ddrive-sim identify), the body of POST, and a recorded run's CSV frames as a record.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "ddrive/core/identification.h"

namespace ddrive::api {

// {"robot", "created", "ok", "wheels": {"left": {"time_constant", "r2", "rmse",
//   "forward": {"slope", "deadband", "levels", "samples"}, "reverse": {...}}, "right": {...}},
//  "latency", "fit": {"r2", "rmse"}, "messages": [...], "plant": {a plant block},
//  "motor": {a constraints.motor block}}; "robot" is null without one. `created` [ms since
// the epoch].
nlohmann::json identification_to_json(const IdentificationResult& result,
                                      const std::optional<std::string>& robot,
                                      std::int64_t created);

// The plant block and the motor map of a stored identification_to_json document.
// @throws ddrive::ConfigError naming the offending field by JSON pointer.
PlantConfig identified_plant(const nlohmann::json& document);
MotorModel identified_motor(const nlohmann::json& document);

// The optional body of POST .../identification: {"duration", "signal", "amplitude", "seed"},
// each optional, unknown fields rejected.
// @throws ddrive::ConfigError naming the offending field by JSON pointer.
ExcitationOptions decode_excitation_options(const nlohmann::json& document);
nlohmann::json excitation_options_to_json(const ExcitationOptions& options);

// The commands and measured wheel speeds of a run's CSV frames (the columns t, cmd_left,
// cmd_right, measured_left, measured_right): frame k's command leaves at t[k], its measured
// speeds are the means over (t[k-1], t[k]].
// @throws ddrive::ConfigError ("/csv", naming the line or the missing column).
IdentificationRecord record_from_csv(std::string_view csv);

}  // namespace ddrive::api
