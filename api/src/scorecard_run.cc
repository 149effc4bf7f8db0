// A scorecard suite run: every row timed against the simulated plant, and each variant's
// summary aggregated by the figure table.
#include <algorithm>
#include <chrono>
#include <cmath>

#include "ddrive/api/scorecard.h"
#include "ddrive/core/controller.h"
#include "ddrive/core/simulation.h"

namespace ddrive::api {
namespace {

double percentile(std::vector<double>& values, double share) {
  if (values.empty()) return 0.0;
  const std::size_t index =
      std::min(values.size() - 1,
               static_cast<std::size_t>(std::ceil(share * static_cast<double>(values.size()))) - 1);
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(index),
                   values.end());
  return values[index];
}

// One run to its end, with each step's controller time [s] in `step_seconds`.
ScoreRow score_run_timed(const RunConfig& config, std::vector<double>& step_seconds) {
  Controller controller(config);
  SimulatedPlant plant(controller.config());
  step_seconds.clear();
  step_seconds.reserve(static_cast<std::size_t>(controller.total_steps()) + 1);
  for (;;) {
    double elapsed = 0.0;
    if (!step_simulation(controller, plant, &elapsed)) break;
    step_seconds.push_back(elapsed);
  }
  ScoreRow row;
  row.metrics = controller.metrics();
  if (!step_seconds.empty()) {
    double sum = 0.0;
    for (double t : step_seconds) sum += t;
    row.compute_us_mean = 1e6 * sum / static_cast<double>(step_seconds.size());
    std::vector<double> copy = step_seconds;
    row.compute_us_p99 = 1e6 * percentile(copy, 0.99);
  }
  return row;
}

}  // namespace

ScoreRow score_run(const RunConfig& config) {
  std::vector<double> step_seconds;
  return score_run_timed(config, step_seconds);
}

Scorecard run_suite(const Suite& suite,
                    const std::function<void(std::size_t, std::size_t)>& progress,
                    const std::atomic<bool>* cancel) {
  Scorecard card;
  const std::size_t total = suite.run_count();
  card.rows.reserve(total);
  // Every step's controller time per variant [s], for the p99 over all of them.
  std::vector<std::vector<double>> variant_steps(suite.variants.size());
  std::vector<double> step_seconds;
  for (const SuiteRun& run : suite.runs) {
    if (cancel && cancel->load()) break;
    ScoreRow row = score_run_timed(run.config, step_seconds);
    row.scenario = run.scenario;
    row.variant = run.variant;
    row.seed = run.seed;
    row.weight = run.weight;
    std::vector<double>& steps = variant_steps[run.variant];
    steps.insert(steps.end(), step_seconds.begin(), step_seconds.end());
    card.rows.push_back(row);
    if (progress) progress(card.rows.size(), total);
  }

  const std::span<const Figure> figures = scorecard_figures();
  for (std::size_t j = 0; j < suite.variants.size(); ++j) {
    ScoreSummary summary;
    summary.variant = j;
    for (const ScoreRow& row : card.rows) {
      if (row.variant != j) continue;
      ++summary.rows;
      if (row.metrics.time_to_finish) ++summary.finished;
    }
    for (const Figure& figure : figures) {
      // The mean over the rows that have the figure, each counted for the rows of the grid
      // it stands for: added once per seed it ran for, in the grid's order, so that the sum
      // is the full grid's to the last bit.
      double sum = 0.0;
      double weight = 0.0;
      for (const ScoreRow& row : card.rows) {
        if (row.variant != j) continue;
        const std::optional<double> value = figure.of_row(row);
        if (!value) continue;
        for (double k = 0.0; k < row.weight; k += 1.0) sum += *value;
        weight += row.weight;
      }
      figure.set_summary(summary,
                         weight > 0.0 ? std::optional<double>(sum / weight) : std::nullopt);
    }
    // Not the mean of the runs' 99th percentiles: the 99th percentile of every step.
    summary.compute_us_p99 = 1e6 * percentile(variant_steps[j], 0.99);
    card.summary.push_back(summary);
  }
  return card;
}

}  // namespace ddrive::api
