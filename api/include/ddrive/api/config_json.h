// The JSON form of RunConfig: the contract shared by ddrive-sim, the REST API and the presets.
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string_view>

#include "ddrive/core/config.h"

namespace ddrive::api {

// What "plant": {"robot": ID} stands for: that robot's identified plant block (a "plant"
// object as encode_config() writes it), or nullopt when the robot is unknown or has no
// identification.
using PlantResolver = std::function<std::optional<nlohmann::json>(std::string_view robot)>;

// The resolver decode_config() asks (the server sets the robots' own at start); without one
// every "plant": {"robot": ...} is refused at /plant/robot. Thread-safe.
void set_plant_resolver(PlantResolver resolver);

// Decodes and validates a config document. Absent fields take RunConfig's defaults.
// "plant": {"robot": ID, ...} is the robot's identified plant block with the other fields
// given beside "robot" in its place; the config decoded holds the resolved numbers.
// @throws ddrive::ConfigError naming the offending field by JSON pointer for an unknown field,
//         a wrong type, a non-finite number, or a value ddrive::validate() rejects.
RunConfig decode_config(const nlohmann::json& document);

// Applies a JSON merge patch (RFC 7396) of config fields to `base` and validates the result;
// `base` is left untouched when anything is wrong. A patch's "plant" naming a "robot" replaces
// the base's plant block instead of merging into it (the base's numbers would override the
// robot's).
// @throws ddrive::ConfigError as decode_config().
RunConfig patch_config(const RunConfig& base, const nlohmann::json& patch);

// The full document of a config, every field present; decode_config(encode_config(c)) == c.
nlohmann::json encode_config(const RunConfig& config);

}  // namespace ddrive::api
