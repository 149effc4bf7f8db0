// The report's scenarios and the lab robot, served as presets: the same configs the scenario tests
// check.
#include "ddrive/api/handlers.h"
#include "ddrive/core/scenarios.h"

namespace ddrive::api {

const std::vector<Preset>& presets() {
  static const std::vector<Preset> list = [] {
    std::vector<Preset> out;
    for (const Scenario& scenario : preset_scenarios()) {
      out.push_back({std::string(scenario.id), std::string(scenario.title),
                     std::string(scenario.description), scenario.config});
    }
    return out;
  }();
  return list;
}

}  // namespace ddrive::api
