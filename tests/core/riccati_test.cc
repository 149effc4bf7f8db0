#include "ddrive/core/riccati.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>

#include "ddrive/core/linearization.h"
#include "ddrive/core/lqr.h"

namespace ddrive {
namespace {

double spectral_radius(const StateMatrix& a, const InputMatrix& b, const Gain& k) {
  double largest = 0.0;
  for (const auto& value : closed_loop_eigenvalues(a, b, k))
    largest = std::max(largest, std::abs(value));
  return largest;
}

StateMatrix random_state_weight(std::mt19937& rng) {
  std::uniform_real_distribution<double> log_weight(-1.0, 2.0);
  std::normal_distribution<double> normal;
  if (rng() % 2 == 0) {
    return State(std::pow(10.0, log_weight(rng)), std::pow(10.0, log_weight(rng)),
                 std::pow(10.0, log_weight(rng)))
        .asDiagonal();
  }
  StateMatrix m;
  for (int i = 0; i < 9; ++i) m(i / 3, i % 3) = normal(rng);
  return m * m.transpose() + 0.1 * StateMatrix::Identity();
}

InputWeight random_input_weight(std::mt19937& rng) {
  std::uniform_real_distribution<double> log_weight(-1.0, 2.0);
  return Input(std::pow(10.0, log_weight(rng)), std::pow(10.0, log_weight(rng))).asDiagonal();
}

// Over random references and weights, including the report's V_d floor of +-1e-5: the
// solution satisfies the equation, is symmetric positive semidefinite and stabilizes.
TEST(Dare, PropertiesOverRandomProblems) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> speed(-2.0, 2.0), angle(-3.14159, 3.14159);
  const double special[] = {1e-5, -1e-5, 0.3, -0.3};
  for (int trial = 0; trial < 400; ++trial) {
    const double v = trial < 4 ? special[trial] : (trial % 10 == 0 ? 1e-5 : speed(rng));
    const Linearization lin = linearize(v, angle(rng), 0.05);
    const StateMatrix q = random_state_weight(rng);
    const InputWeight r = random_input_weight(rng);
    const DareSolution solution = solve_dare(lin.a, lin.b, q, r);
    SCOPED_TRACE("trial " + std::to_string(trial) + " v " + std::to_string(v));
    ASSERT_TRUE(solution.converged);
    EXPECT_LE(solution.iterations, 40);
    EXPECT_LT(solution.residual, 1e-9);
    EXPECT_LT((solution.p - solution.p.transpose()).norm(), 1e-12 * solution.p.norm());
    const Eigen::SelfAdjointEigenSolver<StateMatrix> eigen(solution.p);
    EXPECT_GE(eigen.eigenvalues()(0), -1e-9 * eigen.eigenvalues()(2));
    const Gain k = lqr_gain_from_p(lin.a, lin.b, r, solution.p);
    EXPECT_LT(spectral_radius(lin.a, lin.b, k), 1.0);
  }
}

TEST(Dare, FixedPointOfTheRiccatiRecursion) {
  // One more step of P <- A^T P A - A^T P B (R + B^T P B)^{-1} B^T P A + Q leaves P in place.
  const Linearization lin = linearize(0.4, 1.0, 0.05);
  const StateMatrix q = State(2.0, 1.0, 0.5).asDiagonal();
  const InputWeight r = Input(1.0, 3.0).asDiagonal();
  const StateMatrix p = solve_dare(lin.a, lin.b, q, r).p;
  const Gain k = lqr_gain_from_p(lin.a, lin.b, r, p);
  const StateMatrix next = lin.a.transpose() * p * lin.a - lin.a.transpose() * p * lin.b * k + q;
  EXPECT_LT((next - p).norm(), 1e-10 * p.norm());
}

TEST(Dare, ScalarCaseHasTheClosedForm) {
  // theta = 0, Q = I, R = I decouples x (driven by V alone): x+ = x + dt u. Its scalar DARE
  // p = p + 1 - p^2 dt^2 / (1 + dt^2 p) gives p^2 dt^2 = 1 + dt^2 p, so
  // p = (dt^2 + sqrt(dt^4 + 4 dt^2)) / (2 dt^2) = 20.5125 for dt = 0.05.
  const double dt = 0.05;
  const Linearization lin = linearize(0.3, 0.0, dt);
  const DareSolution solution =
      solve_dare(lin.a, lin.b, StateMatrix::Identity(), InputWeight::Identity());
  const double expected = (dt * dt + std::sqrt(std::pow(dt, 4) + 4 * dt * dt)) / (2 * dt * dt);
  EXPECT_NEAR(solution.p(0, 0), expected, 1e-10);
  EXPECT_NEAR(solution.p(0, 1), 0.0, 1e-12);
  EXPECT_NEAR(solution.p(0, 2), 0.0, 1e-12);
}

// Gains against SciPy's solve_discrete_are (table made by data/make_dare_table.py).
TEST(Dare, AgreesWithScipy) {
  std::ifstream table(DDRIVE_TEST_DATA_DIR "/dare_scipy.csv");
  ASSERT_TRUE(table) << "missing dare_scipy.csv";
  std::string line;
  int rows = 0;
  while (std::getline(table, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<double> v;
    std::stringstream stream(line);
    for (std::string cell; std::getline(stream, cell, ',');) v.push_back(std::stod(cell));
    ASSERT_EQ(v.size(), 3u + 9 + 4 + 6 + 9);
    const StateMatrix q = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(&v[3]);
    const InputWeight r = Eigen::Map<const Eigen::Matrix<double, 2, 2, Eigen::RowMajor>>(&v[12]);
    const Gain k_scipy = Eigen::Map<const Eigen::Matrix<double, 2, 3, Eigen::RowMajor>>(&v[16]);
    const StateMatrix p_scipy =
        Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(&v[22]);
    const LqrSolver solver(q, r, v[2]);
    const LqrSolution solution = solver.solve(v[0], v[1]);
    SCOPED_TRACE("row " + std::to_string(rows));
    EXPECT_TRUE(solution.converged);
    EXPECT_LT((solution.k - k_scipy).norm(), 1e-8 * k_scipy.norm());
    EXPECT_LT((solution.p - p_scipy).norm(), 1e-8 * p_scipy.norm());
    ++rows;
  }
  EXPECT_EQ(rows, 60);
}

struct Weights {
  StateMatrix q = StateMatrix::Identity();
  InputWeight r = InputWeight::Identity();
};

void expect_rejected(const Weights& w, const std::string& fragment) {
  const Linearization lin = linearize(0.3, 0.0, 0.05);
  try {
    solve_dare(lin.a, lin.b, w.q, w.r);
    FAIL() << "accepted weights that should be rejected: " << fragment;
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find(fragment), std::string::npos) << error.what();
  }
}

TEST(DarePreconditions, RejectsAsymmetricQ) {
  Weights w;
  w.q(0, 1) = 0.5;
  expect_rejected(w, "Q must be symmetric");
}

TEST(DarePreconditions, RejectsNonPositiveQDiagonal) {
  Weights w;
  w.q(2, 2) = 0.0;
  expect_rejected(w, "Q must have a positive diagonal");
}

TEST(DarePreconditions, RejectsIndefiniteQ) {
  Weights w;
  w.q(0, 1) = w.q(1, 0) = 2.0;  // eigenvalues 3 and -1 in the xy block
  expect_rejected(w, "Q must be positive semidefinite");
}

TEST(DarePreconditions, RejectsAsymmetricR) {
  Weights w;
  w.r(1, 0) = 0.1;
  expect_rejected(w, "R must be symmetric");
}

TEST(DarePreconditions, RejectsSingularR) {
  Weights w;
  w.r << 1.0, 1.0, 1.0, 1.0;  // determinant 0
  expect_rejected(w, "R must be positive definite");
}

TEST(DarePreconditions, RejectsNonFiniteWeights) {
  Weights w;
  w.r(0, 0) = std::numeric_limits<double>::infinity();
  expect_rejected(w, "R must have finite entries");
  Weights nan;
  nan.q(1, 1) = std::nan("");
  expect_rejected(nan, "Q must have finite entries");
}

TEST(DarePreconditions, RejectsNonFiniteModel) {
  Linearization lin = linearize(0.3, 0.0, 0.05);
  lin.a(0, 2) = std::nan("");
  EXPECT_THROW(solve_dare(lin.a, lin.b, StateMatrix::Identity(), InputWeight::Identity()),
               std::invalid_argument);
}

TEST(DarePreconditions, AcceptsSemidefiniteQWithPositiveDiagonal) {
  Weights w;
  w.q(0, 1) = w.q(1, 0) = 1.0;  // [[1, 1], [1, 1]] is singular but semidefinite
  const Linearization lin = linearize(0.3, 0.4, 0.05);
  EXPECT_TRUE(solve_dare(lin.a, lin.b, w.q, w.r).converged);
}

TEST(Dare, ReportsNonConvergenceWithoutThrowing) {
  // At V_d = 0 the lateral error is uncontrollable with its eigenvalue on the unit circle:
  // no stabilizing solution exists, and the solver says so instead of looping or throwing.
  const Linearization lin = linearize(0.0, 0.0, 0.05);
  DareOptions options;
  options.max_iterations = 30;
  const DareSolution solution =
      solve_dare_unchecked(lin.a, lin.b, StateMatrix::Identity(), InputWeight::Identity(), options);
  EXPECT_FALSE(solution.converged);
  EXPECT_EQ(solution.iterations, 30);
}

}  // namespace
}  // namespace ddrive
