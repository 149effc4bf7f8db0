// The scorecard: suites decoded with their errors named inside the suite, merge patches and
// seeds applied, rows equal to direct runs, aggregates and the best per figure.
#include "ddrive/api/scorecard.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "ddrive/api/config_json.h"
#include "ddrive/api/problem.h"
#include "ddrive/core/scenarios.h"
#include "ddrive/core/simulation.h"

namespace ddrive::api {
namespace {

using nlohmann::json;

json two_scenarios() {
  RunConfig realistic = figure_eight_scenario();
  realistic.duration = 5.0;
  realistic.plant = lab_robot_plant();
  realistic.plant->wheel_speed_noise = 0.2;
  RunConfig ideal = figure_eight_scenario();
  ideal.duration = 5.0;
  return json{
      {"scenarios", json::array({{{"name", "ideal"}, {"config", encode_config(ideal)}},
                                 {{"name", "noisy"}, {"config", encode_config(realistic)}}})},
      {"variants", json::array({{{"name", "report LQR"}, {"patch", json::object()}},
                                {{"name", "Q x10"}, {"patch", {{"lqr", {{"q", {10, 10, 1}}}}}}}})},
      {"seeds", json::array({1, 2})}};
}

// The status and the pointer a suite is refused with.
std::pair<int, std::string> refusal(const json& suite, const SuiteLimits& limits = {}) {
  // As the API answers it: the status and the problem's pointer, whichever error it was.
  try {
    decode_suite(suite, limits);
  } catch (...) {
    const Problem problem = problem_of(std::current_exception());
    return {problem.status, problem.pointer};
  }
  return {0, "(accepted)"};
}

TEST(Scorecard, AppliesEachVariantsMergePatchAndEachSeed) {
  const Suite suite = decode_suite(two_scenarios());
  // The ideal scenario draws nothing at random: once per variant, for both seeds (weight 2);
  // the noisy one per variant and seed: 2 + 4 runs.
  ASSERT_EQ(suite.run_count(), 6u);
  EXPECT_EQ(suite.runs_of(0), 2u);
  EXPECT_EQ(suite.runs_of(1), 4u);
  EXPECT_EQ(suite.runs[0].weight, 2.0);
  EXPECT_EQ(suite.runs[0].seed, 1u);  // the first seed
  EXPECT_EQ(suite.runs[2].weight, 1.0);
  EXPECT_EQ(suite.config(0, 0, 0).q(0, 0), 1.0);
  EXPECT_EQ(suite.config(0, 1, 0).q(0, 0), 10.0);         // the patch
  EXPECT_EQ(suite.config(0, 1, 0).q(2, 2), 1.0);          // what it leaves
  EXPECT_FALSE(suite.config(0, 0, 1).plant.has_value());  // no plant: nothing to seed
  EXPECT_EQ(suite.config(1, 1, 0).plant->seed, 1u);
  EXPECT_EQ(suite.config(1, 1, 1).plant->seed, 2u);
  EXPECT_DOUBLE_EQ(suite.total_steps, 6 * 100.0);  // 5 s at 20 Hz each
}

TEST(Scorecard, ARowIsTheRunOfItsConfig) {
  const Suite suite = decode_suite(two_scenarios());
  const Scorecard card = run_suite(suite);
  ASSERT_EQ(card.rows.size(), 6u);
  for (const ScoreRow& row : card.rows) {
    const std::size_t seed_index = row.seed - 1;
    Simulation direct(suite.config(row.scenario, row.variant, seed_index));
    run_to_end(direct);
    EXPECT_EQ(row.metrics.rms_error, direct.metrics().rms_error);
    EXPECT_EQ(row.metrics.steps, 100);
    EXPECT_GT(row.compute_us_mean, 0.0);
    EXPECT_GE(row.compute_us_p99, 0.0);
  }
  // Seeds change the noisy scenario's rows; the ideal one's would repeat, which is why it ran
  // once.
  const auto row = [&](std::size_t scenario, std::size_t variant, std::uint64_t seed) {
    return *std::find_if(card.rows.begin(), card.rows.end(), [&](const ScoreRow& r) {
      return r.scenario == scenario && r.variant == variant && r.seed == seed;
    });
  };
  EXPECT_NE(row(1, 0, 1).metrics.rms_error, row(1, 0, 2).metrics.rms_error);
  Simulation second_seed(suite.config(0, 0, 1));
  run_to_end(second_seed);
  EXPECT_EQ(second_seed.metrics().rms_error, row(0, 0, 1).metrics.rms_error);
}

TEST(Scorecard, TheSummaryIsTheMeanOfAVariantsRowsAndNamesTheBest) {
  const Suite suite = decode_suite(two_scenarios());
  const Scorecard card = run_suite(suite);
  ASSERT_EQ(card.summary.size(), 2u);
  for (const ScoreSummary& summary : card.summary) {
    // The full grid's mean: the ideal run counts for its two seeds.
    double ideal = 0.0;
    std::vector<double> noisy;
    std::vector<double> p99s;
    for (const ScoreRow& row : card.rows) {
      if (row.variant != summary.variant) continue;
      (row.scenario == 0 ? ideal : noisy.emplace_back()) = row.metrics.max_error;
      p99s.push_back(row.compute_us_p99);
    }
    ASSERT_EQ(noisy.size(), 2u);
    EXPECT_EQ(summary.rows, 3u);
    EXPECT_DOUBLE_EQ(summary.max_error, (2.0 * ideal + noisy[0] + noisy[1]) / 4.0);
    EXPECT_FALSE(summary.time_to_finish.has_value());  // a trajectory has no goal to reach
    // The p99 over every step of the variant lies within the runs' own p99s' range at most.
    EXPECT_LE(summary.compute_us_p99, *std::max_element(p99s.begin(), p99s.end()) + 1e-9);
    EXPECT_GT(summary.compute_us_p99, 0.0);
  }
  const json out = scorecard_to_json(suite, card);
  EXPECT_EQ(out["rows"].size(), 6u);
  EXPECT_EQ(out["rows"][1]["variant"], "Q x10");
  EXPECT_EQ(out["rows"][1]["scenario"], "ideal");
  EXPECT_EQ(out["rows"][1]["weight"], 2.0);
  const bool first_is_better = card.summary[0].rms_error < card.summary[1].rms_error;
  EXPECT_EQ(out["best"]["rms_error"], first_is_better ? "report LQR" : "Q x10");
  EXPECT_TRUE(out["best"]["time_to_finish"].is_null());
  // The CSV has a row per run, the Markdown a row per variant and per scenario.
  const std::string csv = scorecard_csv(suite, card);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 7);
  const std::string markdown = scorecard_markdown(suite, card);
  EXPECT_NE(markdown.find("| Q x10 |"), std::string::npos);
  EXPECT_NE(markdown.find("| noisy |"), std::string::npos);
}

TEST(Scorecard, ProgressAndCancel) {
  const Suite suite = decode_suite(two_scenarios());
  std::vector<std::size_t> seen;
  std::atomic<bool> cancel{false};
  const Scorecard card = run_suite(
      suite,
      [&](std::size_t done, std::size_t total) {
        EXPECT_EQ(total, 6u);
        seen.push_back(done);
        if (done == 3) cancel = true;
      },
      &cancel);
  EXPECT_EQ(card.rows.size(), 3u);
  EXPECT_EQ(seen, (std::vector<std::size_t>{1, 2, 3}));
}

TEST(Scorecard, NamesTheBadFieldInsideTheSuite) {
  json suite = two_scenarios();
  EXPECT_EQ(refusal(json::array()), std::make_pair(422, std::string("/")));  // the whole suite
  suite["extra"] = 1;
  EXPECT_EQ(refusal(suite).second, "/extra");
  suite = two_scenarios();
  suite["scenarios"][1]["config"]["lqr"]["q"] = {1, 1, -1};
  EXPECT_EQ(refusal(suite), std::make_pair(422, std::string("/scenarios/1/config/lqr/q")));
  suite = two_scenarios();
  suite["scenarios"][1]["config"]["plant"]["motor_lag"] = -1;
  EXPECT_EQ(refusal(suite).second, "/scenarios/1/config/plant/motor_lag");
  suite = two_scenarios();
  suite["variants"][1]["patch"] = {{"lqr", {{"r", {1, 0}}}}};
  EXPECT_EQ(refusal(suite).second, "/variants/1/patch/lqr/r");
  suite = two_scenarios();
  suite["variants"][1]["patch"] = {{"duration", 0}};
  EXPECT_EQ(refusal(suite).second, "/variants/1/patch/duration");
  suite = two_scenarios();
  suite["variants"][0]["name"] = "Q x10";
  EXPECT_EQ(refusal(suite).second, "/variants/1/name");  // the second of two same names
  suite = two_scenarios();
  suite["seeds"] = {1, -2};
  EXPECT_EQ(refusal(suite).second, "/seeds/1");
  suite = two_scenarios();
  suite["scenarios"] = json::array();
  EXPECT_EQ(refusal(suite).second, "/scenarios");
  suite = two_scenarios();
  suite["scenarios"][0].erase("config");
  EXPECT_EQ(refusal(suite).second, "/scenarios/0/config");
  try {
    suite = two_scenarios();
    suite["variants"][1]["patch"] = {{"lqr", {{"r", {1, 0}}}}};
    decode_suite(suite);
  } catch (const ApiError& error) {
    EXPECT_NE(std::string(error.what()).find("on scenario 'ideal'"), std::string::npos)
        << error.what();
  }
}

TEST(Scorecard, RefusesSuitesOverItsLimitsWith413) {
  SuiteLimits limits;
  limits.max_variants = 1;
  EXPECT_EQ(refusal(two_scenarios(), limits), std::make_pair(413, std::string("/variants")));
  limits = {};
  limits.max_steps = 599;  // the suite asks for 600 (the ideal scenario runs once a variant)
  EXPECT_EQ(refusal(two_scenarios(), limits).first, 413);
  limits.max_steps = 600;
  EXPECT_EQ(refusal(two_scenarios(), limits).first, 0);
}

// The figure table drives every writer: each figure is in the summary and `best`, the per-run
// ones in every row and the CSV's header, and each is a column of the Markdown.
TEST(Scorecard, OneFigureTableDrivesEveryWriter) {
  const Suite suite = decode_suite(two_scenarios());
  const Scorecard card = run_suite(suite);
  const json out = scorecard_to_json(suite, card);
  const std::string csv = scorecard_csv(suite, card);
  const std::string header = csv.substr(0, csv.find('\n'));
  const std::string markdown = scorecard_markdown(suite, card);
  const json table = figures_to_json()["figures"];
  ASSERT_EQ(table.size(), scorecard_figures().size());
  for (const Figure& figure : scorecard_figures()) {
    const std::string name(figure.name);
    EXPECT_EQ(find_figure(name), &figure);
    EXPECT_TRUE(out["summary"][0].contains(name)) << name;
    EXPECT_TRUE(out["best"].contains(name)) << name;
    EXPECT_EQ(out["rows"][0].contains(name), figure.per_run) << name;
    EXPECT_EQ(header.find("," + name + ",") != std::string::npos, figure.per_run) << name;
    EXPECT_NE(markdown.find(std::string(figure.label)), std::string::npos) << name;
  }
  EXPECT_EQ(find_figure("no such figure"), nullptr);
  // 12.3456 mm shown as the Markdown shows it: the value x its scale, to its decimals.
  const Figure& rms = *find_figure("rms_error");
  EXPECT_EQ(rms.display_scale, 1e3);
  EXPECT_EQ(rms.decimals, 1);
  EXPECT_EQ(rms.unit, "mm");
}

TEST(Scorecard, TheStandardSuiteRunsTheReportsScenariosAndTheLabRobot) {
  const Suite suite = decode_suite(standard_suite());
  // 6 report scenarios x 2 plants + 3 lab robot + 3 slow lab robot + 4 option cases + 3 paths
  // the followers were not tuned on (two entered from off the path, a zigzag with expensive
  // turns)
  EXPECT_EQ(suite.scenarios.size(), 25u);
  // 11 LQR variants, 2 of MPC, 3 with the model, MPC with the model, and with every option.
  EXPECT_EQ(suite.variants.size(), 18u);
  EXPECT_EQ(suite.seeds.size(), 3u);
  EXPECT_EQ(suite.variants.front().name, "report LQR");
  // The baseline row of the figure-8 on the ideal plant is the report's Fig. 2 run.
  ScoreRow row = score_run(suite.config(0, 0, 0));
  Simulation figure8(figure_eight_scenario());
  run_to_end(figure8);
  EXPECT_EQ(row.metrics.mean_error_after_2s, figure8.metrics().mean_error_after_2s);
  // Every scenario runs clean, and the lab robot's are on the realistic plant.
  int realistic = 0;
  for (std::size_t i = 0; i < suite.scenarios.size(); ++i) {
    row = score_run(suite.config(i, 0, 0));
    EXPECT_NE(row.metrics.stop_reason, StopReason::kFault) << suite.scenarios[i].name;
    if (suite.config(i, 0, 0).plant) ++realistic;
  }
  // The 3 lab robot runs, the 3 slow lab robot runs, the line, the circle, the fast line and
  // the zigzag.
  EXPECT_EQ(realistic, 10);
  // Every variant's patch applies to every scenario (the suite decoded above), the last LQR
  // variant turns every option on, and the MPC and model rows follow.
  const RunConfig all = suite.config(0, 10, 0);
  EXPECT_EQ(all.trajectory.time_scaling.mode, TimeScalingMode::kAuto);
  EXPECT_TRUE(all.trajectory.align.has_value());
  EXPECT_EQ(all.constraints.allocation, Allocation::kTurnFirst);
  EXPECT_TRUE(all.integral.has_value());
  EXPECT_EQ(all.path.follower, PathFollower::kCrosstrack);
  EXPECT_EQ(suite.config(0, 11, 0).control.law, ControlLaw::kMpc);
  const RunConfig mpc = suite.config(0, 12, 0);
  EXPECT_EQ(mpc.control.law, ControlLaw::kMpc);
  EXPECT_EQ(mpc.trajectory.time_scaling.mode, TimeScalingMode::kAuto);
  EXPECT_FALSE(mpc.integral.has_value());
  // The model variants believe the slow lab robot's lag and latency: right, 30 % low, high.
  const std::pair<double, double> beliefs[] = {{0.25, 0.15}, {0.175, 0.105}, {0.325, 0.195}};
  for (std::size_t b = 0; b < 3; ++b) {
    const RunConfig model = suite.config(0, 13 + b, 0);
    ASSERT_TRUE(model.control.model.has_value());
    EXPECT_DOUBLE_EQ(model.control.model->motor_lag, beliefs[b].first);
    EXPECT_DOUBLE_EQ(model.control.model->latency, beliefs[b].second);
    EXPECT_TRUE(model.integral.has_value());
  }
  // MPC with the model: the MPC row's options and the right belief, no integrals.
  const RunConfig mpc_model = suite.config(0, 16, 0);
  EXPECT_EQ(mpc_model.control.law, ControlLaw::kMpc);
  EXPECT_EQ(mpc_model.trajectory.time_scaling.mode, TimeScalingMode::kAuto);
  ASSERT_TRUE(mpc_model.control.model.has_value());
  EXPECT_DOUBLE_EQ(mpc_model.control.model->motor_lag, 0.25);
  EXPECT_DOUBLE_EQ(mpc_model.control.model->latency, 0.15);
  EXPECT_FALSE(mpc_model.integral.has_value());
  // MPC with every option and the model: "all + model" under law mpc.
  const RunConfig mpc_all = suite.config(0, 17, 0);
  const RunConfig all_model = suite.config(0, 13, 0);
  EXPECT_EQ(mpc_all.control.law, ControlLaw::kMpc);
  EXPECT_EQ(mpc_all.trajectory.time_scaling.mode, all_model.trajectory.time_scaling.mode);
  EXPECT_EQ(mpc_all.trajectory.align.has_value(), all_model.trajectory.align.has_value());
  EXPECT_EQ(mpc_all.constraints.allocation, all_model.constraints.allocation);
  ASSERT_TRUE(mpc_all.integral.has_value());
  EXPECT_EQ(mpc_all.integral->q, all_model.integral->q);
  EXPECT_EQ(mpc_all.path.follower, PathFollower::kCrosstrack);
  ASSERT_TRUE(mpc_all.control.model.has_value());
  EXPECT_DOUBLE_EQ(mpc_all.control.model->motor_lag, 0.25);
  EXPECT_DOUBLE_EQ(mpc_all.control.model->latency, 0.15);
}

}  // namespace
}  // namespace ddrive::api
