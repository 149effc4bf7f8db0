// The JSON form of RunConfig: the contract shared by ddrive-sim, the REST API and the presets.
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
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

// Which robot "control": {"model": "robot"} stands for, besides the document's own
// "plant": {"robot": ID}: the robot a session is bound to (it wins over the plant's), and the
// robot a base config's plant came from (a suite scenario's, which patch_config() no longer
// sees once the base is decoded; the patched document's own plant.robot wins over it).
struct ConfigContext {
  std::optional<std::string> bound_robot;
  std::optional<std::string> plant_robot;
};

// Decodes and validates a config document. Absent fields take RunConfig's defaults.
// "plant": {"robot": ID, ...} is the robot's identified plant block with the other fields
// given beside "robot" in its place; "control": {"model": "robot"} is that robot's identified
// lag (the mean of its wheels' time constants) and dead time as the controller's belief, the
// robot as ConfigContext says; the config decoded holds the resolved numbers.
// @throws ddrive::ConfigError naming the offending field by JSON pointer for an unknown field,
//         a wrong type, a non-finite number, or a value ddrive::validate() rejects.
// @throws ddrive::ConfigError at /control/model for "robot" with no robot to take it from, or
//         a robot that is unknown or has no identification.
RunConfig decode_config(const nlohmann::json& document, const ConfigContext& context = {});

// The belief "control": {"model": "robot"} resolves to for robot `id`: the identified lag
// [s] (the mean of the wheels') and dead time [s], or nullopt when the robot is unknown or
// has no identification (the resolver's answer). A bound session's default model.
std::optional<ControlModel> identified_control_model(std::string_view id);

// The robot a config document's "plant": {"robot": ID} names, if any.
std::optional<std::string> plant_robot_of(const nlohmann::json& document);

// A config document with a JSON merge patch (RFC 7396) merged in, as patch_config() and the
// scorecard merge it: a motor "slope" or "deadband" the patch sets at one level of
// /constraints/motor (general, or a wheel's) replaces that field at the deeper levels of the
// document's (a wheel's, a wheel's forward and reverse), and a patch's "plant" naming a
// "robot" replaces the document's plant block instead of merging into it. The document's
// other fields stay as they are written (a robot's name is not resolved); nothing is
// validated.
nlohmann::json merge_config_patch(nlohmann::json document, const nlohmann::json& patch);

// Applies a JSON merge patch (RFC 7396) of config fields to `base` and validates the result;
// `base` is left untouched when anything is wrong. A patch's "plant" naming a "robot" replaces
// the base's plant block instead of merging into it (the base's numbers would override the
// robot's).
// @throws ddrive::ConfigError as decode_config().
RunConfig patch_config(const RunConfig& base, const nlohmann::json& patch,
                       const ConfigContext& context = {});

// The full document of a config, every field present; decode_config(encode_config(c)) == c.
nlohmann::json encode_config(const RunConfig& config);

}  // namespace ddrive::api
