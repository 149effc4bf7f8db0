// The scorecard: scenario suites x controller variants x seeds, one row of figures each, the
// table controllers are compared by.
//
//   {"scenarios": [{"name": "...", "config": {...a run config...}}, ...],
//    "variants":  [{"name": "report LQR", "patch": {}}, {"name": "Q x10", "patch": {...}}],
//    "seeds":     [1, 2, 3]}
//
// A variant is a JSON merge patch (RFC 7396) applied to each scenario's config; a seed
// overrides /plant/seed of a scenario on the realistic plant (the report's plants draw
// nothing at random, so their rows repeat per seed).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "ddrive/core/controller.h"

namespace ddrive::api {

struct SuiteLimits {
  std::size_t max_scenarios = 64;
  std::size_t max_variants = 24;
  std::size_t max_seeds = 16;
  double max_steps = 1e6;  // over every run of the suite
};

struct SuiteScenario {
  std::string name;
  nlohmann::json config;  // the document as given
};

struct SuiteVariant {
  std::string name;
  nlohmann::json patch;  // a JSON merge patch of the config
};

// One run of a suite: a scenario x variant x seed. A scenario whose plant draws nothing at
// random (no `plant`: the report's ideal or constrained robot) runs once per variant, with the
// first seed, and stands for all the seeds: `weight` is how many rows of the full grid it is.
struct SuiteRun {
  std::size_t scenario = 0;
  std::size_t variant = 0;
  std::uint64_t seed = 0;
  double weight = 1.0;
  RunConfig config;
};

// A decoded suite with every run's config resolved and validated.
struct Suite {
  std::vector<SuiteScenario> scenarios;
  std::vector<SuiteVariant> variants;
  std::vector<std::uint64_t> seeds;
  std::vector<SuiteRun> runs;  // scenario-major, then variant, then seed
  double total_steps = 0;      // duration / dt summed over the runs (an upper bound)

  std::size_t run_count() const { return runs.size(); }
  // The config of (scenario, variant, seeds[seed]); for a scenario that runs once, the one
  // config whatever the seed.
  const RunConfig& config(std::size_t scenario, std::size_t variant, std::size_t seed) const;
  // How many runs the scenario has: its variants, or its variants x seeds.
  std::size_t runs_of(std::size_t scenario) const;
};

// Decodes and checks a suite: names, patches, seeds, and every scenario x variant x seed
// config, before anything runs.
// @throws ApiError 422 naming the field by JSON pointer inside the suite (a variant's patch
//         that breaks a scenario is named at /variants/j/patch/..., with the scenario in the
//         message).
// @throws ApiError 413 naming the limit when the suite is larger than `limits` allow.
Suite decode_suite(const nlohmann::json& document, const SuiteLimits& limits = {});

// One run's figures.
struct ScoreRow {
  std::size_t scenario = 0;
  std::size_t variant = 0;
  std::uint64_t seed = 0;
  double weight = 1.0;  // the rows of the full grid it stands for (SuiteRun::weight)
  RunMetrics metrics;
  double compute_us_mean = 0.0;  // [us], the controller's own time per step
  double compute_us_p99 = 0.0;   // [us]
};

// One variant's figures, each the mean over its rows weighted by what each stands for (so a
// scenario that ran once counts as often as one that ran per seed), over the rows that have
// the figure (time_to_finish: those that finished; path_deviation_rms: paths; waypoint_share:
// rows with goals); compute_us_p99 is the 99th percentile over every step of its rows.
struct ScoreSummary {
  std::size_t variant = 0;
  std::size_t rows = 0;  // runs
  double rms_error = 0.0;
  double mean_error_after_2s = 0.0;
  double max_error = 0.0;
  double final_error = 0.0;
  double saturated_fraction = 0.0;
  double effort = 0.0;
  double smoothness = 0.0;
  std::optional<double> path_deviation_rms;  // over the path rows
  std::optional<double> time_to_finish;
  std::size_t finished = 0;     // runs that reached their goal
  double waypoint_share = 0.0;  // mean of waypoints_reached / waypoint_count, over rows with goals
  double compute_us_mean = 0.0;
  double compute_us_p99 = 0.0;
};

// One figure of the scorecard: the one table that aggregation, `best`, the JSON, the Markdown,
// the CSV and the dashboard (GET /api/v1/scorecard/figures) all read.
struct Figure {
  std::string_view name;   // key in the rows, the summary and `best`; CSV column
  std::string_view label;  // what a table titles its column, without the unit
  std::string_view unit;   // of the value as shown (after display_scale), empty for none
  bool higher_is_better;
  double display_scale;  // shown value = value x display_scale (m -> mm: 1000)
  int decimals;          // shown
  // The run's value, or nothing when the run has none (a trajectory's path deviation).
  std::optional<double> (*of_row)(const ScoreRow&);
  std::optional<double> (*of_summary)(const ScoreSummary&);
  void (*set_summary)(ScoreSummary&, std::optional<double>);
  bool per_run;  // in each row's JSON and CSV (waypoint_share is the summary's only)
};

// The figures, in the order every table shows them.
std::span<const Figure> scorecard_figures();
// The figure called `name`, or null.
const Figure* find_figure(std::string_view name);
// {"figures": [{"name", "label", "unit", "higher_is_better", "display_scale", "decimals",
//               "per_run"}, ...]}.
nlohmann::json figures_to_json();

struct Scorecard {
  std::vector<ScoreRow> rows;         // scenario-major, then variant, then seed
  std::vector<ScoreSummary> summary;  // one per variant
};

// A summary's figure by its name in kFigures order (rms_error, mean_error_after_2s, ...,
// compute_us_p99): its value, or nothing when the variant has none (path_deviation_rms without
// path rows, time_to_finish when no row finished), or for a name that is no figure.
std::optional<double> summary_figure(const ScoreSummary& summary, std::string_view name);
// Every figure's name, and whether it is better higher.
const std::vector<std::pair<std::string, bool>>& summary_figures();

// Runs one config to its end against the simulated plant, timing the controller.
ScoreRow score_run(const RunConfig& config);

// Runs every row of the suite, in order. `progress(done, total)` is called after each run;
// a true `cancel` stops before the next run (the scorecard then holds the rows so far).
// Never throws for a suite decode_suite() accepted.
Scorecard run_suite(const Suite& suite,
                    const std::function<void(std::size_t, std::size_t)>& progress = {},
                    const std::atomic<bool>* cancel = nullptr);

// {"rows": [...], "summary": [...], "best": {"rms_error": "variant name", ...}}.
nlohmann::json scorecard_to_json(const Suite& suite, const Scorecard& card);
// Markdown: the summary per variant (the best per column in bold), then per scenario and
// variant the tracking error (a trajectory's mean error after 2 s, a path's RMS distance to
// its polyline) with the saturation and the waypoints.
std::string scorecard_markdown(const Suite& suite, const Scorecard& card);
// One line per row, with a header.
std::string scorecard_csv(const Suite& suite, const Scorecard& card);

// The standard suite: the report's six scenarios on the ideal and the constrained plant, the
// lab robot as it really is on the figure-8, the sine path and the forward-backward curve, and
// a straight line with a motor gain error; the report's LQR and the controller options as
// variants; seeds 1, 2, 3.
const nlohmann::json& standard_suite();

}  // namespace ddrive::api
