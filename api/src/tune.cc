// The tuner: a derivative-free search over a box of config values (NLopt's CRS2 / ESCH /
// DIRECT-L for the global stage, BOBYQA / COBYLA for the local polish), each candidate scored
// by the scorecard's runner, the constraints as an exact penalty (tune.h).
#include "ddrive/api/tune.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <nlopt.hpp>
#include <random>
#include <set>
#include <stdexcept>

#include "ddrive/api/config_json.h"
#include "ddrive/api/json_fields.h"
#include "ddrive/api/json_input.h"
#include "ddrive/api/problem.h"

namespace ddrive::api {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

[[noreturn]] void refuse(const std::string& pointer, const std::string& reason) {
  throw ApiError(422, pointer + ": " + reason, pointer);
}

[[noreturn]] void too_large(const std::string& pointer, const std::string& reason) {
  throw ApiError(413, pointer + ": " + reason, pointer);
}

// An error of decode_suite() on {"scenarios", "seeds", "variants": [base]}, its pointer
// moved into the tune document ("/variants/0/patch/x" -> "/base/x", "/seeds/1" ->
// "/suite/seeds/1").
[[noreturn]] void rethrow_in_document(int status, const std::string& pointer,
                                      const std::string& message) {
  constexpr std::string_view kBase = "/variants/0/patch";
  const std::string moved =
      pointer.starts_with(kBase) ? "/base" + pointer.substr(kBase.size()) : "/suite" + pointer;
  std::string text = message;
  if (text.starts_with(pointer + ":")) text = moved + text.substr(pointer.size());
  throw ApiError(status, text, moved);
}

std::uint64_t seed_at(const json& value, const std::string& pointer) {
  if (!value.is_number_unsigned() &&
      !(value.is_number_integer() && value.get<std::int64_t>() >= 0)) {
    refuse(pointer, "must be a whole number in [0, 2^53]");
  }
  const std::uint64_t seed = value.get<std::uint64_t>();
  if (seed > ConfigLimits::kMaxSeed) refuse(pointer, "must be a whole number in [0, 2^53]");
  return seed;
}

// The plants each candidate runs on: the suite's own, then the robust perturbations.
struct Plant {
  std::string name;
  double gain_scale = 1.0;
  int extra_latency_steps = 0;
};

std::vector<Plant> plants_of(const std::optional<RobustOptions>& robust) {
  std::vector<Plant> plants{{"nominal", 1.0, 0}};
  if (!robust) return plants;
  if (robust->motor_gain > 0.0) {
    plants.push_back({"motor gain -" + std::to_string(std::lround(100 * robust->motor_gain)) + " %",
                      1.0 - robust->motor_gain, 0});
    plants.push_back({"motor gain +" + std::to_string(std::lround(100 * robust->motor_gain)) + " %",
                      1.0 + robust->motor_gain, 0});
  }
  if (robust->latency_steps > 0) {
    plants.push_back({"latency +" + std::to_string(robust->latency_steps) + " steps", 1.0,
                      robust->latency_steps});
  }
  return plants;
}

// The config on a perturbed plant; the report's plants (none given) are left as they are.
RunConfig perturbed(RunConfig config, const Plant& plant) {
  if (!config.plant) return config;
  for (double& gain : config.plant->motor_gain) gain *= plant.gain_scale;
  config.plant->latency += plant.extra_latency_steps * config.dt;
  return config;
}

// The base's config of each scenario (the suite's one variant, its first seed).
std::vector<RunConfig> base_configs(const Suite& suite) {
  std::vector<RunConfig> out;
  for (std::size_t i = 0; i < suite.scenarios.size(); ++i) out.push_back(suite.config(i, 0, 0));
  return out;
}

// A suite of the scenarios (by name only) x plants x seeds, with every config the candidate's
// patch over the base; nothing when the config validation refuses one.
std::optional<Suite> candidate_suite(const TuneSpec& spec, const std::vector<RunConfig>& bases,
                                     const std::vector<Plant>& plants, const json& patch,
                                     const std::vector<std::uint64_t>& seeds) {
  Suite suite;
  for (const SuiteScenario& scenario : spec.suite.scenarios)
    suite.scenarios.push_back({scenario.name, json()});
  for (const Plant& plant : plants) suite.variants.push_back({plant.name, json::object()});
  suite.seeds = seeds;
  suite.runs.reserve(bases.size() * plants.size() * seeds.size());
  try {
    for (std::size_t i = 0; i < bases.size(); ++i) {
      // "control": {"model": "robot"} in a candidate: the scenario's plant robot.
      const RunConfig patched =
          patch.empty()
              ? bases[i]
              : patch_config(bases[i], patch,
                             {std::nullopt, plant_robot_of(spec.suite.scenarios[i].config)});
      for (std::size_t j = 0; j < plants.size(); ++j) {
        RunConfig config = perturbed(patched, plants[j]);
        validate(config);
        // A plant that draws nothing at random runs once for every seed (as decode_suite).
        const std::size_t seed_runs = config.plant ? seeds.size() : 1;
        const double weight = config.plant ? 1.0 : static_cast<double>(seeds.size());
        for (std::size_t s = 0; s < seed_runs; ++s) {
          SuiteRun run{i, j, seeds[s], weight, config};
          if (run.config.plant) run.config.plant->seed = run.seed;
          suite.total_steps += std::max(1.0, std::round(run.config.duration / run.config.dt));
          suite.runs.push_back(std::move(run));
        }
      }
    }
  } catch (const ConfigError&) {
    return std::nullopt;
  }
  return suite;
}

// A scored candidate: its suite and scorecard, or nothing when refused.
struct Scored {
  std::optional<Suite> suite;
  Scorecard card;
  Evaluation evaluation;
};

// J and the constraint violation of a scorecard against the base's (the same plants).
Evaluation judge(const TuneSpec& spec, const Scorecard& card, const Scorecard& base) {
  Evaluation out;
  double worst = -std::numeric_limits<double>::infinity();
  for (std::size_t p = 0; p < card.summary.size(); ++p) {
    double objective = 0.0;
    for (const auto& [figure, weight] : spec.objective) {
      const std::optional<double> value = summary_figure(card.summary[p], figure);
      if (value) {
        objective += weight * *value;
      } else if (summary_figure(base.summary[p], figure)) {
        out.violation += 1.0;  // the base has the figure, the candidate lost it
      }
    }
    worst = std::max(worst, objective);
  }
  out.objective = worst;
  for (const TuneConstraint& constraint : spec.constraints) {
    double excess = 0.0;  // the worst plant's
    for (std::size_t p = 0; p < card.summary.size(); ++p) {
      const ScoreSummary& mine = card.summary[p];
      const ScoreSummary& theirs = base.summary[p];
      const std::optional<double> value = summary_figure(mine, constraint.figure);
      const std::optional<double> reference = summary_figure(theirs, constraint.figure);
      double limit = std::numeric_limits<double>::infinity();
      if (constraint.max) limit = *constraint.max;
      if (constraint.max_ratio && reference)
        limit = std::min(limit, *constraint.max_ratio * *reference);
      double e = 0.0;
      if (!value) {
        if (reference) e = 1.0;
      } else if (*value > limit) {
        e = limit > 0.0 ? *value / limit - 1.0 : *value - limit;
      }
      // Rows that no longer finish do not count in the mean time: they count as excess.
      if (constraint.figure == "time_to_finish" && theirs.finished > mine.finished) {
        e += static_cast<double>(theirs.finished - mine.finished) /
             static_cast<double>(theirs.finished);
      }
      excess = std::max(excess, e);
    }
    out.violation += excess;
  }
  return out;
}

double penalty_weight(const Evaluation& base) {
  return 10.0 * std::max(std::abs(base.objective), 1e-9);
}

void score(Evaluation& evaluation, const Evaluation& base) {
  const double weight = penalty_weight(base);
  if (evaluation.refused) {
    evaluation.objective = std::numeric_limits<double>::quiet_NaN();
    evaluation.score = base.objective + 10.0 * weight;
    return;
  }
  evaluation.score = evaluation.objective + weight * evaluation.violation;
}

// Whether `a` is a better result than `b`: feasible first, then the lower score.
bool better(const Evaluation& a, const Evaluation& b) {
  if (a.feasible() != b.feasible()) return a.feasible();
  return a.score < b.score;
}

json number_or_null(double value) { return std::isfinite(value) ? json(value) : json(nullptr); }

json values_json(const std::vector<double>& values) {
  json out = json::array();
  for (double v : values) out.push_back(v);
  return out;
}

json scored_json(const Scored& scored) {
  json out{{"objective", number_or_null(scored.evaluation.objective)},
           {"score", scored.evaluation.score},
           {"feasible", scored.evaluation.feasible()},
           {"violation", scored.evaluation.violation}};
  if (scored.suite) {
    json card = scorecard_to_json(*scored.suite, scored.card);
    out["rows"] = std::move(card["rows"]);
    out["summary"] = std::move(card["summary"]);
  } else {
    out["rows"] = json::array();
    out["summary"] = json::array();
  }
  return out;
}

const std::pair<std::string_view, GlobalSearch> kGlobals[] = {{"crs2", GlobalSearch::kCrs2},
                                                              {"esch", GlobalSearch::kEsch},
                                                              {"direct_l", GlobalSearch::kDirectL},
                                                              {"random", GlobalSearch::kRandom},
                                                              {"none", GlobalSearch::kNone}};
const std::pair<std::string_view, LocalSearch> kLocals[] = {{"bobyqa", LocalSearch::kBobyqa},
                                                            {"cobyla", LocalSearch::kCobyla},
                                                            {"none", LocalSearch::kNone}};
const std::pair<std::string_view, ParameterScale> kScales[] = {{"linear", ParameterScale::kLinear},
                                                               {"log", ParameterScale::kLog}};

json default_parameters(const std::vector<json>& documents) {
  json out = json::array({
      {{"pointer", {"/lqr/q/0", "/lqr/q/1"}}, {"range", {0.1, 100.0}}, {"scale", "log"}},
      {{"pointer", "/lqr/q/2"}, {"range", {0.1, 100.0}}, {"scale", "log"}},
      {{"pointer", "/lqr/r/0"}, {"range", {0.1, 10.0}}, {"scale", "log"}},
      {{"pointer", "/lqr/r/1"}, {"range", {0.1, 10.0}}, {"scale", "log"}},
  });
  const bool integrates = std::all_of(documents.begin(), documents.end(),
                                      [](const json& d) { return d["lqr"].contains("integral"); });
  if (integrates) {
    out.push_back({{"pointer", {"/lqr/integral/q/0", "/lqr/integral/q/1"}},
                   {"range", {0.1, 30.0}},
                   {"scale", "log"}});
  }
  const bool scales_time = std::all_of(documents.begin(), documents.end(), [](const json& d) {
    return d["trajectory"]["time_scaling"]["mode"] != "none";
  });
  if (scales_time) {
    out.push_back({{"pointer", "/trajectory/time_scaling/margin"},
                   {"range", {0.6, 0.95}},
                   {"scale", "linear"}});
  }
  return out;
}

// Checks `pointer` against every scenario's config and writes its path into the template:
// objects down to the number, or to the first array on the way, copied whole (a merge patch
// replaces arrays whole).
void add_pointer(const std::string& text, const std::string& where,
                 const std::vector<json>& documents, const std::vector<std::string>& names,
                 json& patch_template, bool& integer,
                 std::map<std::string, std::string>& differing) {
  json::json_pointer pointer;
  try {
    pointer = json::json_pointer(text);
  } catch (const json::exception&) {
    refuse(where, "'" + text + "' is not a JSON pointer (RFC 6901)");
  }
  for (std::size_t s = 0; s < documents.size(); ++s) {
    bool number = false;
    try {
      number = documents[s].contains(pointer) && documents[s].at(pointer).is_number();
    } catch (const json::exception&) {
      number = false;
    }
    if (!number) {
      refuse(where, "'" + text + "' names no number of the config of scenario '" + names[s] +
                        "' (with the base applied)");
    }
  }
  integer = documents[0].at(pointer).is_number_integer();
  // Walk down to the number or the first array.
  std::vector<std::string> tokens;
  for (json::json_pointer p = pointer; !p.empty(); p = p.parent_pointer())
    tokens.push_back(p.back());
  std::reverse(tokens.begin(), tokens.end());
  const json* source = &documents[0];
  json* target = &patch_template;
  std::string prefix;
  for (const std::string& token : tokens) {
    prefix += "/" + escape_pointer_token(token);
    source = &source->at(token);
    if (source->is_array()) {
      const json::json_pointer array_pointer(prefix);
      for (std::size_t s = 1; s < documents.size(); ++s) {
        if (documents[s].at(array_pointer) != *source) differing.emplace(prefix, where);
      }
      if (!(*target)[token].is_array()) (*target)[token] = *source;
      return;
    }
    target = &(*target)[token];
  }
}

TuneParameter decode_parameter(const json& item, const std::string& where,
                               const std::vector<json>& documents,
                               const std::vector<std::string>& names, json& patch_template,
                               std::set<std::string>& seen,
                               std::map<std::string, std::string>& differing) {
  const JsonFields fields(item, where, {"pointer", "range", "scale"});
  TuneParameter parameter;
  const json& pointer = fields.require("pointer");
  std::vector<std::pair<std::string, std::string>> pointers;  // text, where
  if (pointer.is_string()) {
    pointers.emplace_back(pointer.get<std::string>(), where + "/pointer");
  } else if (pointer.is_array() && !pointer.empty()) {
    for (std::size_t k = 0; k < pointer.size(); ++k) {
      const std::string at = where + "/pointer/" + std::to_string(k);
      if (!pointer[k].is_string()) refuse(at, "must be a JSON pointer (a string)");
      pointers.emplace_back(pointer[k].get<std::string>(), at);
    }
  } else {
    refuse(where + "/pointer", "must be a JSON pointer or a non-empty array of them (tied)");
  }
  for (const auto& [text, at] : pointers) {
    if (!seen.insert(text).second) refuse(at, "'" + text + "' is tuned twice");
    bool integer = false;
    add_pointer(text, at, documents, names, patch_template, integer, differing);
    parameter.integer = parameter.integer || integer;
    parameter.pointers.push_back(text);
  }
  std::array<double, 2> range{};
  fields.require("range");
  fields.numbers("range", range);
  parameter.lo = range[0];
  parameter.hi = range[1];
  if (!(parameter.lo < parameter.hi)) {
    refuse(where + "/range", "[lo, hi] must have lo below hi (an inverted or empty range)");
  }
  fields.choice("scale", parameter.scale, Names<ParameterScale>(kScales));
  if (parameter.scale == ParameterScale::kLog && parameter.lo <= 0.0) {
    refuse(where + "/range/0", "a log scale needs a range above 0");
  }
  return parameter;
}

std::vector<std::pair<std::string, double>> decode_figures(const json& figures,
                                                           const std::string& where) {
  if (!figures.is_object()) refuse(where, "must be an object of figure: weight");
  if (figures.empty()) refuse(where, "an objective needs at least one figure");
  std::vector<std::pair<std::string, double>> out;
  bool any = false;
  for (const auto& [key, weight] : figures.items()) {
    const std::string name = key;  // a named copy: clang 14 cannot capture a structured binding
    const std::string at = where + "/" + escape_pointer_token(name);
    const auto& known = summary_figures();
    if (std::none_of(known.begin(), known.end(), [&](const auto& f) { return f.first == name; }))
      refuse(at, "'" + name + "' is no scorecard figure");
    if (name.starts_with("compute_us"))
      refuse(at, "'" + name + "' is a timing of this machine: the search would not repeat");
    const double w = JsonFields::as_number(weight, at);
    any = any || w != 0.0;
    out.emplace_back(name, w);
  }
  if (!any) refuse(where, "an objective needs a figure with a weight other than 0");
  return out;
}

std::vector<TuneConstraint> decode_constraints(const json& constraints, const std::string& where) {
  if (!constraints.is_object()) refuse(where, "must be an object of figure: {max, max_ratio}");
  std::vector<TuneConstraint> out;
  for (const auto& [key, bound] : constraints.items()) {
    const std::string name = key;  // a named copy: clang 14 cannot capture a structured binding
    const std::string at = where + "/" + escape_pointer_token(name);
    const auto& known = summary_figures();
    if (std::none_of(known.begin(), known.end(), [&](const auto& f) { return f.first == name; }))
      refuse(at, "'" + name + "' is no scorecard figure");
    const JsonFields fields(bound, at, {"max", "max_ratio"});
    TuneConstraint constraint;
    constraint.figure = name;
    if (fields.find("max")) {
      double max = 0.0;
      fields.number("max", max);
      constraint.max = max;
    }
    if (fields.find("max_ratio")) {
      double ratio = 0.0;
      fields.number_in("max_ratio", ratio, 0.0, 1e6);
      if (ratio <= 0.0) refuse(at + "/max_ratio", "must be above 0");
      constraint.max_ratio = ratio;
    }
    if (!constraint.max && !constraint.max_ratio) refuse(at, "needs max or max_ratio");
    out.push_back(std::move(constraint));
  }
  return out;
}

}  // namespace

