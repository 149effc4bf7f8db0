// Linear time-varying model predictive control along the reference, with the wheels' limits.
#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>
#include <vector>

#include "ddrive/core/box_qp.h"
#include "ddrive/core/config.h"
#include "ddrive/core/feasibility.h"
#include "ddrive/core/frame.h"
#include "ddrive/core/predictor.h"
#include "ddrive/core/types.h"

namespace ddrive {

// The reference at one stage of the horizon, its direction of travel already chosen
// (choose_direction): V_d [m/s], theta_d [rad], omega_d [rad/s].
struct MpcStage {
  double v_d = 0.0;
  double theta_d = 0.0;
  double omega_d = 0.0;
  // The input the stage's cost is taken about, beyond u_d: u_ref = u_d + [v_lead, omega_lead]
  // [m/s, rad/s] (a lead of the wheels' lag; 0: about u_d). In the prediction through B[k].
  double v_lead = 0.0;
  double omega_lead = 0.0;
  // [rad/s] on u_ref's omega and not in the prediction: a turn the plant adds that the model
  // does not have (a weak motor's), cancelled.
  double omega_trim = 0.0;
};

// The MPC law's settings from a RunConfig (control.horizon, control.max_iterations, the robot
// and its wheels' limits; `bounded` when constraints are enabled).
struct MpcSettings {
  int horizon = 20;  // [steps]
  int max_iterations = 30;
  RobotGeometry robot;
  WheelLimits limits;
  bool bounded = true;
  // lqr.integral: integral action in the plan (the state gains the integrals, as LQI's).
  std::optional<IntegralConfig> integral;
};

struct MpcStep {
  UnicycleInput command;      // u_0 = u_ref[0] + T z_0, valid when converged
  bool converged = false;     // the QP converged within max_iterations to a finite answer
  int iterations = 0;         // of the QP
  double kkt_residual = 0.0;  // of the QP
  int active_count = 0;       // wheel speeds at a limit over the horizon
};

// Over a horizon of N stages k = 0..N-1, with e_0 the tracking error now, the error model of
// the report's linearization along the reference (A[k], B[k] of linearize() at stage k),
//
//   e[k+1] = A[k] e[k] + B[k] (u[k] - u_d[k]),   u[k] = T w[k],
//   T = [[r/2, r/2], [-r/(2R), r/(2R)]]  (V and omega from the wheel speeds [w_L, w_R]),
//
// minimizes over the wheel speeds w[0..N-1] [rad/s]
//
//   sum_{k=1}^{N-1} e[k]^T Q e[k] + e[N]^T P e[N] + sum_{k=0}^{N-1} du[k]^T R du[k],
//   du[k] = u[k] - u_d[k],
//
// subject to -reverse limit <= w[k] <= forward limit, per wheel (WheelLimits). P is the DARE's
// solution at the last stage's (A, B), so that with one stage and no active limit the command
// is the LQR law's u = -K e + u_d. The decision variables are z[k] = w[k] - w_d[k] with
// w_d = T^{-1} u_d; the condensed QP has H = G^T Qbar G + blockdiag(T^T R T) (2N x 2N) and
// g = G^T Qbar F e_0, where e = F e_0 + G z stacks e[1..N] and Qbar = blockdiag(Q, .., Q, P).
// Each solve starts from the previous answer shifted by one stage (wheel speeds and active set).
// With a stage's lead l[k] = [v_lead, omega_lead] the input is taken about u_ref = u_d + l:
// du[k] = u[k] - u_ref[k] in the cost and z[k] = w[k] - T^{-1} u_ref[k], with B[k] l[k] in the
// free response (and omega_trim on u_ref's omega only, outside the prediction).
//
// With the wheels' lag in the model (`motor_lag` given: control.model), the state is lag_model()'s
// x = [e; d] (lag_lqr.h, N = 5), d = w_lag - u_d the lagged chassis speeds' deviation from the
// reference's, and the prediction is
//
//   x[k+1] = A_5[k] x[k] + B_5[k] T z[k] + c[k],   c[k] = [0, 0, 0, u_d[k] - u_d[k+1]],
//
// c[k] because d is a deviation from a reference speed that moves on (lag_model() leaves it out:
// the LQR's feedforward leads the lag instead; here the QP leads it). The cost is as above with
// Q_5 = blockdiag(Q, 0) and P 5 x 5 (the 5-state DARE's). x_0 is the state the step's command
// lands on (LandingPredictor: the commands in flight already taken), so the stages are the
// reference from that moment on.
//
// With integral action (`q_integral` given: lqr.integral), the state gains LQI's integrals
// z = [z_along, z_cross] [m s] of the position error in the desired frame (lqi.h):
//
//   z[k+1] = z[k] + dt R(theta_d[k])^T e_xy[k],
//
// kinematic: x = [e; z] (5), A_5[k], B_5[k] of augmented_model(); with the lag: x = [e; z; d]
// (7), lag_model() with integrals, c[k] on d as above. The stage weight is blockdiag(Q, Q_z)
// (blockdiag(Q, Q_z, 0) with the lag) and P the augmented DARE's, so that with one stage and no
// active limit the command is one LQI step, u = -K [e; z] + u_d.
class MpcSolver {
 public:
  using LagState = Eigen::Matrix<double, 5, 1>;           // x = [e; d]
  using LagMatrix = Eigen::Matrix<double, 5, 5>;          // P on x
  using IntegralState = Eigen::Matrix<double, 5, 1>;      // x = [e; z]
  using IntegralMatrix = Eigen::Matrix<double, 5, 5>;     // P on x
  using LagIntegralState = Eigen::Matrix<double, 7, 1>;   // x = [e; z; d]
  using LagIntegralMatrix = Eigen::Matrix<double, 7, 7>;  // P on x

