#include "ddrive/api/scorecard.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <set>

#include "ddrive/api/config_json.h"
#include "ddrive/api/json_fields.h"
#include "ddrive/api/problem.h"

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

double percentile(std::vector<double>& values, double share) {
  if (values.empty()) return 0.0;
  const std::size_t index =
      std::min(values.size() - 1,
               static_cast<std::size_t>(std::ceil(share * static_cast<double>(values.size()))) - 1);
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(index),
                   values.end());
  return values[index];
}

// The figures the summary compares, and which way is better.
struct Figure {
  const char* name;
  bool higher_is_better;
  std::optional<double> (*of)(const ScoreSummary&);
};

constexpr Figure kFigures[] = {
    {"rms_error", false,
     [](const ScoreSummary& s) -> std::optional<double> { return s.rms_error; }},
    {"mean_error_after_2s", false,
     [](const ScoreSummary& s) -> std::optional<double> { return s.mean_error_after_2s; }},
    {"max_error", false,
     [](const ScoreSummary& s) -> std::optional<double> { return s.max_error; }},
    {"final_error", false,
     [](const ScoreSummary& s) -> std::optional<double> { return s.final_error; }},
    {"path_deviation_rms", false,
     [](const ScoreSummary& s) -> std::optional<double> { return s.path_deviation_rms; }},
    {"saturated_fraction", false,
     [](const ScoreSummary& s) -> std::optional<double> { return s.saturated_fraction; }},
    {"effort", false, [](const ScoreSummary& s) -> std::optional<double> { return s.effort; }},
    {"smoothness", false,
     [](const ScoreSummary& s) -> std::optional<double> { return s.smoothness; }},
    {"time_to_finish", false,
     [](const ScoreSummary& s) -> std::optional<double> { return s.time_to_finish; }},
    {"waypoint_share", true,
     [](const ScoreSummary& s) -> std::optional<double> { return s.waypoint_share; }},
    {"compute_us_mean", false,
     [](const ScoreSummary& s) -> std::optional<double> { return s.compute_us_mean; }},
    {"compute_us_p99", false,
     [](const ScoreSummary& s) -> std::optional<double> { return s.compute_us_p99; }},
};

// The variant best on each figure (the first of equals), or none when no variant has it.
std::vector<std::optional<std::size_t>> best_per_figure(const Scorecard& card) {
  std::vector<std::optional<std::size_t>> best;
  for (const Figure& figure : kFigures) {
    std::optional<std::size_t> pick;
    std::optional<double> value;
    for (std::size_t i = 0; i < card.summary.size(); ++i) {
      const std::optional<double> v = figure.of(card.summary[i]);
      if (!v) continue;
      if (!value || (figure.higher_is_better ? *v > *value : *v < *value)) {
        value = v;
        pick = i;
      }
    }
    best.push_back(pick);
  }
  return best;
}

json optional_number(const std::optional<double>& value) {
  return value ? json(*value) : json(nullptr);
}

std::string fixed(double value, int decimals) {
  char buffer[64];
  const auto result =
      std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::fixed, decimals);
  return std::string(buffer, result.ptr);
}

// A CSV field: quoted when it holds a comma, a quote or a line break.
std::string csv_field(const std::string& text) {
  if (text.find_first_of(",\"\n\r") == std::string::npos) return text;
  std::string out = "\"";
  for (char c : text) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

}  // namespace

std::optional<double> summary_figure(const ScoreSummary& summary, std::string_view name) {
  for (const Figure& figure : kFigures) {
    if (name == figure.name) return figure.of(summary);
  }
  return std::nullopt;
}

const std::vector<std::pair<std::string, bool>>& summary_figures() {
  static const std::vector<std::pair<std::string, bool>> names = [] {
    std::vector<std::pair<std::string, bool>> out;
    for (const Figure& figure : kFigures) out.emplace_back(figure.name, figure.higher_is_better);
    return out;
  }();
  return names;
}