double parameter_value(const TuneParameter& parameter, double unit) {
  const double u = std::clamp(unit, 0.0, 1.0);
  double value = parameter.scale == ParameterScale::kLog
                     ? parameter.lo * std::pow(parameter.hi / parameter.lo, u)
                     : parameter.lo + u * (parameter.hi - parameter.lo);
  if (parameter.integer) value = std::round(value);
  return std::clamp(value, parameter.lo, parameter.hi);
}

double parameter_unit(const TuneParameter& parameter, double value) {
  const double v = std::clamp(value, parameter.lo, parameter.hi);
  const double u = parameter.scale == ParameterScale::kLog
                       ? std::log(v / parameter.lo) / std::log(parameter.hi / parameter.lo)
                       : (v - parameter.lo) / (parameter.hi - parameter.lo);
  return std::clamp(u, 0.0, 1.0);
}

namespace {

// The suite with the base as its one variant: decode_suite() checks both.
void decode_tune_suite(const JsonFields& root, const TuneLimits& limits, TuneSpec& spec) {
  const json& suite_document = root.object("suite");
  if (suite_document.contains("variants")) {
    refuse("/suite/variants", "a tune's suite has no variants: the base is the variant tuned");
  }
  spec.base = json::object();
  if (const json* base = root.find("base")) {
    if (!base->is_object()) refuse("/base", "must be a JSON merge patch object");
    spec.base = *base;
  }
  json with_base = suite_document;
  with_base["variants"] = json::array({{{"name", "base"}, {"patch", spec.base}}});
  try {
    spec.suite = decode_suite(with_base, limits.suite);
  } catch (const ApiError& error) {
    rethrow_in_document(error.status(), error.pointer(), error.what());
  } catch (const ConfigError& error) {
    rethrow_in_document(422, error.pointer(), error.what());
  }
}

// The robust plants (none without "robust"): the suite on all of them within the limit of
// steps, and every scenario's config with the base applied valid on each. Returns those configs.
std::vector<RunConfig> decode_robust(const JsonFields& root, const TuneLimits& limits,
                                     TuneSpec& spec) {
  std::optional<RobustOptions> robust;
  if (const json* value = root.find("robust")) {
    const JsonFields fields(*value, "/robust", {"motor_gain", "latency_steps"});
    RobustOptions options;
    fields.number_in("motor_gain", options.motor_gain, 0.0, 0.5);
    fields.integer("latency_steps", options.latency_steps, 0, 20);
    robust = options;
  }
  spec.robust = robust;
  const std::vector<Plant> plants = plants_of(robust);
  if (spec.suite.total_steps * static_cast<double>(plants.size()) > limits.suite.max_steps) {
    too_large("/robust", "the suite on " + std::to_string(plants.size()) + " plants asks for " +
                             std::to_string(static_cast<long long>(
                                 spec.suite.total_steps * static_cast<double>(plants.size()))) +
                             " control steps per evaluation, above the limit of " +
                             std::to_string(static_cast<long long>(limits.suite.max_steps)));
  }
  const std::vector<RunConfig> bases = base_configs(spec.suite);
  for (const RunConfig& base : bases) {
    for (const Plant& plant : plants) {
      try {
        validate(perturbed(base, plant));
      } catch (const ConfigError& error) {
        refuse(plant.gain_scale != 1.0 ? "/robust/motor_gain" : "/robust/latency_steps",
               std::string("the perturbed plant is refused: ") + error.what());
      }
    }
  }
  return bases;
}

// The parameters, checked against every scenario's config with the base applied (`bases`).
void decode_tune_parameters(const JsonFields& root, const std::vector<RunConfig>& bases,
                            TuneSpec& spec) {
  std::vector<json> documents;
  std::vector<std::string> names;
  for (std::size_t i = 0; i < bases.size(); ++i) {
    documents.push_back(encode_config(bases[i]));
    names.push_back(spec.suite.scenarios[i].name);
  }
  const json* parameters = root.find("parameters");
  const json defaults = parameters ? json() : default_parameters(documents);
  const json& list = parameters ? *parameters : defaults;
  if (!list.is_array() || list.empty()) {
    refuse("/parameters", "must be a non-empty array of {pointer, range, scale}");
  }
  if (list.size() > 32) too_large("/parameters", "at most 32 parameters");
  spec.patch_template = json::object();
  std::set<std::string> seen;
  std::map<std::string, std::string> differing;  // arrays the scenarios differ in -> where
  for (std::size_t k = 0; k < list.size(); ++k) {
    spec.parameters.push_back(decode_parameter(list[k], "/parameters/" + std::to_string(k),
                                               documents, names, spec.patch_template, seen,
                                               differing));
  }
  // A merge patch replaces an array whole: one the scenarios differ in (the sine path's R) is
  // the same for all of them only when every one of its entries is tuned.
  for (const auto& [prefix, where] : differing) {
    const json& array = documents[0].at(json::json_pointer(prefix));
    for (std::size_t e = 0; e < array.size(); ++e) {
      if (!seen.contains(prefix + "/" + std::to_string(e))) {
        refuse(where, "the scenarios differ in " + prefix +
                          ", which a merge patch replaces whole: tune every entry of it, or "
                          "give the scenarios their own tunes");
      }
    }
  }
}

// The objective and its constraints.
void decode_objective(const JsonFields& root, TuneSpec& spec) {
  json objective = {{"figures", {{"mean_error_after_2s", 1.0}, {"path_deviation_rms", 1.0}}},
                    {"constraints",
                     {{"saturated_fraction", {{"max", 0.02}}},
                      {"smoothness", {{"max_ratio", 1.5}}},
                      {"time_to_finish", {{"max_ratio", 1.5}}}}}};
  if (const json* given = root.find("objective")) {
    const JsonFields fields(*given, "/objective", {"figures", "constraints"});
    objective["figures"] = fields.require("figures");
    if (const json* constraints = fields.find("constraints"))
      objective["constraints"] = *constraints;
  }
  spec.objective = decode_figures(objective["figures"], "/objective/figures");
  spec.constraints = decode_constraints(objective["constraints"], "/objective/constraints");
}

// The budget, the seed and the search.
void decode_search(const JsonFields& root, const TuneLimits& limits, TuneSpec& spec) {
  if (const json* budget = root.find("budget")) {
    const JsonFields fields(*budget, "/budget", {"evaluations", "seconds"});
    double evaluations = static_cast<double>(spec.search.budget.evaluations);
    fields.number("evaluations", evaluations);
    if (evaluations < 1.0 || evaluations != std::floor(evaluations))
      refuse("/budget/evaluations", "must be a whole number of at least 1");
    if (evaluations > static_cast<double>(limits.max_evaluations)) {
      too_large("/budget/evaluations",
                "at most " + std::to_string(limits.max_evaluations) + " evaluations per tune");
    }
    spec.search.budget.evaluations = static_cast<std::size_t>(evaluations);
    fields.number("seconds", spec.search.budget.seconds);
    if (!(spec.search.budget.seconds > 0.0)) refuse("/budget/seconds", "must be above 0");
    if (spec.search.budget.seconds > limits.max_seconds) {
      too_large(
          "/budget/seconds",
          "at most " + std::to_string(static_cast<long long>(limits.max_seconds)) + " s per tune");
    }
  }
  if (const json* seed = root.find("seed")) spec.search.seed = seed_at(*seed, "/seed");
  if (const json* search = root.find("search")) {
    const JsonFields fields(*search, "/search", {"global", "local", "global_share"});
    fields.choice("global", spec.search.global, Names<GlobalSearch>(kGlobals));
    fields.choice("local", spec.search.local, Names<LocalSearch>(kLocals));
    fields.number_in("global_share", spec.search.global_share, 0.0, 1.0);
  }
}

// Validation seeds: none the search sees; by default the two after its largest.
void decode_validation_seeds(const JsonFields& root, const TuneLimits& limits, TuneSpec& spec) {
  if (const json* seeds = root.find("validation_seeds")) {
    if (!seeds->is_array() || seeds->empty())
      refuse("/validation_seeds", "must be a non-empty array of seeds");
    if (seeds->size() > limits.suite.max_seeds) {
      too_large("/validation_seeds",
                "at most " + std::to_string(limits.suite.max_seeds) + " seeds");
    }
    for (std::size_t k = 0; k < seeds->size(); ++k) {
      const std::string at = "/validation_seeds/" + std::to_string(k);
      const std::uint64_t seed = seed_at((*seeds)[k], at);
      if (std::find(spec.suite.seeds.begin(), spec.suite.seeds.end(), seed) !=
          spec.suite.seeds.end()) {
        refuse(at, "is a seed of the search: validation seeds are ones it never sees");
      }
      spec.validation_seeds.push_back(seed);
    }
  } else {
    const std::uint64_t last = *std::max_element(spec.suite.seeds.begin(), spec.suite.seeds.end());
    spec.validation_seeds = {last + 1, last + 2};
  }
}

}  // namespace

