// Frame text per row: the codec's CSV row and JSON object against the straightforward
// field-by-field reference (tests/api/frame_text_reference.h), in the same run. The frames
// are a real run's: the figure-8 on the ideal plant and on the realistic plant (three more
// columns), 2000 of each, written in turn.
#include <benchmark/benchmark.h>

#include <charconv>
#include <vector>

#include "../api/frame_text_reference.h"
#include "ddrive/api/config_json.h"
#include "ddrive/api/frame_codec.h"
#include "ddrive/core/simulation.h"

namespace ddrive::api {
namespace {

std::vector<Frame> run_frames(bool realistic) {
  nlohmann::json config = nlohmann::json::parse(R"({"mode": "trajectory", "dt": 0.05,
    "duration": 100, "trajectory": {"x": {"curve": "sin", "amplitude": 1, "frequency": 1},
                                    "y": {"curve": "sin", "amplitude": 0.5, "frequency": 2}}})");
  if (realistic) {
    config["plant"] = {{"motor_lag", 0.06}, {"latency", 0.05}, {"encoder_ticks", 1440}};
  }
  Simulation simulation(decode_config(config));
  std::vector<Frame> frames;
  while (std::optional<Frame> frame = simulation.step()) frames.push_back(*frame);
  return frames;
}

const std::vector<Frame>& frames(bool realistic) {
  static const std::vector<Frame> ideal = run_frames(false);
  static const std::vector<Frame> lab = run_frames(true);
  return realistic ? lab : ideal;
}

// One row into a reused buffer, as a writer that flushes its buffer does.
template <void (*Append)(std::string&, const Frame&)>
void BM_Row(benchmark::State& state) {
  const std::vector<Frame>& rows = frames(state.range(0) != 0);
  std::string out;
  out.reserve(4096);
  std::size_t i = 0;
  std::size_t bytes = 0;
  for (auto _ : state) {
    out.clear();
    Append(out, rows[i]);
    bytes += out.size();
    benchmark::DoNotOptimize(out.data());
    if (++i == rows.size()) i = 0;
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(bytes));
}
BENCHMARK_TEMPLATE(BM_Row, reference::append_frame_csv)->Name("CsvRow/reference")->Arg(0)->Arg(1);
BENCHMARK_TEMPLATE(BM_Row, append_frame_csv)->Name("CsvRow/codec")->Arg(0)->Arg(1);
BENCHMARK_TEMPLATE(BM_Row, reference::append_frame_json)
    ->Name("JsonFrame/reference")
    ->Arg(0)
    ->Arg(1);
BENCHMARK_TEMPLATE(BM_Row, append_frame_json)->Name("JsonFrame/codec")->Arg(0)->Arg(1);

// The floor: std::to_chars alone on the row's 31 doubles.
void BM_ToCharsAlone(benchmark::State& state) {
  const std::vector<Frame>& rows = frames(true);
  char buffer[1024];
  std::size_t i = 0;
  for (auto _ : state) {
    const Frame& f = rows[i];
    char* at = buffer;
    for (double value : {f.t,
                         f.x,
                         f.y,
                         f.theta,
                         f.x_ref,
                         f.y_ref,
                         f.theta_ref,
                         f.error,
                         f.v,
                         f.omega,
                         f.omega_left,
                         f.omega_right,
                         f.k(0, 0),
                         f.k(0, 1),
                         f.k(0, 2),
                         f.k(1, 0),
                         f.k(1, 1),
                         f.k(1, 2),
                         f.spectral_radius,
                         f.measured_left,
                         f.measured_right,
                         f.tau,
                         f.true_pose->x,
                         f.true_pose->y,
                         f.true_pose->theta}) {
      at = std::to_chars(at, buffer + sizeof buffer, value).ptr;
    }
    benchmark::DoNotOptimize(at);
    benchmark::ClobberMemory();
    if (++i == rows.size()) i = 0;
  }
}
BENCHMARK(BM_ToCharsAlone);

}  // namespace
}  // namespace ddrive::api

BENCHMARK_MAIN();
