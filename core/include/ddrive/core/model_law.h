// The lag- and latency-aware law: the report's LQR (or LQI) on the state its command lands
// on, with the wheels' lag in the model its gain is designed for.
#pragma once

#include <Eigen/Core>
#include <optional>

#include "ddrive/core/config.h"
#include "ddrive/core/feasibility.h"
#include "ddrive/core/feedback_law.h"
#include "ddrive/core/lag_lqr.h"
#include "ddrive/core/lqr.h"
#include "ddrive/core/predictor.h"
#include "ddrive/core/reference.h"

namespace ddrive {

// With the believed motor lag tau and latency L (RunConfig::control.model), each step:
//   1. the pose and the lagged chassis speeds w = [V, omega] at t + L, when the command lands
//      (LandingPredictor, from the commands in flight);
//   2. the reference then: the follower's desired states ahead at t + L (interpolated between
//      steps, oriented as the follower drives: reversed when it reverses), or, when it stands
//      still (a point or waypoint to head for), the heading from the predicted position;
//   3. e = q(t + L) - q_d(t + L), d = w - u_d, the integrals z (LQI) of e in the desired frame
//      (of LawInput::integrand in its place when the follower gives one: a heading follower's
//      offset from its leg);
//   4. u = u_ff - K_e e - K_z z - K_d d with K from LagLqrSolver at (V_d, theta_d), and the
//      feedforward leading the lag, u_ff = u_d + s tau du_d/dt (the first-order lag's inverse
//      on the reference only, whose derivative is known ahead), s in [0, 1] the largest share
//      of the lead whose wheel speeds stay within the motor map's limits under constraints
//      (0 when u_d alone is beyond them; 1 without constraints).
//   5. the weak motor's turn (speed_bias()(1) per m/s) subtracted from the command's omega.
// On a path (the nearest point, no error along it) the along integral is held at zero.
// The integrals and their anti-windup are IntegralAction's (lqi.h). Never throws once built.
class ModelLaw final : public FeedbackLaw {
 public:
  // From config.control.model (set), Q, R, dt, the geometry, lqr.integral when `integral`,
  // and the motor map (what the wheels make of a command under constraints).
  // @throws std::invalid_argument for weights LagLqrSolver rejects or a model out of range.
  ModelLaw(const RunConfig& config, bool integral);

  // The command for the step; `report` receives K (the error's columns), the closed loop's
  // spectral radius and the DARE's status.
  UnicycleInput control(const LawInput& input, LqrSolution& report) noexcept override;
  // A command went out as command.wheels [rad/s]: every command sent is in flight (a turn in
  // place too); the integrals take the step's increment only for the law's own command.
  void applied(const AppliedCommand& command) noexcept override;
  void reset() noexcept override;
  bool integrates() const noexcept override { return integral_.has_value(); }

  // Whether `config` asks for this law: a model that is not zero.
  static bool wanted(const RunConfig& config) {
    return config.control.model.has_value() && !config.control.model->none();
  }

  const LandingPredictor& predictor() const { return predictor_; }
  const Eigen::Vector2d& integrals() const { return z_; }  // [m s], along and cross
  // The chassis speeds [m/s, rad/s] beyond the believed ones, per m/s of believed speed.
  const Eigen::Vector2d& speed_bias() const { return bias_; }
  // The last control()'s state where its command lands: the landing (the bias taken in), the
  // error e at the landing reference and d = w - u_d [m/s, rad/s] (what K multiplies).
  const Landing& landing() const { return landing_; }
  const State& landing_error() const { return error_; }
  const Eigen::Vector2d& landing_speed_deviation() const { return speed_deviation_; }
  // The share s in [0, 1] of the lead `lead` [m/s, rad/s] on `reference` whose wheel speeds
  // are within the motor map's limits (0 when `reference` alone is beyond them).
  double lead_share(const UnicycleInput& reference, const UnicycleInput& lead) const noexcept;

 private:
  void reset_integrals() noexcept;

  LandingPredictor predictor_;
  LagLqrSolver solver_;
  std::optional<IntegralConfig> integral_;
  RobotGeometry robot_;
  bool constrained_;
  MotorModel motor_;
  WheelLimits limits_;  // of motor_, for the lead
  double dt_;           // [s]
  double motor_lag_;    // [s]
  double lead_steps_;   // L / dt
  // The chassis speeds the robot makes beyond the believed ones per m/s of believed speed
  // (a weak motor): each measured pose against the one the model expected a step before,
  // per the believed speed over that step, low-passed over kBiasTime (while it moves faster
  // than kBiasMinSpeed); they join the landing's speeds and its travel over the latency.
  static constexpr double kBiasTime = 1.0;       // [s]
  static constexpr double kBiasMinSpeed = 0.05;  // [m/s]
  double expected_speed_ = 0.0;                  // [m/s]
  Eigen::Vector2d bias_ = Eigen::Vector2d::Zero();
  Pose measured_;
  Pose expected_;
  bool has_expected_ = false;
  Landing landing_;
  State error_ = State::Zero();
  Eigen::Vector2d speed_deviation_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d z_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d pending_ = Eigen::Vector2d::Zero();
  bool has_pending_ = false;
};

}  // namespace ddrive