TuneSpec decode_tune(const json& document, const TuneLimits& limits) {
  const JsonFields root(document, "",
                        {"suite", "base", "parameters", "objective", "budget", "seed", "search",
                         "validation_seeds", "robust"});
  TuneSpec spec;
  decode_tune_suite(root, limits, spec);
  const std::vector<RunConfig> bases = decode_robust(root, limits, spec);
  decode_tune_parameters(root, bases, spec);
  decode_objective(root, spec);
  decode_search(root, limits, spec);
  decode_validation_seeds(root, limits, spec);
  return spec;
}

namespace {

// One search under way: its trace, its best and its clock, shared by the stages; each
// evaluation goes through run_one(), which keeps the trace and tells on_step.
class SearchRun {
 public:
  SearchRun(const std::vector<TuneParameter>& parameters, const Evaluate& evaluate,
            const SearchOptions& options, const std::function<void(const TraceEntry&)>& on_step,
            const std::atomic<bool>* cancel)
      : parameters_(parameters),
        evaluate_(evaluate),
        options_(options),
        on_step_(on_step),
        cancel_(cancel),
        begin_(Clock::now()) {}

  // [s] since the search began.
  double elapsed() const { return std::chrono::duration<double>(Clock::now() - begin_).count(); }

  // Stops before an evaluation: cancelled, out of evaluations or of seconds.
  bool should_stop() {
    if (!result_.stopped.empty()) return true;
    if (cancel_ && cancel_->load()) {
      result_.stopped = "cancelled";
    } else if (result_.trace.size() >= options_.budget.evaluations) {
      result_.stopped = "evaluations";
    } else if (elapsed() >= options_.budget.seconds) {
      result_.stopped = "seconds";
    }
    return !result_.stopped.empty();
  }

