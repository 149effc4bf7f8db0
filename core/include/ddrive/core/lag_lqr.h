// The LQR gain with the wheels' lag in the model: the lagged chassis speeds are states.
#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>

#include "ddrive/core/riccati.h"
#include "ddrive/core/types.h"

namespace ddrive {

struct LagLqrSolution {
  Gain k_error = Gain::Zero();                           // on e = q - q_d, 2 x 3
  Eigen::Matrix2d k_integral = Eigen::Matrix2d::Zero();  // on z (LQI), zero without
  Eigen::Matrix2d k_speed = Eigen::Matrix2d::Zero();     // on d = w - u_d, 2 x 2
  double spectral_radius = 0.0;                          // of A - B K; below 1 is stable
  bool converged = false;
  int iterations = 0;
  double residual = 0.0;  // relative, as dare_residual(), the largest of the blocks solved
};

// The tracking error model of the report (linearize()) with each wheel's speed following its
// command through the first-order lag tau, discretized exactly (discretize_lag(): a, beta).
// With the error e (3), the integrals z (2, LQI only, as lqi.h) and d = w - u_d, the
// deviation of the lagged chassis speeds w = [V, omega] from the reference's, over one step
// the robot travels dt (beta w[k] + (1 - beta) u[k]), so that with du = u - u_d:
//   e[k+1] = A e[k] + B (beta d[k] + (1 - beta) du[k])
//   z[k+1] = z[k] + dt [R(theta_d)^T e_xy[k]]
//   d[k+1] = a d[k] + (1 - a) du[k]
// i.e. x = [e; z; d] (N = 7) or [e; d] (N = 5), solved for the DARE
//   P = A_N^T P A_N - A_N^T P B_N (R + B_N^T P B_N)^{-1} B_N^T P A_N + Q_N,
//   Q_N = blockdiag(Q, Q_z, 0),  du = -K x,  K = (R + B_N^T P B_N)^{-1} B_N^T P A_N.
// d carries no weight of its own: the cost is the report's, on e (and z) and du. As for LQR
// and LQI, K(theta) = K(0) T^T with T = blockdiag(R(theta), 1, I) when Q weighs x and y alike;
// with diagonal weights the problem at theta = 0 splits into (x, z_along, d_V) driven by V and
// (y, theta, z_cross, d_omega) driven by omega, each by the doubling algorithm of riccati.cc.
class LagLqrSolver {
 public:
  // `motor_lag` [s] >= 0 (0: a = beta = 0, d leaves e alone and K_error is the report's
  // LQR gain), `dt` [s]; `q_integral` weighs z_along and z_cross (LQI) when given.
  // @throws std::invalid_argument if Q or R is rejected by check_state_weight() or
  //         check_input_weight().
  // @throws std::invalid_argument if a weight of q_integral is not finite and positive.
  // @throws std::invalid_argument if dt is not finite and positive.
  // @throws std::invalid_argument if motor_lag is not finite and non-negative.
  LagLqrSolver(const StateMatrix& q, const InputWeight& r, double dt, double motor_lag,
               const std::optional<std::array<double, 2>>& q_integral = std::nullopt,
               DareOptions options = {});

  // The gain at (V_d [m/s], theta_d [rad]), from scratch: the DARE by doubling.
  LagLqrSolution solve(double v_d, double theta_d) const noexcept;

  // The same gain, warm-started from the last call's: V_d moves the block omega drives only
  // (the block V drives is the same at every reference and solved once, in the constructor),
  // and from the last P of that block Newton's method for the DARE (Hewer's iteration: the
  // closed loop's Stein equation P = A_K^T P A_K + Q + K^T R K, then K from P) converges in
  // two or three steps. The same V_d as the last call's answers the last gain; a Newton step
  // that does not contract, an unstable closed loop or a residual above kWarmResidual falls
  // back to solve(). Weights that are not decoupled always take solve().
  LagLqrSolution solve_warm(double v_d, double theta_d) noexcept;
  // Forget the warm start (the next solve_warm() solves from scratch).
  void reset_warm() noexcept { warm_valid_ = false; }
  // How many solve_warm() calls solved from scratch (the first, and each fallback).
  long cold_solves() const { return cold_solves_; }

  bool integral() const { return q_integral_.has_value(); }
  bool decoupled() const { return decoupled_; }

  // The relative DARE residual (dare_residual()'s) a warm-started block must reach.
  static constexpr double kWarmResidual = 1e-11;
  // At most this many Newton steps per warm start.
  static constexpr int kWarmIterations = 6;

 private:
  LagLqrSolution solve_general(double v_d, double theta_d) const noexcept;
  LagLqrSolution solve_decoupled(double v_d) const noexcept;
  // The block omega drives at V_d: (y, theta, d_omega), or with integrals
  // (y, theta, z_cross, d_omega); its matrices, padded to 4 x 4 (the last row and column
  // unused without integrals).
  struct CrossBlock {
    Eigen::Matrix4d p = Eigen::Matrix4d::Zero();
    Eigen::RowVector4d k = Eigen::RowVector4d::Zero();
    bool converged = false;
    int iterations = 0;
    double residual = 0.0;
    double spectral_radius = 0.0;
  };
  CrossBlock cross_cold(double v_d) const noexcept;
  bool cross_warm(double v_d, CrossBlock& block) const noexcept;
  LagLqrSolution combine(const CrossBlock& cross) const noexcept;

  StateMatrix q_;
  InputWeight r_;
  double dt_;         // [s]
  double motor_lag_;  // [s]
  double a_;
  double beta_;
  std::optional<std::array<double, 2>> q_integral_;
  DareOptions options_;
  bool rotation_invariant_;
  bool decoupled_;
  // The block V drives, at every reference the same (decoupled weights only): its gains on
  // (x, z_along, d_V) (z_along's zero without integrals) and status.
  Eigen::RowVector3d along_k_ = Eigen::RowVector3d::Zero();
  bool along_converged_ = false;
  int along_iterations_ = 0;
  double along_residual_ = 0.0;
  double along_spectral_radius_ = 0.0;
  // The warm start: the last cross block and its V_d.
  CrossBlock warm_;
  double warm_v_ = 0.0;  // [m/s]
  bool warm_valid_ = false;
  long cold_solves_ = 0;
};

// The pair (A_N, B_N) above at (V_d, theta_d): N = 7 with integrals, else 5.
void lag_model(double v_d, double theta_d, double dt, double motor_lag, bool integral,
               Eigen::MatrixXd& a, Eigen::MatrixXd& b);

}  // namespace ddrive