const RunConfig& Suite::config(std::size_t scenario, std::size_t variant, std::size_t seed) const {
  return configs[(scenario * variants.size() + variant) * seeds.size() + seed];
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

  suite.configs.reserve(suite.scenarios.size() * suite.variants.size() * suite.seeds.size());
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
        patched = patch_config(base, variant.patch);
      } catch (const ConfigError& error) {
        // Name the patch's own field when it has the one that failed, else the patch.
        std::string pointer = "/variants/" + std::to_string(j) + "/patch";
        if (names_a_value(variant.patch, error.pointer())) pointer += error.pointer();
        refuse(pointer, "on scenario '" + scenario.name + "': " + error.what());
      }
      for (const std::uint64_t seed : suite.seeds) {
        RunConfig config = patched;
        if (config.plant) config.plant->seed = seed;
        suite.total_steps += std::max(1.0, std::round(config.duration / config.dt));
        suite.configs.push_back(std::move(config));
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

ScoreRow score_run(const RunConfig& config) {
  Controller controller(config);
  SimulatedPlant plant(controller.config());
  std::vector<double> times;  // [s] per step
  times.reserve(static_cast<std::size_t>(controller.total_steps()) + 1);
  for (;;) {
    double elapsed = 0.0;
    if (!step_simulation(controller, plant, &elapsed)) break;
    times.push_back(elapsed);
  }
  ScoreRow row;
  row.metrics = controller.metrics();
  if (!times.empty()) {
    double sum = 0.0;
    for (double t : times) sum += t;
    row.compute_us_mean = 1e6 * sum / static_cast<double>(times.size());
    row.compute_us_p99 = 1e6 * percentile(times, 0.99);
  }
  return row;
}

Scorecard run_suite(const Suite& suite,
                    const std::function<void(std::size_t, std::size_t)>& progress,
                    const std::atomic<bool>* cancel) {
  Scorecard card;
  const std::size_t total = suite.run_count();
  card.rows.reserve(total);
  for (std::size_t i = 0; i < suite.scenarios.size(); ++i) {
    for (std::size_t j = 0; j < suite.variants.size(); ++j) {
      for (std::size_t s = 0; s < suite.seeds.size(); ++s) {
        if (cancel && cancel->load()) break;
        ScoreRow row = score_run(suite.config(i, j, s));
        row.scenario = i;
        row.variant = j;
        row.seed = suite.seeds[s];
        card.rows.push_back(row);
        if (progress) progress(card.rows.size(), total);
      }
    }
  }

  for (std::size_t j = 0; j < suite.variants.size(); ++j) {
    ScoreSummary summary;
    summary.variant = j;
    double finish_sum = 0.0;
    double deviation_sum = 0.0;
    std::size_t with_goals = 0;
    std::size_t paths = 0;
    for (const ScoreRow& row : card.rows) {
      if (row.variant != j) continue;
      const RunMetrics& m = row.metrics;
      ++summary.rows;
      summary.rms_error += m.rms_error;
      summary.mean_error_after_2s += m.mean_error_after_2s;
      summary.max_error += m.max_error;
      summary.final_error += m.final_error;
      summary.saturated_fraction += m.saturated_fraction;
      summary.effort += m.effort;
      summary.smoothness += m.smoothness;
      summary.compute_us_mean += row.compute_us_mean;
      summary.compute_us_p99 += row.compute_us_p99;
      if (m.path_deviation_rms) {
        ++paths;
        deviation_sum += *m.path_deviation_rms;
      }
      if (m.time_to_finish) {
        ++summary.finished;
        finish_sum += *m.time_to_finish;
      }
      if (m.waypoint_count > 0) {
        ++with_goals;
        summary.waypoint_share += static_cast<double>(m.waypoints_reached) / m.waypoint_count;
      }
    }
    if (summary.rows > 0) {
      const double n = static_cast<double>(summary.rows);
      for (double* figure :
           {&summary.rms_error, &summary.mean_error_after_2s, &summary.max_error,
            &summary.final_error, &summary.saturated_fraction, &summary.effort, &summary.smoothness,
            &summary.compute_us_mean, &summary.compute_us_p99}) {
        *figure /= n;
      }
    }
    if (summary.finished > 0)
      summary.time_to_finish = finish_sum / static_cast<double>(summary.finished);
    if (with_goals > 0) summary.waypoint_share /= static_cast<double>(with_goals);
    if (paths > 0) summary.path_deviation_rms = deviation_sum / static_cast<double>(paths);
    card.summary.push_back(summary);
  }
  return card;
}

json scorecard_to_json(const Suite& suite, const Scorecard& card) {
  json rows = json::array();
  for (const ScoreRow& row : card.rows) {
    const RunMetrics& m = row.metrics;
    rows.push_back({
        {"scenario", suite.scenarios[row.scenario].name},
        {"variant", suite.variants[row.variant].name},
        {"seed", row.seed},
        {"rms_error", m.rms_error},
        {"mean_error_after_2s", m.mean_error_after_2s},
        {"max_error", m.max_error},
        {"final_error", m.final_error},
        {"path_deviation_rms", optional_number(m.path_deviation_rms)},
        {"saturated_fraction", m.saturated_fraction},
        {"effort", m.effort},
        {"smoothness", m.smoothness},
        {"time_to_finish", optional_number(m.time_to_finish)},
        {"waypoints_reached", m.waypoints_reached},
        {"waypoint_count", m.waypoint_count},
        {"stop_reason", std::string(stop_reason_name(m.stop_reason))},
        {"steps", m.steps},
        {"compute_us_mean", row.compute_us_mean},
        {"compute_us_p99", row.compute_us_p99},
    });
  }
  json summary = json::array();
  for (const ScoreSummary& s : card.summary) {
    summary.push_back({
        {"variant", suite.variants[s.variant].name},
        {"rows", s.rows},
        {"rms_error", s.rms_error},
        {"mean_error_after_2s", s.mean_error_after_2s},
        {"max_error", s.max_error},
        {"final_error", s.final_error},
        {"path_deviation_rms", optional_number(s.path_deviation_rms)},
        {"saturated_fraction", s.saturated_fraction},
        {"effort", s.effort},
        {"smoothness", s.smoothness},
        {"time_to_finish", optional_number(s.time_to_finish)},
        {"finished", s.finished},
        {"waypoint_share", s.waypoint_share},
        {"compute_us_mean", s.compute_us_mean},
        {"compute_us_p99", s.compute_us_p99},
    });
  }
  json best = json::object();
  const std::vector<std::optional<std::size_t>> picks = best_per_figure(card);
  for (std::size_t f = 0; f < std::size(kFigures); ++f) {
    best[kFigures[f].name] =
        picks[f] ? json(suite.variants[card.summary[*picks[f]].variant].name) : json(nullptr);
  }
  return json{
      {"rows", std::move(rows)}, {"summary", std::move(summary)}, {"best", std::move(best)}};
}

std::string scorecard_markdown(const Suite& suite, const Scorecard& card) {
  const std::vector<std::optional<std::size_t>> picks = best_per_figure(card);
  std::string out =
      "| variant | RMS error [mm] | mean error after 2 s [mm] | max error [mm] | final error [mm] "
      "| "
      "path RMS [mm] | saturated [%] | effort | smoothness [rad/s^2] | time to finish [s] | "
      "waypoints [%] | compute mean / p99 [us] |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  // One cell, in bold when this variant is the best on the figure.
  const auto cell = [&](std::size_t summary_index, std::size_t figure, std::string_view text) {
    const bool best = picks[figure] == summary_index;
    out.append(" | ").append(best ? "**" : "").append(text).append(best ? "**" : "");
  };
  for (std::size_t i = 0; i < card.summary.size(); ++i) {
    const ScoreSummary& s = card.summary[i];
    out.append("| ").append(suite.variants[s.variant].name);
    cell(i, 0, fixed(1e3 * s.rms_error, 1));
    cell(i, 1, fixed(1e3 * s.mean_error_after_2s, 1));
    cell(i, 2, fixed(1e3 * s.max_error, 1));
    cell(i, 3, fixed(1e3 * s.final_error, 1));
    cell(i, 4, s.path_deviation_rms ? fixed(1e3 * *s.path_deviation_rms, 1) : std::string("-"));
    cell(i, 5, fixed(1e2 * s.saturated_fraction, 1));
    cell(i, 6, fixed(s.effort, 3));
    cell(i, 7, fixed(s.smoothness, 2));
    cell(i, 8, s.time_to_finish ? fixed(*s.time_to_finish, 2) : std::string("-"));
    cell(i, 9, fixed(1e2 * s.waypoint_share, 1));
    out.append(" | ").append(fixed(s.compute_us_mean, 2)).append(" / ");
    out.append(fixed(s.compute_us_p99, 2)).append(" |\n");
  }

  // Per scenario, over the seeds: the tracking error, the saturation, the waypoints.
  out.append("\n| scenario |");
  std::string rule = "|---|";
  for (const SuiteVariant& variant : suite.variants) {
    out.append(" ").append(variant.name).append(" |");
    rule.append("---|");
  }
  out.append("\n").append(rule).append("\n");
  for (std::size_t i = 0; i < suite.scenarios.size(); ++i) {
    out.append("| ").append(suite.scenarios[i].name).append(" |");
    for (std::size_t j = 0; j < suite.variants.size(); ++j) {
      double error = 0.0, saturated = 0.0, reached = 0.0;
      int count = 0, rows = 0;
      for (const ScoreRow& row : card.rows) {
        if (row.scenario != i || row.variant != j) continue;
        error += row.metrics.path_deviation_rms.value_or(row.metrics.mean_error_after_2s);
        saturated += row.metrics.saturated_fraction;
        reached += row.metrics.waypoints_reached;
        count = row.metrics.waypoint_count;
        ++rows;
      }
      if (rows == 0) {
        out.append(" - |");
        continue;
      }
      out.append(" ").append(fixed(1e3 * error / rows, 1)).append(" mm");
      if (saturated > 0.0)
        out.append(", ").append(fixed(1e2 * saturated / rows, 0)).append(" % sat.");
      if (count > 0) {
        const bool whole = reached / rows == std::floor(reached / rows);
        out.append(", ").append(fixed(reached / rows, whole ? 0 : 1)).append("/");
        out.append(std::to_string(count));
      }
      out.append(" |");
    }
    out.append("\n");
  }
  return out;
}

std::string scorecard_csv(const Suite& suite, const Scorecard& card) {
  std::string out =
      "scenario,variant,seed,rms_error,mean_error_after_2s,max_error,final_error,"
      "path_deviation_rms,saturated_fraction,effort,smoothness,time_to_finish,waypoints_reached,"
      "waypoint_count,"
      "stop_reason,steps,compute_us_mean,compute_us_p99\n";
  const auto number = [&](double value) {
    char buffer[32];
    const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
    out.append(buffer, result.ptr);
  };
  for (const ScoreRow& row : card.rows) {
    const RunMetrics& m = row.metrics;
    out += csv_field(suite.scenarios[row.scenario].name) + ',';
    out += csv_field(suite.variants[row.variant].name) + ',';
    out += std::to_string(row.seed) + ',';
    for (double value : {m.rms_error, m.mean_error_after_2s, m.max_error, m.final_error}) {
      number(value);
      out += ',';
    }
    if (m.path_deviation_rms) number(*m.path_deviation_rms);
    out += ',';
    for (double value : {m.saturated_fraction, m.effort, m.smoothness}) {
      number(value);
      out += ',';
    }
    if (m.time_to_finish) number(*m.time_to_finish);
    out += ',' + std::to_string(m.waypoints_reached) + ',' + std::to_string(m.waypoint_count) + ',';
    out += std::string(stop_reason_name(m.stop_reason)) + ',' + std::to_string(m.steps) + ',';
    number(row.compute_us_mean);
    out += ',';
    number(row.compute_us_p99);
    out += '\n';
  }
  return out;
}

}  // namespace ddrive::api