  // Evaluates the point `unit` of the unit box; returns its score (a non-finite one as the
  // largest double, so that the algorithms can compare it).
  double run_one(const std::vector<double>& unit, const char* stage) {
    TraceEntry entry;
    entry.evaluation = result_.trace.size() + 1;
    entry.stage = stage;
    entry.started = elapsed();
    for (std::size_t k = 0; k < parameters_.size(); ++k)
      entry.values.push_back(parameter_value(parameters_[k], unit[k]));
    entry.result = evaluate_(entry.values);
    if (!std::isfinite(entry.result.score)) entry.result.score = std::numeric_limits<double>::max();
    if (!result_.best || better(entry.result, result_.trace[*result_.best].result)) {
      result_.best = result_.trace.size();
    }
    entry.best_score = result_.best == result_.trace.size()
                           ? entry.result.score
                           : result_.trace[*result_.best].result.score;
    result_.trace.push_back(entry);
    units_.push_back(unit);
    if (on_step_) on_step_(result_.trace.back());
    return entry.result.score;
  }

  // Uniform random points from `unit` on, until `max_evaluations` are done or the budget stops.
  void random_stage(std::vector<double> unit, std::size_t max_evaluations) {
    std::mt19937_64 random(options_.seed);
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    while (result_.trace.size() < max_evaluations && !should_stop()) {
      run_one(unit, "global");
      for (double& u : unit) u = uniform(random);
    }
  }