  // `limits` bound the wheels; `bounded` false drops the bounds (an unconstrained plant);
  // `motor_lag` [s] puts the wheels' lag in the prediction (the state x = [e; d]);
  // `q_integral` weighs the integrals z_along, z_cross in it (x = [e; z] or [e; z; d]).
  // @throws std::invalid_argument if horizon is not in [1, 100] or max_iterations < 1.
  // @throws std::invalid_argument if motor_lag is not finite and in [0, 1] s.
  // @throws std::invalid_argument if a weight of q_integral is not finite and positive.
  MpcSolver(const StateMatrix& q, const InputWeight& r, double dt, const RobotGeometry& robot,
            const WheelLimits& limits, bool bounded, int horizon, int max_iterations,
            std::optional<double> motor_lag = std::nullopt,
            std::optional<std::array<double, 2>> q_integral = std::nullopt);

  // The step's command for the error e_0 and the horizon's `stages` (horizon() of them), with
  // the terminal weight `p`. Never throws, never allocates. Not converged when the solver
  // has the lag in its model.
  MpcStep solve(const State& e0, const std::vector<MpcStage>& stages,
                const StateMatrix& p) noexcept;

  // With the lag in the model: the command for the landing state x_0 = [e_0; d_0] and the
  // stages k = 0..N (horizon() + 1 of them; stage N gives u_d[N] for c[N-1]), with the 5 x 5
  // terminal weight `p`. Never throws, never allocates. Not converged without the lag.
  MpcStep solve_lagged(const LagState& x0, const std::vector<MpcStage>& stages,
                       const LagMatrix& p) noexcept;

  // With integral action and no lag: the command for x_0 = [e_0; z_0] and horizon() stages,
  // with the 5 x 5 terminal weight `p` (LqiSolver's P). Never throws, never allocates. Not
  // converged for a solver of another state.
  MpcStep solve_integral(const IntegralState& x0, const std::vector<MpcStage>& stages,
                         const IntegralMatrix& p) noexcept;

  // With integral action and the lag: the command for x_0 = [e_0; z_0; d_0] and horizon() + 1
  // stages, with the 7 x 7 terminal weight `p`. Never throws, never allocates. Not converged
  // for a solver of another state.
  MpcStep solve_lagged_integral(const LagIntegralState& x0, const std::vector<MpcStage>& stages,
                                const LagIntegralMatrix& p) noexcept;

  // Forgets the warm start (the next solve starts from z = 0, no active bound).
  void reset() noexcept { warm_ = false; }

  int horizon() const { return horizon_; }
  // 3, plus 2 with the lag in the model, plus 2 with integral action.
  int state_size() const { return 3 + (lagged_ ? 2 : 0) + (integral_ ? 2 : 0); }

