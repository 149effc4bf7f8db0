#include "ddrive/core/box_qp.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cstdint>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace ddrive {
namespace {

// The generator of tests/core/data/make_box_qp_table.m, step for step: a 32-bit LCG whose
// every value Octave computes exactly in doubles, mapped to (0, 1) by (s + 0.5) / 2^32.
class Lcg {
 public:
  explicit Lcg(std::uint32_t seed) : state_(seed) {}
  double draw(double lo, double hi) {
    state_ = 1664525u * state_ + 1013904223u;
    return lo + (hi - lo) * ((static_cast<double>(state_) + 0.5) / 4294967296.0);
  }

 private:
  std::uint32_t state_;
};

struct Problem {
  Eigen::MatrixXd h;
  Eigen::VectorXd g, lo, hi;
};

Problem make_problem(int p) {
  Lcg lcg(12345u + 7919u * static_cast<std::uint32_t>(p));
  const int n = p < 900 ? 2 + p % 39 : (p < 1100 ? 40 : 200);
  const bool dense = lcg.draw(0.0, 1.0) < 0.5;
  const double d = dense ? lcg.draw(0.01, 1.0) : lcg.draw(0.001, 0.1);
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      if (dense)
        m(i, j) = lcg.draw(-1.0, 1.0);
      else if (i >= j)
        m(i, j) = lcg.draw(0.5, 1.5);
  Problem problem;
  Eigen::VectorXd z(n);
  problem.lo.resize(n);
  problem.hi.resize(n);
  for (int i = 0; i < n; ++i) z(i) = lcg.draw(-3.0, 3.0);
  for (int i = 0; i < n; ++i) problem.lo(i) = -lcg.draw(0.2, 2.0);
  for (int i = 0; i < n; ++i) problem.hi(i) = lcg.draw(0.2, 2.0);
  const Eigen::MatrixXd h = m.transpose() * m / n + d * Eigen::MatrixXd::Identity(n, n);
  problem.h = 0.5 * (h + h.transpose());
  problem.g = -problem.h * z;
  return problem;
}

struct OctaveRow {
  int p = 0, n = 0, info = 0;
  std::string flags;
  Eigen::VectorXd x;
};

std::vector<OctaveRow> load_octave_rows() {
  std::ifstream file(std::string(DDRIVE_TEST_DATA_DIR) + "/box_qp_octave.csv");
  std::vector<OctaveRow> rows;
  std::string line;
  while (std::getline(file, line)) {
    std::stringstream fields(line);
    std::string field;
    OctaveRow row;
    std::getline(fields, field, ',');
    row.p = std::stoi(field);
    std::getline(fields, field, ',');
    row.n = std::stoi(field);
    std::getline(fields, field, ',');
    row.info = std::stoi(field);
    std::getline(fields, row.flags, ',');
    row.x.resize(row.n);
    for (int i = 0; i < row.n; ++i) {
      std::getline(fields, field, ',');
      row.x(i) = std::stod(field);
    }
    rows.push_back(row);
  }
  return rows;
}

char flag_of(int bound) { return bound == kAtLower ? 'L' : (bound == kAtUpper ? 'U' : '-'); }

// Against Octave's qp on 1,110 problems of 2 to 40 variables (the MPC's two wheel speeds over
// horizons of 1 to 20) and 200 (horizon 100), from a cold start: the same active set, the same
// point, and a KKT residual of at most 1e-8.
TEST(BoxQp, MatchesOctaveQp) {
  const std::vector<OctaveRow> rows = load_octave_rows();
  ASSERT_EQ(rows.size(), 1110u);
  BoxQpSolver solver(200);
  BoxQpOptions options;
  options.max_iterations = 100;
  int most_iterations = 0;
  for (const OctaveRow& row : rows) {
    SCOPED_TRACE("problem " + std::to_string(row.p) + ", n " + std::to_string(row.n));
    ASSERT_EQ(row.info, 0);
    const Problem problem = make_problem(row.p);
    ASSERT_EQ(problem.g.size(), row.n);
    Eigen::VectorXd x = Eigen::VectorXd::Zero(row.n);
    Eigen::VectorXi active = Eigen::VectorXi::Zero(row.n);
    const BoxQpResult result =
        solver.solve(problem.h, problem.g, problem.lo, problem.hi, x, active, options);
    ASSERT_TRUE(result.converged);
    most_iterations = std::max(most_iterations, result.iterations);
    EXPECT_LE(result.kkt_residual, 1e-8);
    EXPECT_LE(box_qp_kkt_residual(problem.h, problem.g, problem.lo, problem.hi, x), 1e-8);
    std::string flags(static_cast<size_t>(row.n), '-');
    for (int i = 0; i < row.n; ++i) flags[static_cast<size_t>(i)] = flag_of(active(i));
    EXPECT_EQ(flags, row.flags);
    EXPECT_LE((x - row.x).lpNorm<Eigen::Infinity>(), 1e-7);
    EXPECT_EQ(result.active_count,
              static_cast<int>(std::count_if(row.flags.begin(), row.flags.end(),
                                             [](char c) { return c != '-'; })));
  }
  RecordProperty("most_iterations", most_iterations);
}

// Warm-started from Octave's own answer, the solver stops at once; from its active set alone,
// one Newton step lands on the solution.
TEST(BoxQp, WarmStartFromTheSolution) {
  const std::vector<OctaveRow> rows = load_octave_rows();
  BoxQpSolver solver(200);
  for (size_t r = 0; r < rows.size(); r += 7) {
    const OctaveRow& row = rows[r];
    SCOPED_TRACE("problem " + std::to_string(row.p));
    const Problem problem = make_problem(row.p);
    Eigen::VectorXi active(row.n);
    for (int i = 0; i < row.n; ++i)
      active(i) = row.flags[static_cast<size_t>(i)] == 'L'
                      ? kAtLower
                      : (row.flags[static_cast<size_t>(i)] == 'U' ? kAtUpper : kFree);
    Eigen::VectorXd x = Eigen::VectorXd::Zero(row.n);
    const BoxQpResult from_set =
        solver.solve(problem.h, problem.g, problem.lo, problem.hi, x, active);
    ASSERT_TRUE(from_set.converged);
    EXPECT_LE(from_set.iterations, 1);
    Eigen::VectorXd again = x;
    const BoxQpResult from_point =
        solver.solve(problem.h, problem.g, problem.lo, problem.hi, again, active);
    EXPECT_TRUE(from_point.converged);
    EXPECT_EQ(from_point.iterations, 0);
  }
}

// A 2-variable problem worked by hand: H = diag(2, 4), g = (-4, 4); the unconstrained
// minimizer is (2, -1). With 0 <= x <= 1 the answer is (1, 0): x1 at its upper bound with
// multiplier H x + g = 2 - 4 = -2 <= 0, x2 at its lower bound with multiplier 0 + 4 = 4 >= 0.
TEST(BoxQp, HandWorkedExample) {
  BoxQpSolver solver(2);
  const Eigen::MatrixXd h = Eigen::Vector2d(2.0, 4.0).asDiagonal();
  const Eigen::VectorXd g = Eigen::Vector2d(-4.0, 4.0);
  const Eigen::VectorXd lo = Eigen::Vector2d(0.0, 0.0), hi = Eigen::Vector2d(1.0, 1.0);
  Eigen::VectorXd x = Eigen::Vector2d(0.5, 0.5);
  Eigen::VectorXi active = Eigen::VectorXi::Zero(2);
  const BoxQpResult result = solver.solve(h, g, lo, hi, x, active);
  ASSERT_TRUE(result.converged);
  EXPECT_DOUBLE_EQ(x(0), 1.0);
  EXPECT_DOUBLE_EQ(x(1), 0.0);
  EXPECT_EQ(active(0), kAtUpper);
  EXPECT_EQ(active(1), kAtLower);
  EXPECT_EQ(result.active_count, 2);
  EXPECT_EQ(result.kkt_residual, 0.0);
}

// The iteration bound holds: one step cannot solve a problem whose active set changes, and the
// answer says so, with a finite point inside the box.
TEST(BoxQp, StopsAtMaxIterations) {
  const Problem problem = make_problem(1000);
  BoxQpSolver solver(40);
  BoxQpOptions options;
  options.max_iterations = 1;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(40);
  Eigen::VectorXi active = Eigen::VectorXi::Zero(40);
  const BoxQpResult result =
      solver.solve_unchecked(problem.h, problem.g, problem.lo, problem.hi, x, active, options);
  EXPECT_FALSE(result.converged);
  EXPECT_EQ(result.iterations, 1);
  EXPECT_GT(result.kkt_residual, options.tolerance);
  EXPECT_TRUE(x.allFinite());
  EXPECT_TRUE((x.array() >= problem.lo.array()).all() && (x.array() <= problem.hi.array()).all());
}

TEST(BoxQp, UncheckedReportsANonFiniteProblem) {
  BoxQpSolver solver(2);
  const Eigen::MatrixXd h = Eigen::Matrix2d::Identity();
  const Eigen::VectorXd g = Eigen::Vector2d(std::numeric_limits<double>::quiet_NaN(), 0.0);
  const Eigen::VectorXd lo = Eigen::Vector2d(-1.0, -1.0), hi = Eigen::Vector2d(1.0, 1.0);
  Eigen::VectorXd x = Eigen::Vector2d::Zero();
  Eigen::VectorXi active = Eigen::VectorXi::Zero(2);
  const BoxQpResult result = solver.solve_unchecked(h, g, lo, hi, x, active);
  EXPECT_FALSE(result.converged);
}

TEST(BoxQp, CheckedSolveRejectsEachBadInput) {
  BoxQpSolver solver(3);
  const Eigen::MatrixXd h = Eigen::Matrix2d::Identity();
  const Eigen::VectorXd g = Eigen::Vector2d::Zero();
  const Eigen::VectorXd lo = Eigen::Vector2d(-1.0, -1.0), hi = Eigen::Vector2d(1.0, 1.0);
  Eigen::VectorXd x = Eigen::Vector2d::Zero();
  Eigen::VectorXi active = Eigen::VectorXi::Zero(2);
  EXPECT_NO_THROW(solver.solve(h, g, lo, hi, x, active));

  const Eigen::MatrixXd not_square = Eigen::MatrixXd::Identity(2, 3);
  EXPECT_THROW(solver.solve(not_square, g, lo, hi, x, active), std::invalid_argument);
  const Eigen::VectorXd short_g = Eigen::VectorXd::Zero(1);
  EXPECT_THROW(solver.solve(h, short_g, lo, hi, x, active), std::invalid_argument);
  BoxQpSolver small(1);
  EXPECT_THROW(small.solve(h, g, lo, hi, x, active), std::invalid_argument);
  Eigen::MatrixXd nan_h = h;
  nan_h(0, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(solver.solve(nan_h, g, lo, hi, x, active), std::invalid_argument);
  Eigen::MatrixXd asymmetric = h;
  asymmetric(0, 1) = 0.5;
  EXPECT_THROW(solver.solve(asymmetric, g, lo, hi, x, active), std::invalid_argument);
  const Eigen::MatrixXd indefinite = Eigen::Vector2d(1.0, -1.0).asDiagonal();
  EXPECT_THROW(solver.solve(indefinite, g, lo, hi, x, active), std::invalid_argument);
  const Eigen::VectorXd crossed = Eigen::Vector2d(2.0, -1.0);
  EXPECT_THROW(solver.solve(h, g, crossed, hi, x, active), std::invalid_argument);
  Eigen::VectorXi bad_active = Eigen::Vector2i(2, 0);
  EXPECT_THROW(solver.solve(h, g, lo, hi, x, bad_active), std::invalid_argument);
  BoxQpOptions no_iterations;
  no_iterations.max_iterations = 0;
  EXPECT_THROW(solver.solve(h, g, lo, hi, x, active, no_iterations), std::invalid_argument);
  BoxQpOptions no_tolerance;
  no_tolerance.tolerance = 0.0;
  EXPECT_THROW(solver.solve(h, g, lo, hi, x, active, no_tolerance), std::invalid_argument);
  EXPECT_THROW(BoxQpSolver(0), std::invalid_argument);
  EXPECT_THROW(BoxQpSolver(BoxQpSolver::kMaxSize + 1), std::invalid_argument);
}

}  // namespace
}  // namespace ddrive