  // One NLopt stage over the unit box from `from`; a local one starts with steps of 0.1 and
  // stops on steps under 1e-4.
  void nlopt_stage(nlopt::algorithm algorithm, const char* stage, std::size_t max_evaluations,
                   std::vector<double> from, bool local) {
    stage_ = stage;
    const auto n = static_cast<unsigned>(parameters_.size());
    nlopt::opt opt(algorithm, n);
    opt.set_lower_bounds(std::vector<double>(n, 0.0));
    opt.set_upper_bounds(std::vector<double>(n, 1.0));
    opt.set_min_objective(objective, this);
    opt.set_maxeval(static_cast<int>(max_evaluations));
    if (local) {
      opt.set_initial_step(0.1);
      opt.set_xtol_abs(1e-4);
    }
    double value = 0.0;
    try {
      opt.optimize(from, value);
    } catch (const nlopt::forced_stop&) {
      // the budget ran out or the search was cancelled
    } catch (const std::exception&) {
      // roundoff-limited or a failure of the algorithm: the trace so far stands
    }
  }

  std::size_t evaluations() const { return result_.trace.size(); }
  // The unit point of the best evaluation, `otherwise` before the first.
  std::vector<double> best_unit(const std::vector<double>& otherwise) const {
    return result_.best ? units_[*result_.best] : otherwise;
  }

