// The MCAP file of a 60 s run (1200 frames at Ts = 0.05 s): written from the frames (what
// ddrive-sim --mcap and GET /api/v1/sessions/{id}/mcap do), from the stored frames' JSON
// (GET /api/v1/runs/{id}/mcap: each frame decoded, then written), and without compression;
// beside it, in the same run, the peers that export the same frames today: their CSV and
// their JSON. Goal: the file of a 60 s run in <= 5 ms.
#include <benchmark/benchmark.h>

#include <vector>

#include "ddrive/api/config_json.h"
#include "ddrive/api/frame_codec.h"
#include "ddrive/api/json_input.h"
#include "ddrive/api/run_mcap.h"
#include "ddrive/core/simulation.h"

namespace ddrive::api {
namespace {

RunConfig config(bool realistic) {
  RunConfig out;
  out.duration = 60.0;
  if (realistic) {
    out.plant = PlantConfig{};
    out.plant->motor_lag = {0.06, 0.06};
    out.plant->latency = 0.05;
    out.plant->encoder_ticks = 1440;
  }
  return out;
}

const std::vector<Frame>& frames(bool realistic) {
  static const auto make = [](bool lab) {
    Simulation simulation(config(lab));
    std::vector<Frame> out;
    while (std::optional<Frame> frame = simulation.step()) out.push_back(*frame);
    return out;
  };
  static const std::vector<Frame> ideal = make(false);
  static const std::vector<Frame> lab = make(true);
  return realistic ? lab : ideal;
}

const RunEnd kEnd{"finished", StopReason::kDuration, std::nullopt};

void report(benchmark::State& state, std::size_t bytes) {
  state.counters["frames"] = static_cast<double>(frames(state.range(0) != 0).size());
  state.counters["bytes"] = static_cast<double>(bytes);
}

void BM_Mcap60s(benchmark::State& state) {
  const bool realistic = state.range(0) != 0;
  const RunConfig run = config(realistic);
  const std::string config_json = dump(encode_config(run));
  std::size_t bytes = 0;
  for (auto _ : state) {
    const std::string file = run_to_mcap(run, config_json, frames(realistic), kEnd);
    bytes = file.size();
    benchmark::DoNotOptimize(file.data());
  }
  report(state, bytes);
}
BENCHMARK(BM_Mcap60s)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_Mcap60sUncompressed(benchmark::State& state) {
  const bool realistic = state.range(0) != 0;
  const RunConfig run = config(realistic);
  const std::string config_json = dump(encode_config(run));
  std::size_t bytes = 0;
  mcap::WriterOptions options;
  options.compress = false;
  for (auto _ : state) {
    RunMcap file(run, config_json, {}, options);
    for (const Frame& frame : frames(realistic)) file.add(frame);
    file.finish(kEnd);
    const std::string out = file.take_bytes();
    bytes = out.size();
    benchmark::DoNotOptimize(out.data());
  }
  report(state, bytes);
}
BENCHMARK(BM_Mcap60sUncompressed)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// The compression's share: zstd's fastest positive level (1, the default) with its own match
// table (hash_log 0: 2^14 entries, the default) and smaller ones, against its faster negative
// levels, and the bytes each makes.
void BM_Mcap60sZstdLevel(benchmark::State& state) {
  const RunConfig run = config(false);
  const std::string config_json = dump(encode_config(run));
  std::size_t bytes = 0;
  mcap::WriterOptions options;
  options.zstd_level = static_cast<int>(state.range(1));
  options.zstd_hash_log = static_cast<int>(state.range(2));
  for (auto _ : state) {
    RunMcap file(run, config_json, {}, options);
    for (const Frame& frame : frames(false)) file.add(frame);
    file.finish(kEnd);
    const std::string out = file.take_bytes();
    bytes = out.size();
    benchmark::DoNotOptimize(out.data());
  }
  report(state, bytes);
}
BENCHMARK(BM_Mcap60sZstdLevel)
    ->ArgNames({"realistic", "level", "hash_log"})
    ->Args({0, 3, 0})
    ->Args({0, 1, 0})
    ->Args({0, 1, 13})
    ->Args({0, 1, 12})
    ->Args({0, -1, 0})
    ->Args({0, -1, 12})
    ->Args({0, -3, 0})
    ->Args({0, -7, 0})
    ->Unit(benchmark::kMillisecond);

// A stored run: the frames as JSON text, decoded one by one into the file.
void BM_Mcap60sFromStoredJson(benchmark::State& state) {
  const bool realistic = state.range(0) != 0;
  const RunConfig run = config(realistic);
  const std::string config_json = dump(encode_config(run));
  std::vector<std::string> stored;
  for (const Frame& frame : frames(realistic)) {
    std::string text;
    append_frame_json(text, frame);
    stored.push_back(std::move(text));
  }
  std::size_t bytes = 0;
  for (auto _ : state) {
    RunMcap file(run, config_json);
    for (const std::string& text : stored) file.add(*decode_frame_json(text));
    file.finish(kEnd);
    const std::string out = file.take_bytes();
    bytes = out.size();
    benchmark::DoNotOptimize(out.data());
  }
  report(state, bytes);
}
BENCHMARK(BM_Mcap60sFromStoredJson)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// Peers: the same frames as the CSV export and the JSON frames body.
void BM_Csv60s(benchmark::State& state) {
  const bool realistic = state.range(0) != 0;
  std::size_t bytes = 0;
  for (auto _ : state) {
    std::string out = csv_header(realistic);
    out.reserve(frames(realistic).size() * 240);
    for (const Frame& frame : frames(realistic)) append_frame_csv(out, frame);
    bytes = out.size();
    benchmark::DoNotOptimize(out.data());
  }
  report(state, bytes);
}
BENCHMARK(BM_Csv60s)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_Json60s(benchmark::State& state) {
  const bool realistic = state.range(0) != 0;
  std::size_t bytes = 0;
  for (auto _ : state) {
    std::string out = R"({"frames":[)";
    out.reserve(frames(realistic).size() * 480);
    bool first = true;
    for (const Frame& frame : frames(realistic)) {
      if (!first) out += ',';
      first = false;
      append_frame_json(out, frame);
    }
    out += "]}";
    bytes = out.size();
    benchmark::DoNotOptimize(out.data());
  }
  report(state, bytes);
}
BENCHMARK(BM_Json60s)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace ddrive::api

BENCHMARK_MAIN();
