// A scorecard suite decoded: names, merge patches and seeds applied, every run's config
// validated before anything runs, errors named by JSON pointer inside the suite.
#include <algorithm>
#include <cmath>
#include <set>

#include "ddrive/api/config_json.h"
#include "ddrive/api/json_fields.h"
#include "ddrive/api/problem.h"
#include "ddrive/api/scorecard.h"

namespace ddrive::api {
namespace {

using nlohmann::json;

[[noreturn]] void refuse(const std::string& pointer, const std::string& reason) {
  throw ApiError(422, pointer + ": " + reason, pointer);
}

const json& array_of(const JsonFields& suite, const char* name, std::size_t limit,
                     const char* what) {
  const std::string pointer = suite.pointer(name);
  const json& value = suite.require(name);
  if (!value.is_array() || value.empty())
    refuse(pointer, std::string("must be a non-empty array of ") + what);
  if (value.size() > limit) {
    throw ApiError(413,
                   pointer + ": at most " + std::to_string(limit) + " " + what +
                       " per suite, got " + std::to_string(value.size()),
                   pointer);
  }
  return value;
}

std::string name_of(const JsonFields& item, const std::string& pointer,
                    std::set<std::string>& seen) {
  const json& name = item.require("name");
  if (!name.is_string() || name.get_ref<const std::string&>().empty()) {
    refuse(pointer + "/name", "must be a non-empty string");
  }
  if (!seen.insert(name.get<std::string>()).second) refuse(pointer + "/name", "is not unique");
  return name.get<std::string>();
}

// Whether `pointer` names a value inside `document`.
bool names_a_value(const json& document, const std::string& pointer) {
  try {
    return document.contains(json::json_pointer(pointer));
  } catch (const json::exception&) {
    return false;
  }
}

}  // namespace

const RunConfig& Suite::config(std::size_t scenario, std::size_t variant, std::size_t seed) const {
  // Runs are scenario-major; a scenario has one run per variant, or one per variant and seed.
  std::size_t first = 0;
  for (std::size_t i = 0; i < scenario; ++i) first += runs_of(i);
  const std::size_t per_variant = runs_of(scenario) / variants.size();
  return runs[first + variant * per_variant + std::min(seed, per_variant - 1)].config;
}

std::size_t Suite::runs_of(std::size_t scenario) const {
  // decode_suite() sizes every scenario's runs alike across its variants.
  std::size_t count = 0;
  for (const SuiteRun& run : runs) count += run.scenario == scenario ? 1 : 0;
  return count;
}

Suite decode_suite(const json& document, const SuiteLimits& limits) {
  const JsonFields root(document, "", {"scenarios", "variants", "seeds"});
  Suite suite;

  const json& scenarios = array_of(root, "scenarios", limits.max_scenarios, "scenarios");
  std::set<std::string> names;
  for (std::size_t i = 0; i < scenarios.size(); ++i) {
    const std::string pointer = "/scenarios/" + std::to_string(i);
    const JsonFields item(scenarios[i], pointer, {"name", "config"});
    SuiteScenario scenario{name_of(item, pointer, names), item.require("config")};
    if (!scenario.config.is_object()) refuse(pointer + "/config", "must be a config object");
    suite.scenarios.push_back(std::move(scenario));
  }

  if (document.contains("variants")) {
    const json& variants = array_of(root, "variants", limits.max_variants, "variants");
    names.clear();
    for (std::size_t j = 0; j < variants.size(); ++j) {
      const std::string pointer = "/variants/" + std::to_string(j);
      const JsonFields item(variants[j], pointer, {"name", "patch"});
      const json* patch = item.find("patch");
      SuiteVariant variant{name_of(item, pointer, names), patch ? *patch : json::object()};
      if (!variant.patch.is_object())
        refuse(pointer + "/patch", "must be a JSON merge patch object");
      suite.variants.push_back(std::move(variant));
    }
  } else {
    suite.variants.push_back({"as given", json::object()});
  }

  if (document.contains("seeds")) {
    const json& seeds = array_of(root, "seeds", limits.max_seeds, "seeds");
    for (std::size_t s = 0; s < seeds.size(); ++s) {
      const json& seed = seeds[s];
      const std::string pointer = "/seeds/" + std::to_string(s);
      if (!seed.is_number_unsigned() &&
          !(seed.is_number_integer() && seed.get<std::int64_t>() >= 0)) {
        refuse(pointer, "must be a whole number in [0, 2^53]");
      }
      const std::uint64_t value = seed.get<std::uint64_t>();
      if (value > ConfigLimits::kMaxSeed) refuse(pointer, "must be a whole number in [0, 2^53]");
      suite.seeds.push_back(value);
    }
  } else {
    suite.seeds.push_back(1);
  }

  suite.runs.reserve(suite.scenarios.size() * suite.variants.size() * suite.seeds.size());
  for (std::size_t i = 0; i < suite.scenarios.size(); ++i) {
    const SuiteScenario& scenario = suite.scenarios[i];
    const std::string scenario_pointer = "/scenarios/" + std::to_string(i) + "/config";
    RunConfig base;
    try {
      base = decode_config(scenario.config);
    } catch (const ConfigError& error) {
      refuse(scenario_pointer + error.pointer(), error.reason());
    }
    for (std::size_t j = 0; j < suite.variants.size(); ++j) {
      const SuiteVariant& variant = suite.variants[j];
      RunConfig patched;
      try {
        // "control": {"model": "robot"} in a variant: the scenario's plant robot.
        patched =
            patch_config(base, variant.patch, {std::nullopt, plant_robot_of(scenario.config)});
      } catch (const ConfigError& error) {
        // Name the patch's own field when it has the one that failed, else the patch.
        std::string pointer = "/variants/" + std::to_string(j) + "/patch";
        if (names_a_value(variant.patch, error.pointer())) pointer += error.pointer();
        refuse(pointer, "on scenario '" + scenario.name + "': " + error.what());
      }
      // The report's plants draw nothing at random: their rows would repeat per seed.
      const bool seeded = patched.plant.has_value();
      const std::size_t seed_runs = seeded ? suite.seeds.size() : 1;
      const double weight = seeded ? 1.0 : static_cast<double>(suite.seeds.size());
      for (std::size_t s = 0; s < seed_runs; ++s) {
        SuiteRun run{i, j, suite.seeds[s], weight, patched};
        if (run.config.plant) run.config.plant->seed = run.seed;
        suite.total_steps += std::max(1.0, std::round(run.config.duration / run.config.dt));
        suite.runs.push_back(std::move(run));
      }
    }
  }
  if (suite.total_steps > limits.max_steps) {
    throw ApiError(413, "the suite asks for " +
                            std::to_string(static_cast<long long>(suite.total_steps)) +
                            " control steps, above the limit of " +
                            std::to_string(static_cast<long long>(limits.max_steps)) +
                            " (scenarios x variants x seeds x duration / dt)");
  }
  return suite;
}

}  // namespace ddrive::api