  // The result, with why it stopped when no budget stopped it.
  SearchResult finish() {
    if (result_.stopped.empty()) {
      result_.stopped =
          result_.trace.size() >= options_.budget.evaluations ? "evaluations" : "converged";
    }
    result_.seconds = elapsed();
    return std::move(result_);
  }

 private:
  // The NLopt objective: stops by nlopt::forced_stop, which optimize() rethrows.
  static double objective(const std::vector<double>& unit, std::vector<double>& /*grad*/,
                          void* data) {
    SearchRun& run = *static_cast<SearchRun*>(data);
    if (run.should_stop()) throw nlopt::forced_stop();
    return run.run_one(unit, run.stage_);
  }

  const std::vector<TuneParameter>& parameters_;
  const Evaluate& evaluate_;
  const SearchOptions& options_;
  const std::function<void(const TraceEntry&)>& on_step_;
  const std::atomic<bool>* cancel_;
  Clock::time_point begin_;
  const char* stage_ = "global";  // the NLopt stage's, for the trace
  SearchResult result_;
  std::vector<std::vector<double>> units_;  // per trace entry
};

nlopt::algorithm global_algorithm(GlobalSearch global) {
  return global == GlobalSearch::kCrs2   ? nlopt::GN_CRS2_LM
         : global == GlobalSearch::kEsch ? nlopt::GN_ESCH
                                         : nlopt::GN_DIRECT_L;
}

}  // namespace

