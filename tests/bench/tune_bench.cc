// The tuner's speed: 300 evaluations of the default tune on the standard suite's four
// lab-robot scenarios x seeds 1 and 2, the "all" variant as the base, against its peer, the
// same number of scorecards of the base alone (what the evaluations cost without the search).
#include <benchmark/benchmark.h>

#include "ddrive/api/tune.h"

namespace ddrive::api {
namespace {

nlohmann::json lab_tune(bool robust) {
  const nlohmann::json& standard = standard_suite();
  nlohmann::json scenarios = nlohmann::json::array();
  for (const nlohmann::json& scenario : standard["scenarios"]) {
    const std::string& name = scenario["name"].get_ref<const std::string&>();
    if (name == "figure-8, lab robot" || name == "forward-backward, lab robot" ||
        name == "sine path, lab robot" || name.starts_with("fast line on the lab motors")) {
      scenarios.push_back(scenario);
    }
  }
  nlohmann::json base;
  for (const nlohmann::json& variant : standard["variants"]) {
    if (variant["name"].get_ref<const std::string&>().starts_with("all")) base = variant["patch"];
  }
  nlohmann::json document{{"suite", {{"scenarios", scenarios}, {"seeds", {1, 2}}}},
                          {"base", base},
                          {"budget", {{"evaluations", 300}, {"seconds", 900}}}};
  if (robust) document["robust"] = nlohmann::json::object();
  return document;
}

void BM_Tune300Evaluations(benchmark::State& state) {
  const TuneSpec spec = decode_tune(lab_tune(state.range(0) != 0));
  std::size_t evaluations = 0;
  for (auto _ : state) {
    const nlohmann::json answer = run_tune(spec);
    evaluations = answer["evaluations"].get<std::size_t>();
    benchmark::DoNotOptimize(answer.size());
  }
  state.counters["evaluations"] = static_cast<double>(evaluations);
  state.counters["runs_per_evaluation"] =
      static_cast<double>(spec.suite.run_count() * (state.range(0) != 0 ? 4 : 1));
}
BENCHMARK(BM_Tune300Evaluations)->Arg(0)->Arg(1)->Unit(benchmark::kSecond)->Iterations(1);

// The peer: the base's scorecard 300 times, no search, no patching.
void BM_BaseScorecard300Times(benchmark::State& state) {
  const TuneSpec spec = decode_tune(lab_tune(false));
  for (auto _ : state) {
    for (int i = 0; i < 300; ++i) {
      const Scorecard card = run_suite(spec.suite);
      benchmark::DoNotOptimize(card.summary.data());
    }
  }
}
BENCHMARK(BM_BaseScorecard300Times)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace
}  // namespace ddrive::api

BENCHMARK_MAIN();
