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

// /scenarios: named config objects, each name once.
std::vector<SuiteScenario> decode_scenarios(const JsonFields& root, const SuiteLimits& limits) {
  const json& scenarios = array_of(root, "scenarios", limits.max_scenarios, "scenarios");
  std::vector<SuiteScenario> out;
  std::set<std::string> names;
  for (std::size_t i = 0; i < scenarios.size(); ++i) {
    const std::string pointer = "/scenarios/" + std::to_string(i);
    const JsonFields item(scenarios[i], pointer, {"name", "config"});
    SuiteScenario scenario{name_of(item, pointer, names), item.require("config")};
    if (!scenario.config.is_object()) refuse(pointer + "/config", "must be a config object");
    out.push_back(std::move(scenario));
  }
  return out;
}

// /variants: named merge patches, each name once; without them the scenarios as given.
std::vector<SuiteVariant> decode_variants(const JsonFields& root, const SuiteLimits& limits) {
  if (!root.find("variants")) return {{"as given", json::object()}};
  const json& variants = array_of(root, "variants", limits.max_variants, "variants");
  std::vector<SuiteVariant> out;
  std::set<std::string> names;
  for (std::size_t j = 0; j < variants.size(); ++j) {
    const std::string pointer = "/variants/" + std::to_string(j);
    const JsonFields item(variants[j], pointer, {"name", "patch"});
    const json* patch = item.find("patch");
    SuiteVariant variant{name_of(item, pointer, names), patch ? *patch : json::object()};
    if (!variant.patch.is_object()) refuse(pointer + "/patch", "must be a JSON merge patch object");
    out.push_back(std::move(variant));
  }
  return out;
}

// /seeds: whole numbers in [0, 2^53]; without them the one seed 1.
std::vector<std::uint64_t> decode_seeds(const JsonFields& root, const SuiteLimits& limits) {
  if (!root.find("seeds")) return {1};
  const json& seeds = array_of(root, "seeds", limits.max_seeds, "seeds");
  std::vector<std::uint64_t> out;
  for (std::size_t s = 0; s < seeds.size(); ++s) {
    const json& seed = seeds[s];
    const std::string pointer = "/seeds/" + std::to_string(s);
    if (!seed.is_number_unsigned() &&
        !(seed.is_number_integer() && seed.get<std::int64_t>() >= 0)) {
      refuse(pointer, "must be a whole number in [0, 2^53]");
    }
    const std::uint64_t value = seed.get<std::uint64_t>();
    if (value > ConfigLimits::kMaxSeed) refuse(pointer, "must be a whole number in [0, 2^53]");
    out.push_back(value);
  }
  return out;
}

// Scenario i's config decoded, an error named inside /scenarios/i/config.
RunConfig scenario_config(const Suite& suite, std::size_t i) {
  try {
    return decode_config(suite.scenarios[i].config);
  } catch (const ConfigError& error) {
    refuse("/scenarios/" + std::to_string(i) + "/config" + error.pointer(), error.reason());
  }
}

// Variant j's patch on a scenario's config, an error named inside /variants/j/patch.
RunConfig patched_config(const Suite& suite, const RunConfig& base, std::size_t i, std::size_t j) {
  const SuiteVariant& variant = suite.variants[j];
  try {
    // "control": {"model": "robot"} in a variant: the scenario's plant robot.
    return patch_config(base, variant.patch,
                        {std::nullopt, plant_robot_of(suite.scenarios[i].config)});
  } catch (const ConfigError& error) {
    // Name the patch's own field when it has the one that failed, else the patch.
    std::string pointer = "/variants/" + std::to_string(j) + "/patch";
    if (names_a_value(variant.patch, error.pointer())) pointer += error.pointer();
    refuse(pointer, "on scenario '" + suite.scenarios[i].name + "': " + error.what());
  }
}

// Every run, scenario-major, with its config validated and its steps counted.
void expand_runs(Suite& suite) {
  suite.runs.reserve(suite.scenarios.size() * suite.variants.size() * suite.seeds.size());
  for (std::size_t i = 0; i < suite.scenarios.size(); ++i) {
    const RunConfig base = scenario_config(suite, i);
    for (std::size_t j = 0; j < suite.variants.size(); ++j) {
      const RunConfig patched = patched_config(suite, base, i, j);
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
  suite.scenarios = decode_scenarios(root, limits);
  suite.variants = decode_variants(root, limits);
  suite.seeds = decode_seeds(root, limits);
  expand_runs(suite);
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
