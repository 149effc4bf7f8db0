// MPC with the controller's model of the robot (control.law "mpc" with control.model): the
// wheels' lag in the prediction, and the commands in flight before it.
#pragma once

#include <array>
#include <optional>
#include <vector>

#include "ddrive/core/config.h"
#include "ddrive/core/feedback_law.h"
#include "ddrive/core/model_law.h"
#include "ddrive/core/mpc.h"

namespace ddrive {

// With the believed motor lag tau and latency L, each step:
//   1. the pose and the lagged chassis speeds w = [V, omega] at t + L, when the command lands
//      (ModelLaw's LandingPredictor, from the commands in flight);
//   2. the reference from then on: stages k = 0..N at t + L + k dt, the follower's desired
//      states ahead interpolated between steps, each oriented against the one before it (a
//      point or waypoint headed for: the heading towards it from the predicted position, for
//      every stage);
//   3. x_0 = [e; d] with e = q(t + L) - q_d(t + L), d = w - u_d, and the QP of MpcSolver with
//      the lag (mpc.h): x = [e; d], terminal weight the 5-state DARE's P at the last stage
//      (lag_model() with Q_5 = blockdiag(Q, 0)).
//   4. on a reference in time (not a path's nearest point), each stage's input taken about
//      ModelLaw's feedforward rather than u_d: the lead s tau du_d/dt (MpcStage::v_lead,
//      omega_lead; s ModelLaw::lead_share()'s under constraints) and the weak motor's turn
//      cancelled (omega_trim = -speed_bias()(1) (V_d + v_lead)), so that with horizon 1 and no
//      active bound the command is the model law's but for the lead's remainder the plan sees.
// With lqr.integral the state is x = [e; z; d] (lag_model() with integrals), all three the
// fallback's (ModelLaw's landing with its speed bias, its reference there, its integrals with
// their anti-windup), so that z integrates the e the plan starts from; the stage weight is
// blockdiag(Q, Q_z, 0) and the terminal weight the 7-state DARE's P.
// A step whose QP does not converge takes the lag- and latency-aware LQR law's command
// (ModelLaw, with integrals when lqr.integral is given), which also gives `report` (its K on e,
// its spectral radius). The allocation applies to those steps only. Never throws once built.
class ModelMpcLaw final : public FeedbackLaw {
 public:
  // From config.control (the model set, the horizon, max_iterations), Q, R, dt, the geometry
  // and the motor map's limits when constraints are enabled.
  // @throws std::invalid_argument as ModelLaw's and MpcSolver's constructors.
  explicit ModelMpcLaw(const RunConfig& config);

  UnicycleInput control(const LawInput& input, LqrSolution& report) noexcept override;
  // Every command sent is in flight, the fallback's and the follower's own alike.
  void applied(const AppliedCommand& command) noexcept override { fallback_.applied(command); }
  void reset() noexcept override;
  std::optional<Frame::Mpc> mpc_report() const noexcept override { return report_; }
  bool integrates() const noexcept override { return fallback_.integrates(); }

  const MpcSolver& solver() const { return mpc_; }
  // The last step's x_0 = [e; d] and stages (horizon + 1).
  const MpcSolver::LagState& landing_state() const { return x0_; }
  const std::vector<MpcStage>& stages() const { return stages_; }
  // The terminal weight the last step used.
  const MpcSolver::LagMatrix& terminal_weight() const { return p_; }
  // With lqr.integral: the last step's x_0 = [e; z; d] and terminal weight.
  const MpcSolver::LagIntegralState& integral_landing_state() const { return x0_integral_; }
  const MpcSolver::LagIntegralMatrix& integral_terminal_weight() const { return p_integral_; }
  const ModelLaw& fallback() const { return fallback_; }

 private:
  ModelLaw fallback_;  // its predictor holds the commands in flight
  MpcSolver mpc_;
  StateMatrix q_;
  InputWeight r_;
  double dt_;          // [s]
  double motor_lag_;   // [s]
  double lead_steps_;  // L / dt
  RobotGeometry robot_;
  bool constrained_;                 // the lead within the wheels' limits
  Eigen::MatrixXd lag_a_;            // lag_model()'s A_5 at the last stage, sized once
  Eigen::MatrixXd lag_b_;            // and B_5
  std::vector<DesiredState> ahead_;  // the follower's steps ahead, horizon + 2 of them
  std::vector<MpcStage> stages_;     // at t + L + k dt, k = 0..N
  MpcSolver::LagState x0_ = MpcSolver::LagState::Zero();
  MpcSolver::LagMatrix p_ = MpcSolver::LagMatrix::Zero();
  std::optional<std::array<double, 2>> q_integral_;  // lqr.integral's weights
  MpcSolver::LagIntegralState x0_integral_ = MpcSolver::LagIntegralState::Zero();
  MpcSolver::LagIntegralMatrix p_integral_ = MpcSolver::LagIntegralMatrix::Zero();
  std::optional<Frame::Mpc> report_;
};

// P of the DARE of lag_model()'s pair (A_5, B_5) with Q_5 = blockdiag(Q, 0) and R
// (riccati.cc's doubling): MPC's terminal weight with the lag. Never throws; P is not finite
// when the doubling did not converge.
MpcSolver::LagMatrix lag_terminal_weight(const MpcSolver::LagMatrix& a,
                                         const Eigen::Matrix<double, 5, 2>& b, const StateMatrix& q,
                                         const InputWeight& r) noexcept;

// P of the DARE of lag_model()'s pair with integrals (A_7, B_7, x = [e; z; d]) with
// Q_7 = blockdiag(Q, Q_z, 0), Q_z = diag(q_integral), and R: MPC's terminal weight with the lag
// and integral action. Never throws; P is not finite when the doubling did not converge.
MpcSolver::LagIntegralMatrix lag_integral_terminal_weight(
    const MpcSolver::LagIntegralMatrix& a, const Eigen::Matrix<double, 7, 2>& b,
    const StateMatrix& q, const InputWeight& r, const std::array<double, 2>& q_integral) noexcept;

}  // namespace ddrive
