// The MPC law's cost per control step, beside the LQR law's on the same runs: whole
// controller steps (reference, linearizations, the condensed QP, the fallback's gain), timed
// one by one, with the mean and the 99th percentile as counters [us].
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <vector>

#include "ddrive/core/controller.h"
#include "ddrive/core/scenarios.h"
#include "ddrive/core/simulation.h"

namespace ddrive {
namespace {

// The figure-8 slowed to x = sin 0.3t, y = 0.5 sin 0.6t on the lab motors (saturated at
// times under the LQR law), 1.5 rad off at the start so that the limits bind early.
RunConfig figure_eight(ControlLaw law, int horizon, bool model = false, bool integral = false) {
  RunConfig config = figure_eight_scenario();
  config.trajectory.x = {Curve::kSin, 1.0, 0.3};
  config.trajectory.y = {Curve::kSin, 0.5, 0.6};
  config.initial_pose.theta = 1.5;
  config.constraints.enabled = true;
  config.constraints.allocation = Allocation::kTurnFirst;
  config.control.law = law;
  config.control.horizon = horizon;
  if (model) {
    // The slow robot (lag 0.25 s, latency 0.15 s), believed exactly: the lag's two states
    // in the prediction (x = [e; d], 5N rows), the commands in flight, the 5-state DARE's P.
    PlantConfig plant;
    plant.motor_lag = {0.25, 0.25};
    plant.latency = 0.15;
    config.plant = plant;
    config.control.model = ControlModel{0.25, 0.15};
  }
  // LQI's integrals in the state as well (x = [e; z], with the model [e; z; d]).
  if (integral) config.integral = IntegralConfig{{2.0, 2.0}};
  return config;
}

void per_step(benchmark::State& state, ControlLaw law, bool model = false, bool integral = false) {
  const RunConfig config = figure_eight(law, static_cast<int>(state.range(0)), model, integral);
  std::vector<double> times;  // [s] per step
  // [s], each step of the run its fastest over the iterations: what is left of a step when the
  // scheduler's preemptions on a loaded machine (ms each, whichever step they hit) are not.
  std::vector<double> best;
  long fallbacks = 0;
  for (auto _ : state) {
    Controller controller(config);
    SimulatedPlant plant(controller.config());
    for (std::size_t k = 0;; ++k) {
      double elapsed = 0.0;
      if (!step_simulation(controller, plant, &elapsed)) break;
      times.push_back(elapsed);
      if (k >= best.size()) best.push_back(elapsed);
      best[k] = std::min(best[k], elapsed);
    }
    fallbacks += controller.metrics().mpc_fallbacks;
  }
  std::sort(best.begin(), best.end());
  state.counters["best_p99_us"] = best.empty() ? 0.0 : 1e6 * best[(best.size() - 1) * 99 / 100];
  std::sort(times.begin(), times.end());
  double sum = 0.0;
  for (double t : times) sum += t;
  const std::size_t count = times.size();
  state.counters["step_mean_us"] = 1e6 * sum / static_cast<double>(std::max<std::size_t>(count, 1));
  state.counters["step_p99_us"] = count > 0 ? 1e6 * times[(count - 1) * 99 / 100] : 0.0;
  state.counters["step_max_us"] = count > 0 ? 1e6 * times.back() : 0.0;
  state.counters["steps"] = static_cast<double>(count);
  state.counters["fallbacks"] = static_cast<double>(fallbacks);
}

void BM_StepMpc(benchmark::State& state) { per_step(state, ControlLaw::kMpc); }
void BM_StepLqrPeer(benchmark::State& state) { per_step(state, ControlLaw::kLqr); }
BENCHMARK(BM_StepMpc)->Arg(1)->Arg(10)->Arg(20)->Arg(50)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StepLqrPeer)->Arg(20)->Unit(benchmark::kMillisecond);
// With control.model, beside the model law (the lag-aware LQR) on the same slow plant.
void BM_StepMpcModel(benchmark::State& state) { per_step(state, ControlLaw::kMpc, true); }
void BM_StepModelLawPeer(benchmark::State& state) { per_step(state, ControlLaw::kLqr, true); }
BENCHMARK(BM_StepMpcModel)->Arg(20)->Arg(50)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StepModelLawPeer)->Arg(20)->Unit(benchmark::kMillisecond);
// With lqr.integral (q = [2, 2], the standard suite's): kinematic and with the model, beside the
// model law with the same integrals.
void BM_StepMpcIntegral(benchmark::State& state) { per_step(state, ControlLaw::kMpc, false, true); }
void BM_StepMpcModelIntegral(benchmark::State& state) {
  per_step(state, ControlLaw::kMpc, true, true);
}
void BM_StepModelLawIntegralPeer(benchmark::State& state) {
  per_step(state, ControlLaw::kLqr, true, true);
}
BENCHMARK(BM_StepMpcIntegral)->Arg(20)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StepMpcModelIntegral)->Arg(20)->Arg(50)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StepModelLawIntegralPeer)->Arg(20)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace ddrive