SearchResult search(const std::vector<TuneParameter>& parameters, const std::vector<double>& start,
                    const Evaluate& evaluate, const SearchOptions& options,
                    const std::function<void(const TraceEntry&)>& on_step,
                    const std::atomic<bool>* cancel) {
  const std::size_t n = parameters.size();
  if (n == 0) throw std::invalid_argument("search: no parameters");
  SearchRun run(parameters, evaluate, options, on_step, cancel);
  std::vector<double> x(n);
  for (std::size_t k = 0; k < n; ++k) x[k] = parameter_unit(parameters[k], start[k]);

  const std::size_t budget = options.budget.evaluations;
  const std::size_t global_evaluations =
      options.local == LocalSearch::kNone
          ? budget
          : static_cast<std::size_t>(
                std::lround(options.global_share * static_cast<double>(budget)));

  // The global stage; the random one evaluates the start first, as the NLopt stages do.
  if (options.global == GlobalSearch::kRandom) {
    run.random_stage(x, global_evaluations);
  } else if (options.global != GlobalSearch::kNone && global_evaluations > 0) {
    nlopt::srand(options.seed);
    run.nlopt_stage(global_algorithm(options.global), "global", global_evaluations, x, false);
  }

  // The local polish from the best point so far, on what is left.
  if (options.local != LocalSearch::kNone && !run.should_stop()) {
    run.nlopt_stage(options.local == LocalSearch::kBobyqa ? nlopt::LN_BOBYQA : nlopt::LN_COBYLA,
                    "local", budget - run.evaluations(), run.best_unit(x), true);
  }
  return run.finish();
}

json trace_entry_to_json(const TraceEntry& entry) {
  return json{{"evaluation", entry.evaluation},
              {"stage", entry.stage},
              {"values", values_json(entry.values)},
              {"objective", number_or_null(entry.result.objective)},
              {"score", entry.result.score},
              {"feasible", entry.result.feasible()},
              {"best", entry.best_score}};
}