  // The last solve's predicted states x[1..N] (state_size() N: x of each stage)
  // and wheel speeds w[0..N-1] (2N) [rad/s].
  const Eigen::VectorXd& predicted_errors() const { return predicted_; }
  const Eigen::VectorXd& wheel_speeds() const { return wheels_; }

 private:
  // H, g, the warm start, the QP and the answer, once G, Qbar G, F x_0 and the box are built.
  MpcStep solve_condensed(const MpcStage& first) noexcept;
  void set_stage_box(int k, const MpcStage& stage) noexcept;
  // Stage k's rows: F x_0 (`free`, x[k+1] with z = 0), G (A[k] times the row above, B[k] T on
  // the diagonal) and Qbar G (`weight`: Q, or P on the last stage).
  // The lag-aware condensations, x = [e; d] (N = 5) or [e; z; d] (N = 7): x[k+1] = A_N[k] x[k]
  // + B_N[k] T z[k] + c[k], c[k] the reference's change of speed on d, the last two states;
  // `q` the stage weight. Both differ only in N.
  template <int N>
  MpcStep solve_lagged_stages(const Eigen::Matrix<double, N, 1>& x0,
                              const std::vector<MpcStage>& stages,
                              const Eigen::Matrix<double, N, N>& p,
                              const Eigen::Matrix<double, N, N>& q) noexcept;
  template <int N>
  void stack_stage(int k, const Eigen::Matrix<double, N, N>& a,
                   const Eigen::Matrix<double, N, 2>& bt, const Eigen::Matrix<double, N, 1>& free,
                   const Eigen::Matrix<double, N, N>& weight) noexcept;

  StateMatrix q_;
  InputWeight r_;
  double dt_;  // [s]
  bool lagged_ = false;
  double motor_lag_ = 0.0;  // [s]
  bool integral_ = false;
  Eigen::MatrixXd lag_a_;             // A_5[k], 5 x 5 (A_7[k] with integrals)
  Eigen::MatrixXd lag_b_;             // B_5[k], 5 x 2 (B_7[k])
  LagMatrix q_lag_;                   // blockdiag(Q, 0)
  IntegralMatrix q_integral_;         // blockdiag(Q, Q_z)
  LagIntegralMatrix q_lag_integral_;  // blockdiag(Q, Q_z, 0)
  Eigen::Matrix2d t_;                 // [V, omega] = T [w_L, w_R]
  Eigen::Matrix2d t_inv_;             // T^{-1}
  Eigen::Matrix2d r_wheels_;          // T^T R T
  double lower_[2];                   // [rad/s], per wheel
  double upper_[2];                   // [rad/s]
  int horizon_;
  BoxQpOptions options_;
  BoxQpSolver qp_;
  bool warm_ = false;
  Eigen::MatrixXd g_matrix_;  // G, 3N (5N) x 2N
  Eigen::MatrixXd weighted_;  // Qbar G
  Eigen::MatrixXd h_;         // H
  Eigen::VectorXd free_;      // F e_0 (F x_0 + the sum of c)
  Eigen::VectorXd gradient_;  // g
  Eigen::VectorXd lo_, hi_, z_;
  Eigen::VectorXi active_;
  Eigen::VectorXd wheels_;     // w = z + w_d of the last answer
  Eigen::VectorXd predicted_;  // e[1..N] (x[1..N]) of the last answer
  Eigen::VectorXd w_d_;        // w_d over the horizon
};

// The path a plan drives, for the frame (Frame::Mpc::path): from `start`, with the wheels
// turning at `wheels_now` [rad/s], each stage's planned wheel speeds `planned` (2N, [w_L, w_R]
// per stage, MpcSolver::wheel_speeds()) held for dt through the lag `lag` (a = beta = 0: none)
// and driven along the arc of the nominal geometry (integrate_arc). Writes the position after
// every stride-th stage and after the last, stride = max(4, ceil(N / Frame::Mpc::kMaxPathPoints)),
// so at most kMaxPathPoints of them. Never throws, never allocates.
void mpc_plan_path(const Pose& start, const WheelSpeeds& wheels_now,
                   const Eigen::Ref<const Eigen::VectorXd>& planned, double dt,
                   const RobotGeometry& robot, const LagDiscretization& lag,
                   Frame::Mpc& out) noexcept;

}  // namespace ddrive
