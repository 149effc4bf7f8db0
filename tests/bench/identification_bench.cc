// The identification fit on one 20 s record (400 samples of 0.05 s): the goal is <= 50 ms.
// The peer in the same run: one 20 s realistic simulation of the figure-eight.
#include <benchmark/benchmark.h>

#include "ddrive/core/identification.h"
#include "ddrive/core/scenarios.h"
#include "ddrive/core/simulation.h"

namespace ddrive {
namespace {

// A realistic plant away from the report's numbers: lags 0.15 / 0.08 s, 0.093 s latency,
// 0.03 rad/s noise, 1440-tick encoders.
RunConfig truth() {
  RunConfig config;
  config.constraints.motor.left = WheelMotor{{12.0, 95.0}, {14.5, 110.0}};
  config.constraints.motor.right = WheelMotor{{10.5, 130.0}, {16.0, 70.0}};
  PlantConfig plant;
  plant.motor_lag = {0.15, 0.08};
  plant.latency = 0.093;
  plant.motor_gain = {1.1, 0.9};
  plant.wheel_speed_noise = 0.03;
  plant.encoder_ticks = 1440;
  config.plant = plant;
  return config;
}

void BM_Identify20s(benchmark::State& state, ExcitationSignal signal) {
  const RunConfig config = truth();
  ExcitationOptions excitation;
  excitation.signal = signal;
  const IdentificationRecord record =
      drive_simulated(config, make_excitation(excitation, MotorModel{}, config.dt));
  for (auto _ : state) {
    const IdentificationResult result = identify(record);
    benchmark::DoNotOptimize(result.latency);
  }
}
BENCHMARK_CAPTURE(BM_Identify20s, prbs, ExcitationSignal::kPrbs)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Identify20s, steps, ExcitationSignal::kSteps)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Identify20s, chirp, ExcitationSignal::kChirp)->Unit(benchmark::kMillisecond);

void BM_Peer_SimulateFigureEight20s(benchmark::State& state) {
  RunConfig config = figure_eight_scenario();
  config.duration = 20.0;
  config.plant = truth().plant;
  for (auto _ : state) {
    Simulation simulation(config);
    while (std::optional<Frame> frame = simulation.step()) benchmark::DoNotOptimize(frame->x);
  }
}
BENCHMARK(BM_Peer_SimulateFigureEight20s)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace ddrive

BENCHMARK_MAIN();
