// The tuner: the search against known optima, its determinism, budgets and cancel, the tune
// document's refusals named by pointer, and a small tune against an exhaustive grid.
#include "ddrive/api/tune.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "ddrive/api/config_json.h"
#include "ddrive/api/problem.h"
#include "ddrive/api/tune_jobs.h"
#include "ddrive/core/scenarios.h"

namespace ddrive::api {
namespace {

using nlohmann::json;

TuneParameter log_parameter(double lo, double hi) {
  TuneParameter parameter;
  parameter.pointers = {"/x"};
  parameter.lo = lo;
  parameter.hi = hi;
  parameter.scale = ParameterScale::kLog;
  return parameter;
}

// A convex quadratic in (log q, log r) with its minimum 0 at q = 3, r = 0.5:
//   f = a^2 + 2 b^2 + a b,  a = ln(q / 3), b = ln(r / 0.5)
// (positive definite: 1 x 2 - (1/2)^2 > 0).
Evaluation toy(const std::vector<double>& values) {
  const double a = std::log(values[0] / 3.0);
  const double b = std::log(values[1] / 0.5);
  Evaluation out;
  out.objective = a * a + 2.0 * b * b + a * b;
  out.score = out.objective;
  return out;
}

TEST(TuneSearch, UnitMapsInvertEachOther) {
  TuneParameter q = log_parameter(0.1, 100.0);
  // u = 1/3 on a log scale over three decades: one decade up from 0.1.
  EXPECT_NEAR(parameter_value(q, 1.0 / 3.0), 1.0, 1e-12);
  EXPECT_NEAR(parameter_unit(q, 10.0), 2.0 / 3.0, 1e-12);
  q.scale = ParameterScale::kLinear;
  EXPECT_NEAR(parameter_value(q, 0.5), 50.05, 1e-12);
  EXPECT_NEAR(parameter_unit(q, parameter_value(q, 0.25)), 0.25, 1e-12);
}

TEST(TuneSearch, RecoversTheOptimumOfAConvexQuadraticInLogQ) {
  const std::vector<TuneParameter> parameters{log_parameter(0.1, 100.0), log_parameter(0.1, 10.0)};
  for (const auto& [global, local] : {std::pair{GlobalSearch::kCrs2, LocalSearch::kBobyqa},
                                      std::pair{GlobalSearch::kEsch, LocalSearch::kCobyla},
                                      std::pair{GlobalSearch::kDirectL, LocalSearch::kBobyqa}}) {
    SearchOptions options;
    options.budget.evaluations = 200;
    options.global = global;
    options.local = local;
    const SearchResult result = search(parameters, {1.0, 1.0}, toy, options);
    ASSERT_TRUE(result.best);
    const TraceEntry& best = result.trace[*result.best];
    EXPECT_NEAR(std::log(best.values[0] / 3.0), 0.0, 0.01) << static_cast<int>(global);
    EXPECT_NEAR(std::log(best.values[1] / 0.5), 0.0, 0.01) << static_cast<int>(global);
    EXPECT_LE(result.trace.size(), 200U);
    // The best so far never rises.
    for (std::size_t i = 1; i < result.trace.size(); ++i)
      EXPECT_LE(result.trace[i].best_score, result.trace[i - 1].best_score);
  }
}

TEST(TuneSearch, TheSameSeedGivesTheSameTrace) {
  const std::vector<TuneParameter> parameters{log_parameter(0.1, 100.0), log_parameter(0.1, 10.0)};
  SearchOptions options;
  options.budget.evaluations = 80;
  options.seed = 7;
  const SearchResult first = search(parameters, {1.0, 1.0}, toy, options);
  const SearchResult second = search(parameters, {1.0, 1.0}, toy, options);
  ASSERT_EQ(first.trace.size(), second.trace.size());
  for (std::size_t i = 0; i < first.trace.size(); ++i) {
    EXPECT_EQ(first.trace[i].values, second.trace[i].values) << i;
    EXPECT_EQ(first.trace[i].stage, second.trace[i].stage) << i;
  }
  options.seed = 8;
  const SearchResult other = search(parameters, {1.0, 1.0}, toy, options);
  bool differs = false;
  for (std::size_t i = 0; i < std::min(other.trace.size(), first.trace.size()); ++i)
    differs = differs || other.trace[i].values != first.trace[i].values;
  EXPECT_TRUE(differs) << "another seed draws other points";
}

TEST(TuneSearch, KeepsToTheBudgetInEvaluationsAndSeconds) {
  const std::vector<TuneParameter> parameters{log_parameter(0.1, 100.0), log_parameter(0.1, 10.0)};
  SearchOptions options;
  options.budget.evaluations = 37;
  for (const GlobalSearch global : {GlobalSearch::kCrs2, GlobalSearch::kRandom}) {
    options.global = global;
    options.local = LocalSearch::kNone;
    const SearchResult result = search(parameters, {1.0, 1.0}, toy, options);
    EXPECT_EQ(result.trace.size(), 37U);
    EXPECT_EQ(result.stopped, "evaluations");
  }
  // 5 ms per evaluation against 0.05 s: no evaluation starts after the deadline.
  options.budget.evaluations = 10000;
  options.budget.seconds = 0.05;
  options.global = GlobalSearch::kCrs2;
  options.local = LocalSearch::kBobyqa;
  const Evaluate slow = [](const std::vector<double>& values) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    return toy(values);
  };
  const SearchResult timed = search(parameters, {1.0, 1.0}, slow, options);
  EXPECT_EQ(timed.stopped, "seconds");
  ASSERT_FALSE(timed.trace.empty());
  EXPECT_LT(timed.trace.size(), 10000U);
  for (const TraceEntry& entry : timed.trace) EXPECT_LT(entry.started, 0.05);
}

TEST(TuneSearch, CancelStopsBeforeTheNextEvaluation) {
  const std::vector<TuneParameter> parameters{log_parameter(0.1, 100.0), log_parameter(0.1, 10.0)};
  std::atomic<bool> cancel{false};
  SearchOptions options;
  const SearchResult result = search(
      parameters, {1.0, 1.0}, toy, options,
      [&cancel](const TraceEntry& entry) {
        if (entry.evaluation == 5) cancel = true;
      },
      &cancel);
  EXPECT_EQ(result.trace.size(), 5U);
  EXPECT_EQ(result.stopped, "cancelled");
}

// The fast line on the lab motors, 1 rad off, shortened: one scenario, one seed.
json fast_line_suite(double duration = 10.0) {
  const json suite = standard_suite();
  for (const json& scenario : suite["scenarios"]) {
    if (scenario["name"].get<std::string>().starts_with("fast line")) {
      json config = scenario["config"];
      config["duration"] = duration;
      return json{{"scenarios", json::array({{{"name", "fast line"}, {"config", config}}})},
                  {"seeds", {1}}};
    }
  }
  ADD_FAILURE() << "no fast line in the standard suite";
  return json();
}

json small_tune() {
  return json{
      {"suite", fast_line_suite()},
      {"base", {{"constraints", {{"allocation", "turn_first"}}}}},
      {"parameters",
       json::array(
           {{{"pointer", {"/lqr/q/0", "/lqr/q/1"}}, {"range", {0.1, 100.0}}, {"scale", "log"}},
            {{"pointer", {"/lqr/r/0", "/lqr/r/1"}}, {"range", {0.1, 10.0}}, {"scale", "log"}}})},
      {"objective", {{"figures", {{"mean_error_after_2s", 1}}}}},
      {"budget", {{"evaluations", 40}}}};
}

TEST(Tune, TheDefaultsAreTheIssuesParameterSetAndObjective) {
  json document = small_tune();
  document.erase("parameters");
  document.erase("objective");
  document.erase("budget");
  document["base"] = {{"lqr", {{"integral", {{"q", {2, 2}}}}}},
                      {"trajectory", {{"time_scaling", {{"mode", "auto"}}}}}};
  const TuneSpec spec = decode_tune(document);
  ASSERT_EQ(spec.parameters.size(), 6U);
  EXPECT_EQ(spec.parameters[0].pointers, (std::vector<std::string>{"/lqr/q/0", "/lqr/q/1"}));
  EXPECT_EQ(spec.parameters[0].hi, 100.0);
  EXPECT_EQ(spec.parameters[2].pointers, std::vector<std::string>{"/lqr/r/0"});
  EXPECT_EQ(spec.parameters[4].hi, 30.0);
  EXPECT_EQ(spec.parameters[5].pointers,
            std::vector<std::string>{"/trajectory/time_scaling/margin"});
  EXPECT_EQ(spec.parameters[5].scale, ParameterScale::kLinear);
  EXPECT_EQ(spec.search.budget.evaluations, 300U);
  EXPECT_EQ(spec.search.budget.seconds, 120.0);
  ASSERT_EQ(spec.objective.size(), 2U);
  EXPECT_EQ(spec.constraints.size(), 3U);
  EXPECT_EQ(spec.validation_seeds, (std::vector<std::uint64_t>{2, 3}));
  // Without integral action and time scaling: the four weights only.
  document["base"] = json::object();
  EXPECT_EQ(decode_tune(document).parameters.size(), 4U);
}

TEST(Tune, RefusesBadInputWithAPointerIntoTheDocument) {
  const auto pointer_of = [](const json& document) -> std::string {
    try {
      decode_tune(document);
    } catch (const ApiError& error) {
      EXPECT_EQ(error.status(), 422) << error.what();
      return error.pointer();
    } catch (const ConfigError& error) {
      return error.pointer();
    }
    return "(accepted)";
  };
  const auto with = [](const std::string& pointer, const json& value) {
    json document = small_tune();
    document[json::json_pointer(pointer)] = value;
    return document;
  };
  EXPECT_EQ(pointer_of(with("/parameters/0/range", {10, 1})), "/parameters/0/range");
  EXPECT_EQ(pointer_of(with("/parameters/1/range", {2, 2})), "/parameters/1/range");
  EXPECT_EQ(pointer_of(with("/parameters/0/pointer", "/lqr/q/5")), "/parameters/0/pointer");
  EXPECT_EQ(pointer_of(with("/parameters/0/pointer", "/lqr")), "/parameters/0/pointer");
  EXPECT_EQ(pointer_of(with("/parameters/0/pointer", "/constraints/allocation")),
            "/parameters/0/pointer");
  EXPECT_EQ(pointer_of(with("/parameters/1/pointer", {"/lqr/r/0", "/nothing/here"})),
            "/parameters/1/pointer/1");
  EXPECT_EQ(pointer_of(with("/parameters/1/pointer", "/lqr/q/0")), "/parameters/1/pointer");
  EXPECT_EQ(pointer_of(with("/parameters/0/range", {0, 10})), "/parameters/0/range/0");
  EXPECT_EQ(pointer_of(with("/parameters/0/range", {-1, 10})), "/parameters/0/range/0");
  EXPECT_EQ(pointer_of(with("/parameters/0/scale", "cubic")), "/parameters/0/scale");
  EXPECT_EQ(pointer_of(with("/parameters", json::array())), "/parameters");
  EXPECT_EQ(pointer_of(with("/budget/evaluations", 0)), "/budget/evaluations");
  EXPECT_EQ(pointer_of(with("/budget/seconds", 0)), "/budget/seconds");
  EXPECT_EQ(pointer_of(with("/objective/figures", {{"mean_eror", 1}})),
            "/objective/figures/mean_eror");
  EXPECT_EQ(pointer_of(with("/objective/figures", json::object())), "/objective/figures");
  EXPECT_EQ(pointer_of(with("/objective/figures", {{"rms_error", 0}})), "/objective/figures");
  EXPECT_EQ(pointer_of(with("/objective/figures", {{"compute_us_mean", 1}})),
            "/objective/figures/compute_us_mean");
  EXPECT_EQ(pointer_of(with("/objective/constraints", {{"smoothnes", {{"max", 1}}}})),
            "/objective/constraints/smoothnes");
  EXPECT_EQ(pointer_of(with("/validation_seeds", {5, 1})), "/validation_seeds/1");
  EXPECT_EQ(pointer_of(with("/robust", {{"motor_gain", 0.9}})), "/robust/motor_gain");
  EXPECT_EQ(pointer_of(with("/base/lqr/q", {1, -1, 1})), "/base/lqr/q");
  EXPECT_EQ(pointer_of(with("/suite/scenarios/0/config/duration", -1)),
            "/suite/scenarios/0/config/duration");
  EXPECT_EQ(pointer_of(with("/suite/variants", json::array())), "/suite/variants");
  EXPECT_EQ(pointer_of(with("/color", "red")), "/color");
  // Two scenarios that differ in R: a merge patch of R replaces it whole, so both entries
  // must be tuned.
  json two = small_tune();
  json other = two["suite"]["scenarios"][0];
  other["name"] = "heavier R";
  other["config"]["lqr"]["r"] = {1, 10};
  two["suite"]["scenarios"].push_back(other);
  EXPECT_EQ(pointer_of(two), "(accepted)");
  two["parameters"][1]["pointer"] = "/lqr/r/0";
  EXPECT_EQ(pointer_of(two), "/parameters/1/pointer");
  json budget = small_tune();
  budget["budget"]["evaluations"] = 1e6;
  try {
    decode_tune(budget);
    ADD_FAILURE() << "a budget above the limit was accepted";
  } catch (const ApiError& error) {
    EXPECT_EQ(error.status(), 413);
    EXPECT_EQ(error.pointer(), "/budget/evaluations");
  }
}

TEST(Tune, ACandidateTheValidationRefusesIsInfeasibleAndTheTuneGoesOn) {
  json document = small_tune();
  document["base"]["trajectory"] = {{"time_scaling", {{"mode", "auto"}}}};
  // The margin must be within (0, 1]: above it the config is refused.
  document["parameters"] = json::array({{{"pointer", "/trajectory/time_scaling/margin"},
                                         {"range", {0.5, 1.5}},
                                         {"scale", "linear"}}});
  document["budget"]["evaluations"] = 25;
  const json answer = run_tune(decode_tune(document));
  std::size_t refused = 0;
  for (const json& entry : answer["trace"]) {
    if (entry["values"][0].get<double>() > 1.0) {
      EXPECT_TRUE(entry["objective"].is_null());
      EXPECT_FALSE(entry["feasible"].get<bool>());
      ++refused;
    }
  }
  EXPECT_GT(refused, 0U);
  EXPECT_EQ(answer["evaluations"], 25);
  EXPECT_LE(answer["best"]["values"][0].get<double>(), 1.0);
  EXPECT_TRUE(answer["best"]["feasible"].get<bool>());
}

TEST(Tune, TheAnswerHoldsTheBestAgainstTheBaseAndIsRepeatable) {
  json document = small_tune();
  document["objective"]["constraints"] = json::object();  // the base is feasible then
  const TuneSpec spec = decode_tune(document);
  const json first = run_tune(spec);
  const json second = run_tune(spec);
  EXPECT_EQ(first["trace"].size(), 40U);
  // The same seed, the same trace (the timings are no part of it).
  EXPECT_EQ(first["trace"], second["trace"]);
  EXPECT_EQ(first["best"]["patch"], second["best"]["patch"]);
  // The best is no worse than the base, and its patch reproduces its rows.
  EXPECT_LE(first["best"]["objective"].get<double>(), first["base"]["objective"].get<double>());
  json suite = fast_line_suite();
  suite["variants"] = json::array({{{"name", "tuned"}, {"patch", first["best"]["variant_patch"]}}});
  const Suite replay = decode_suite(suite);
  const Scorecard card = run_suite(replay);
  EXPECT_DOUBLE_EQ(card.summary[0].mean_error_after_2s, first["best"]["objective"].get<double>());
  EXPECT_EQ(first["best"]["rows"].size(), 1U);
  EXPECT_EQ(first["validation"]["seeds"], json::array({2, 3}));
  EXPECT_EQ(first["validation"]["best"]["rows"].size(), 2U);
  EXPECT_EQ(first["validation"]["base"]["rows"].size(), 2U);
}

TEST(Tune, RobustRunsEachCandidateOnThePerturbedPlantsAndTheWorstCounts) {
  json document = small_tune();
  document["robust"] = json::object();
  document["budget"]["evaluations"] = 10;
  const json answer = run_tune(decode_tune(document));
  // nominal, gains x0.9, gains x1.1, one more step of latency
  ASSERT_EQ(answer["base"]["summary"].size(), 4U);
  double worst = 0.0;
  for (const json& plant : answer["base"]["summary"])
    worst = std::max(worst, plant["mean_error_after_2s"].get<double>());
  EXPECT_DOUBLE_EQ(answer["base"]["objective"].get<double>(), worst);
  EXPECT_EQ(answer["base"]["summary"][3]["variant"], "latency +1 steps");
}

TEST(Tune, JobsRunInTheBackgroundAndCancel) {
  TuneJobs jobs(1, 4);
  json document = small_tune();
  document["budget"]["evaluations"] = 5000;
  const json started = jobs.start(decode_tune(document));
  EXPECT_EQ(started["state"], "running");
  EXPECT_EQ(started["total"], 5000);
  EXPECT_THROW(jobs.start(decode_tune(document)), ApiError);  // one at a time
  const std::string id = started["id"];
  json job;
  for (int i = 0; i < 2000; ++i) {
    job = jobs.get(id);
    if (job["done"].get<int>() >= 3) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_GE(job["done"].get<int>(), 3);
  EXPECT_EQ(jobs.get(id, 2)["trace"][0]["evaluation"], 3);
  jobs.remove(id);
  EXPECT_THROW(jobs.get(id), ApiError);
  // The next tune may start once the cancelled one has stopped.
  document["budget"]["evaluations"] = 3;
  json next;
  for (int i = 0; i < 2000; ++i) {
    try {
      next = jobs.start(decode_tune(document));
      break;
    } catch (const ApiError&) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  ASSERT_TRUE(next.contains("id"));
  for (int i = 0; i < 2000; ++i) {
    next = jobs.get(next["id"].get<std::string>());
    if (next["state"] != "running") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_EQ(next["state"], "done");
  EXPECT_EQ(next["result"]["evaluations"], 3);
}

TEST(Tune, ATwoParameterTuneRecoversTheGridsBestWithinItsSpacing) {
  // The grid: 9 x 9 points over the unit box of (q_xy, r) on their log scales, a spacing of
  // 1/8 in u (3/8 of a decade in q, 1/4 of a decade in r); the best of those that saturate
  // at most 2 % of the time.
  json document = small_tune();
  document["objective"]["constraints"] = {{"saturated_fraction", {{"max", 0.02}}}};
  const TuneSpec spec = decode_tune(document);
  constexpr int kPoints = 9;
  constexpr double kSpacing = 1.0 / (kPoints - 1);
  double grid_best = std::numeric_limits<double>::infinity();
  std::array<double, 2> grid_unit{};
  for (int i = 0; i < kPoints; ++i) {
    for (int j = 0; j < kPoints; ++j) {
      const double q = parameter_value(spec.parameters[0], i * kSpacing);
      const double r = parameter_value(spec.parameters[1], j * kSpacing);
      json suite = fast_line_suite();
      suite["variants"] = json::array({{{"name", "grid"},
                                        {"patch",
                                         {{"constraints", {{"allocation", "turn_first"}}},
                                          {"lqr", {{"q", {q, q, 1.0}}, {"r", {r, r}}}}}}}});
      const Scorecard card = run_suite(decode_suite(suite));
      if (card.summary[0].saturated_fraction > 0.02) continue;  // the constraint
      if (card.summary[0].mean_error_after_2s < grid_best) {
        grid_best = card.summary[0].mean_error_after_2s;
        grid_unit = {i * kSpacing, j * kSpacing};
      }
    }
  }
  document["budget"]["evaluations"] = 81;  // what the grid used
  const json answer = run_tune(decode_tune(document));
  ASSERT_TRUE(std::isfinite(grid_best)) << "no grid point within the constraint";
  EXPECT_TRUE(answer["best"]["feasible"].get<bool>());
  const double tuned = answer["best"]["objective"].get<double>();
  const std::vector<double> values = answer["best"]["values"];
  EXPECT_LE(tuned, grid_best * 1.001) << "the grid's best: " << grid_best;
  EXPECT_NEAR(parameter_unit(spec.parameters[0], values[0]), grid_unit[0], kSpacing);
  EXPECT_NEAR(parameter_unit(spec.parameters[1], values[1]), grid_unit[1], kSpacing);
}

}  // namespace
}  // namespace ddrive::api
