// LQR with integral action (LQI): the tracking error state gains the integrals of the
// along-track and cross-track position errors, taken in the desired pose's frame.
#pragma once

#include <Eigen/Core>
#include <array>
#include <complex>

#include "ddrive/core/config.h"
#include "ddrive/core/lqr.h"
#include "ddrive/core/riccati.h"
#include "ddrive/core/types.h"

namespace ddrive {

// The augmented state [e_x, e_y, e_theta, z_along, z_cross], 5 x 1.
using AugmentedState = Eigen::Matrix<double, 5, 1>;
using AugmentedMatrix = Eigen::Matrix<double, 5, 5>;
// K, 2 x 5, with u = -K [e; z].
using AugmentedGain = Eigen::Matrix<double, 2, 5>;

struct LqiSolution {
  AugmentedGain k = AugmentedGain::Zero();
  AugmentedMatrix p = AugmentedMatrix::Zero();  // the DARE's stabilizing solution
  double spectral_radius = 0.0;                 // of A - B K; below 1 means stable
  bool converged = false;
  int iterations = 0;
  double residual = 0.0;  // relative, as dare_residual()
};

// The augmented model at the reference (V_d, theta_d), with R(theta) the rotation by theta:
//   e[k+1] = A e[k] + B u[k]                   (A, B of linearize())
//   z[k+1] = z[k] + dt [R(theta_d)^T e_xy[k]]  (along, cross)
// i.e. A5 = [[A, 0], [dt C, I2]], B5 = [[B], [0]], C = [R(theta_d)^T, 0], solved for
//   P = A5^T P A5 - A5^T P B5 (R + B5^T P B5)^{-1} B5^T P A5 + Q5,  Q5 = blockdiag(Q, Q_z),
// and K = (R + B5^T P B5)^{-1} B5^T P A5. In the desired pose's frame the model does not
// depend on theta_d, so K(theta) = K(0) blockdiag(R(theta)^T, 1, I2) when Q weighs x and y
// alike; with diagonal weights the problem at theta = 0 splits into (x, z_along) driven by V
// (a 2x2 DARE) and (y, theta, z_cross) driven by omega (a 3x3 one), each by the doubling
// algorithm of riccati.cc.
class LqiSolver {
 public:
  // `q_integral` weighs z_along and z_cross; `dt` [s] is the control period.
  // @throws std::invalid_argument if Q or R is rejected by check_state_weight() or
  //         check_input_weight().
  // @throws std::invalid_argument if a weight of q_integral is not finite and positive.
  // @throws std::invalid_argument if dt is not finite and positive.
  LqiSolver(const StateMatrix& q, const InputWeight& r, const std::array<double, 2>& q_integral,
            double dt, DareOptions options = {});

  LqiSolution solve(double v_d, double theta_d) const noexcept;

  bool decoupled() const { return decoupled_; }

 private:
  LqiSolution solve_general(double v_d, double theta_d) const noexcept;
  LqiSolution solve_decoupled(double v_d) const noexcept;

  StateMatrix q_;
  InputWeight r_;
  std::array<double, 2> q_integral_;
  double dt_;  // [s]
  DareOptions options_;
  bool rotation_invariant_;
  bool decoupled_;
};

// The integrals of a tracker with integral action, and their anti-windup.
//
// Each step: u = -K [e; z] + u_d with K from LqiSolver at the step's (V_d, theta_d); the
// step's increment dz = dt R(theta_d)^T e_xy is added once the command went out (applied()):
// - conditional: not while a wheel saturates, and each integral clamped to +-limit [m s];
// - clamp: always, clamped; none: always, unbounded.
// The integrals restart from zero when the desired frame turns by more than pi/2 in one step
// (the reference reversed, or the tracker chose the other direction) or on reset().
class IntegralAction {
 public:
  // @throws std::invalid_argument as LqiSolver's constructor.
  IntegralAction(const StateMatrix& q, const InputWeight& r, const IntegralConfig& config,
                 double dt);

  // The command for the error e = q - q_d at the reference (V_d, omega_d, theta_d); `lqr`
  // receives the gain's error columns (2 x 3), the closed loop's spectral radius and status.
  // The step integrates `integrand` [m] (world frame) in place of e_xy when it is given.
  UnicycleInput control(const State& error, double v_d, double omega_d, double theta_d,
                        LqrSolution& lqr, const Eigen::Vector2d* integrand = nullptr) noexcept;
  void applied(bool saturated) noexcept;
  void reset() noexcept;

  const Eigen::Vector2d& integrals() const { return z_; }  // [m s], along and cross
  const LqiSolver& solver() const { return solver_; }

 private:
  LqiSolver solver_;
  IntegralConfig config_;
  double dt_;  // [s]
  Eigen::Vector2d z_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d pending_ = Eigen::Vector2d::Zero();
  bool has_pending_ = false;
  double last_theta_ = 0.0;  // [rad]
  bool has_last_ = false;
};

// The augmented pair (A5, B5) at (V_d, theta_d), as LqiSolver solves it.
void augmented_model(double v_d, double theta_d, double dt, AugmentedMatrix& a,
                     Eigen::Matrix<double, 5, 2>& b);

}  // namespace ddrive