namespace {

// The patch of a candidate: its values written into the template at every pointer.
json candidate_patch(const TuneSpec& spec, const std::vector<double>& values) {
  json patch = spec.patch_template;
  for (std::size_t k = 0; k < spec.parameters.size(); ++k) {
    for (const std::string& pointer : spec.parameters[k].pointers) {
      json& slot = patch[json::json_pointer(pointer)];
      if (spec.parameters[k].integer) {
        slot = static_cast<long long>(values[k]);
      } else {
        slot = values[k];
      }
    }
  }
  return patch;
}

// Scores patches over the base on the tune's plants.
struct PatchScorer {
  explicit PatchScorer(const TuneSpec& tune)
      : spec(tune), plants(plants_of(tune.robust)), bases(base_configs(tune.suite)) {}

  const TuneSpec& spec;
  std::vector<Plant> plants;
  std::vector<RunConfig> bases;

  // `patch` over the base on `seeds`, judged against `base` (itself when null).
  Scored score_patch(const json& patch, const std::vector<std::uint64_t>& seeds,
                     const Scored* base) const {
    Scored scored;
    scored.suite = candidate_suite(spec, bases, plants, patch, seeds);
    if (!scored.suite) {
      scored.evaluation.refused = true;
    } else {
      // An evaluation runs to its end: a cancel is seen before the next one.
      scored.card = run_suite(*scored.suite);
      scored.evaluation = judge(spec, scored.card, base ? base->card : scored.card);
    }
    const Evaluation reference = base ? base->evaluation : scored.evaluation;
    score(scored.evaluation, reference);
    return scored;
  }
};

// The search's start: each parameter's value (its first pointer's) in the first scenario's
// config with the base applied.
std::vector<double> start_values(const TuneSpec& spec, const RunConfig& base) {
  const json document = encode_config(base);
  std::vector<double> start;
  for (const TuneParameter& parameter : spec.parameters) {
    start.push_back(document.at(json::json_pointer(parameter.pointers[0])).get<double>());
  }
  return start;
}

json parameters_json(const std::vector<TuneParameter>& tuned) {
  json parameters = json::array();
  for (const TuneParameter& parameter : tuned) {
    json pointers = json::array();
    for (const std::string& pointer : parameter.pointers) pointers.push_back(pointer);
    parameters.push_back({{"pointer", std::move(pointers)},
                          {"range", {parameter.lo, parameter.hi}},
                          {"scale", parameter.scale == ParameterScale::kLog ? "log" : "linear"}});
  }
  return parameters;
}

// The best and the base on the seeds the search never saw (not after a cancel).
json validation_json(const PatchScorer& scorer, const json& best_patch,
                     const std::atomic<bool>* cancel) {
  json validation{{"seeds", scorer.spec.validation_seeds}};
  if (!(cancel && cancel->load())) {
    const Scored base = scorer.score_patch(json::object(), scorer.spec.validation_seeds, nullptr);
    const Scored best = scorer.score_patch(best_patch, scorer.spec.validation_seeds, &base);
    validation["base"] = scored_json(base);
    validation["best"] = scored_json(best);
  }
  return validation;
}

}  // namespace

json run_tune(const TuneSpec& spec, const std::function<void(const TraceEntry&)>& on_step,
              const std::atomic<bool>* cancel) {
  const PatchScorer scorer(spec);
  const Scored base = scorer.score_patch(json::object(), spec.suite.seeds, nullptr);
  const std::vector<double> start = start_values(spec, scorer.bases[0]);

  Scored best = base;
  std::vector<double> best_values = start;
  bool have_best = false;
  const Evaluate evaluate = [&](const std::vector<double>& values) {
    Scored scored = scorer.score_patch(candidate_patch(spec, values), spec.suite.seeds, &base);
    const Evaluation evaluation = scored.evaluation;
    if (!have_best || better(evaluation, best.evaluation)) {
      best = std::move(scored);
      best_values = values;
      have_best = true;
    }
    return evaluation;
  };
  const SearchResult found = search(spec.parameters, start, evaluate, spec.search, on_step, cancel);

  json trace = json::array();
  for (const TraceEntry& entry : found.trace) trace.push_back(trace_entry_to_json(entry));
  const json best_patch = have_best ? candidate_patch(spec, best_values) : json::object();
  json variant_patch = spec.base;
  variant_patch.merge_patch(best_patch);
  json best_json = scored_json(best);
  best_json["patch"] = best_patch;
  best_json["variant_patch"] = std::move(variant_patch);
  best_json["values"] = values_json(best_values);
  json base_json = scored_json(base);
  base_json["values"] = values_json(start);

  return json{{"parameters", parameters_json(spec.parameters)},
              {"best", std::move(best_json)},
              {"base", std::move(base_json)},
              {"trace", std::move(trace)},
              {"validation", validation_json(scorer, best_patch, cancel)},
              {"evaluations", found.trace.size()},
              {"seconds", found.seconds},
              {"stopped", found.stopped}};
}

}  // namespace ddrive::api
