// The standard scorecard suite, beside the presets: the report's scenarios on both of its
// plants, the lab robot as it really is, and a straight line with a motor gain error.
#include "ddrive/api/config_json.h"
#include "ddrive/api/scorecard.h"
#include "ddrive/core/scenarios.h"

namespace ddrive::api {
namespace {

using nlohmann::json;

json scenario(std::string name, const RunConfig& config) {
  return json{{"name", std::move(name)}, {"config", encode_config(config)}};
}

RunConfig with_constraints(RunConfig config, bool enabled) {
  config.constraints.enabled = enabled;
  return config;
}

RunConfig on_the_lab_robot(RunConfig config) {
  config.constraints.enabled = true;
  config.plant = lab_robot_plant();
  return config;
}

// x = 0.2 t along y = 0 for 25 s, the right motor 5 % weak, the pose from exact odometry.
RunConfig straight_line_with_gain_error() {
  RunConfig config;
  config.duration = 25.0;
  config.trajectory.x = {Curve::kLinear, 0.2, 1.0};
  config.trajectory.y = {Curve::kConstant, 0.0, 1.0};
  PlantConfig plant;
  plant.motor_gain = {1.0, 0.95};
  config.plant = plant;
  return config;
}

json build() {
  const std::pair<const char*, RunConfig> report[] = {
      {"figure-8", figure_eight_scenario()},
      {"forward-backward", forward_backward_scenario(false)},
      {"sine path", sine_path_scenario()},
      {"fast circle", fast_circle_scenario()},
      {"point (5, -2)", constant_point_scenario()},
      {"point behind (-1, 0)", reverse_point_scenario()},
  };
  json scenarios = json::array();
  for (const auto& [name, config] : report) {
    scenarios.push_back(scenario(std::string(name) + ", ideal", with_constraints(config, false)));
    scenarios.push_back(
        scenario(std::string(name) + ", constrained", with_constraints(config, true)));
  }
  scenarios.push_back(scenario("figure-8, lab robot", on_the_lab_robot(figure_eight_scenario())));
  scenarios.push_back(scenario("sine path, lab robot", on_the_lab_robot(sine_path_scenario())));
  scenarios.push_back(
      scenario("forward-backward, lab robot", on_the_lab_robot(forward_backward_scenario(true))));
  scenarios.push_back(
      scenario("straight line, 5 % motor gain error", straight_line_with_gain_error()));

  json variants = json::array({json{{"name", "report LQR"}, {"patch", json::object()}}});
  return json{{"scenarios", std::move(scenarios)},
              {"variants", std::move(variants)},
              {"seeds", json::array({1, 2, 3})}};
}

}  // namespace

const json& standard_suite() {
  static const json suite = build();
  return suite;
}

}  // namespace ddrive::api
