// The scorecard end to end: the standard suite with four variants and three seeds, decoded,
// run and written as JSON, as POST /api/v1/compare and `ddrive-sim compare` do it.
#include <benchmark/benchmark.h>

#include "ddrive/api/scorecard.h"

namespace ddrive::api {
namespace {

nlohmann::json standard_suite_with_four_variants() {
  nlohmann::json suite = standard_suite();
  suite["variants"] = nlohmann::json::parse(R"([
    {"name": "report LQR", "patch": {}},
    {"name": "Q x10", "patch": {"lqr": {"q": [10, 10, 1]}}},
    {"name": "R x10", "patch": {"lqr": {"r": [10, 10]}}},
    {"name": "R_v x100", "patch": {"lqr": {"r": [100, 1]}}}])");
  return suite;
}

void BM_StandardSuiteFourVariantsThreeSeeds(benchmark::State& state) {
  const nlohmann::json document = standard_suite_with_four_variants();
  std::size_t steps = 0;
  for (auto _ : state) {
    const Suite suite = decode_suite(document);
    const Scorecard card = run_suite(suite);
    const std::string out = scorecard_to_json(suite, card).dump();
    benchmark::DoNotOptimize(out.data());
    steps = 0;
    for (const ScoreRow& row : card.rows) steps += static_cast<std::size_t>(row.metrics.steps);
  }
  state.counters["runs"] = static_cast<double>(decode_suite(document).run_count());
  state.counters["steps"] = static_cast<double>(steps);
}
BENCHMARK(BM_StandardSuiteFourVariantsThreeSeeds)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace ddrive::api

BENCHMARK_MAIN();
