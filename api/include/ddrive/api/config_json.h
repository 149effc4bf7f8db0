// The JSON form of RunConfig: the contract shared by ddrive-sim, the REST API and the presets.
#pragma once

#include <nlohmann/json.hpp>

#include "ddrive/core/config.h"

namespace ddrive::api {

// Decodes and validates a config document. Absent fields take RunConfig's defaults.
// @throws ddrive::ConfigError naming the offending field by JSON pointer for an unknown field,
//         a wrong type, a non-finite number, or a value ddrive::validate() rejects.
RunConfig decode_config(const nlohmann::json& document);

// Applies a JSON merge patch (RFC 7396) of config fields to `base` and validates the result;
// `base` is left untouched when anything is wrong.
// @throws ddrive::ConfigError as decode_config().
RunConfig patch_config(const RunConfig& base, const nlohmann::json& patch);

// The full document of a config, every field present; decode_config(encode_config(c)) == c.
nlohmann::json encode_config(const RunConfig& config);

}  // namespace ddrive::api
