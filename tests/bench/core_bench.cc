// Core benchmarks: the per-step gain and whole simulations (figures in the README).
#include <benchmark/benchmark.h>

#include <random>

#include "ddrive/core/linearization.h"
#include "ddrive/core/lqi.h"
#include "ddrive/core/lqr.h"
#include "ddrive/core/reference.h"
#include "ddrive/core/scenarios.h"
#include "ddrive/core/simulation.h"
#include "warm_start.h"

namespace ddrive {
namespace {

// Headings drawn once so that every iteration linearizes at a new theta.
std::vector<double> headings() {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> angle(-3.14, 3.14);
  std::vector<double> out(1024);
  for (double& theta : out) theta = angle(rng);
  return out;
}

// linearize + SDA + K at a general theta (what the loop does when Q weighs x and y apart).
void BM_GainDirect(benchmark::State& state, double v) {
  const std::vector<double> thetas = headings();
  const StateMatrix q = State(1.0, 2.0, 1.0).asDiagonal();
  const InputWeight r = InputWeight::Identity();
  std::size_t i = 0;
  for (auto _ : state) {
    const Linearization lin = linearize(v, thetas[i++ & 1023], 0.05);
    const DareSolution dare = solve_dare_unchecked(lin.a, lin.b, q, r);
    const Gain k = lqr_gain_from_p(lin.a, lin.b, r, dare.p);
    benchmark::DoNotOptimize(k.data());
  }
}
BENCHMARK_CAPTURE(BM_GainDirect, v_0_3, 0.3);
BENCHMARK_CAPTURE(BM_GainDirect, v_1e_5, 1e-5);

// The same through LqrSolver with Q = I: solve at theta = 0, then rotate (K(0) T^T).
void BM_GainRotated(benchmark::State& state, double v) {
  const std::vector<double> thetas = headings();
  const LqrSolver solver(StateMatrix::Identity(), InputWeight::Identity(), 0.05);
  std::size_t i = 0;
  for (auto _ : state) {
    const LqrSolution solution = solver.solve(v, thetas[i++ & 1023]);
    benchmark::DoNotOptimize(solution.k.data());
  }
}
BENCHMARK_CAPTURE(BM_GainRotated, v_0_3, 0.3);
BENCHMARK_CAPTURE(BM_GainRotated, v_1e_5, 1e-5);

// Newton (Hewer) warm start from the previous step's P, speed moving 1% a step.
void BM_GainWarm(benchmark::State& state) {
  const StateMatrix q = State(1.0, 2.0, 1.0).asDiagonal();
  const LqrSolver solver(q, InputWeight::Identity(), 0.05);
  StateMatrix p = solver.solve(0.3, 0.0).p;
  double v = 0.3;
  for (auto _ : state) {
    v = v > 0.6 ? 0.3 : v * 1.01;
    const LqrSolution solution = bench::solve_warm(solver, v, 0.1, p);
    p = solution.p;
    benchmark::DoNotOptimize(solution.k.data());
  }
}
BENCHMARK(BM_GainWarm);

// The closed-loop eigenvalues the frames carry, alone.
void BM_ClosedLoopEigenvalues(benchmark::State& state) {
  const LqrSolver solver(StateMatrix::Identity(), InputWeight::Identity(), 0.05);
  const Linearization lin = linearize(0.3, 0.4, 0.05);
  const Gain k = solver.solve(0.3, 0.4).k;
  for (auto _ : state) {
    const auto values = closed_loop_eigenvalues(lin.a, lin.b, k);
    benchmark::DoNotOptimize(values.data());
  }
}
BENCHMARK(BM_ClosedLoopEigenvalues);

// The 5-state LQI gain (linearize the augmented model, DARE, K, spectral radius): the
// decoupled solve of the usual diagonal weights, and the general 5x5 doubling.
void lqi_gain(benchmark::State& state, const StateMatrix& q) {
  const LqiSolver solver(q, InputWeight::Identity(), {2.0, 2.0}, 0.05);
  double theta = 0.0;
  for (auto _ : state) {
    theta += 1e-3;
    const LqiSolution solution = solver.solve(0.3, theta);
    benchmark::DoNotOptimize(solution.k.data());
  }
}
void BM_LqiGainDecoupled(benchmark::State& state) { lqi_gain(state, StateMatrix::Identity()); }
void BM_LqiGainGeneral(benchmark::State& state) {
  lqi_gain(state, StateMatrix(State(1.0, 1.5, 1.0).asDiagonal()));
}
BENCHMARK(BM_LqiGainDecoupled);
BENCHMARK(BM_LqiGainGeneral);

RunConfig figure_eight_60s() {
  RunConfig config;
  config.duration = 60.0;  // 1200 steps
  return config;
}

// A 60 s figure-8 against the ideal plant: a gain, eigenvalues and a frame every step.
void BM_FigureEight60s(benchmark::State& state) {
  const RunConfig config = figure_eight_60s();
  for (auto _ : state) {
    Simulation simulation(config);
    long steps = 0;
    while (std::optional<Frame> frame = simulation.step()) {
      benchmark::DoNotOptimize(frame->x);
      ++steps;
    }
    if (steps != 1200) state.SkipWithError("expected 1200 steps");
  }
}
BENCHMARK(BM_FigureEight60s)->Unit(benchmark::kMillisecond);

// The same run on the lab robot as it really is (constraints, lag, latency, encoders, a gain
// error) with wheel-speed noise, so that every element of the realistic plant works each step.
void BM_FigureEight60sRealistic(benchmark::State& state) {
  RunConfig config = figure_eight_60s();
  config.constraints.enabled = true;
  config.plant = lab_robot_plant();
  config.plant->wheel_speed_noise = 0.1;
  for (auto _ : state) {
    Simulation simulation(config);
    long steps = 0;
    while (std::optional<Frame> frame = simulation.step()) {
      benchmark::DoNotOptimize(frame->true_pose);
      ++steps;
    }
    if (steps != 1200) state.SkipWithError("expected 1200 steps");
  }
}
BENCHMARK(BM_FigureEight60sRealistic)->Unit(benchmark::kMillisecond);

// The same loop by hand with the direct solve (Q weighs x and y apart) cold, then warm.
void figure_eight_loop(benchmark::State& state, bool warm, double speed_scale) {
  const StateMatrix q = State(1.0, 1.5, 1.0).asDiagonal();
  const LqrSolver solver(q, InputWeight::Identity(), 0.05);
  for (auto _ : state) {
    TrajectoryReference reference({Curve::kSin, speed_scale, 1.0},
                                  {Curve::kSin, 0.5 * speed_scale, 2.0}, 0.05);
    StateMatrix p = StateMatrix::Zero();
    bool have_p = false;
    for (long k = 0; k < 1200; ++k) {
      const DesiredState d = reference.at(k);
      const LqrSolution solution = warm && have_p ? bench::solve_warm(solver, d.v, d.pose.theta, p)
                                                  : solver.solve(d.v, d.pose.theta);
      p = solution.p;
      have_p = true;
      benchmark::DoNotOptimize(solution.k.data());
    }
  }
}
void BM_FigureEight60sGainsCold(benchmark::State& state) { figure_eight_loop(state, false, 1.0); }
void BM_FigureEight60sGainsWarm(benchmark::State& state) { figure_eight_loop(state, true, 1.0); }
// Amplitude 1e-5 m: the reference barely moves, so V_d sits near the 1e-5 m/s floor.
void BM_FigureEight60sGainsNearFloor(benchmark::State& state) {
  figure_eight_loop(state, false, 1e-5);
}
BENCHMARK(BM_FigureEight60sGainsCold)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FigureEight60sGainsWarm)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FigureEight60sGainsNearFloor)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace ddrive

BENCHMARK_MAIN();
