// The seam between a follower and its control law. A follower (the trajectory tracker, the
// heading path follower, the cross-track path follower) decides the reference and the error
// each step; a FeedbackLaw turns them into the command. The report's LQR and LQI are laws.
#pragma once

#include <memory>
#include <optional>

#include "ddrive/core/config.h"
#include "ddrive/core/lqi.h"
#include "ddrive/core/lqr.h"
#include "ddrive/core/reference.h"
#include "ddrive/core/types.h"

namespace ddrive {

// The desired states of the steps ahead of the current one, for a law that predicts (MPC).
// A follower hands one to its law each step; what it answers holds for that step only.
class ReferenceAhead {
 public:
  virtual ~ReferenceAhead() = default;
  // The desired state `steps` >= 0 control steps ahead of the current one (0: the current
  // step's). Asked in increasing order of `steps` within a step, it costs one evaluation each.
  virtual DesiredState at(int steps) noexcept = 0;
};

// What a law gets at one control step.
struct LawInput {
  long step = 0;         // the reference's step k (t = k dt when nothing held it)
  Pose pose;             // the measured pose q
  State error;           // e = q - q_d, angle wrapped; what multiplies K
  double v_d = 0.0;      // [m/s], V_d, at least kMinReferenceSpeed in magnitude
  double omega_d = 0.0;  // [rad/s], omega_d
  double theta_d = 0.0;  // [rad], theta_d (V_d < 0 and theta_d turned by pi when reversed)
  // The position error [m] (world frame) an integrating law integrates, when it is not the
  // error's own e_xy: the heading followers' error is [0, 0, e_theta], and they integrate the
  // robot's offset from the leg into the waypoint instead.
  std::optional<Eigen::Vector2d> integrand;
  // The reference over the steps ahead; never null while the law runs.
  ReferenceAhead* ahead = nullptr;
};

// What went out after the law's command: the command as sent [m/s, rad/s] (allocated, when
// the allocation changed it), its wheel speeds [rad/s], and whether a wheel asked for more than
// its limit.
struct AppliedCommand {
  UnicycleInput command;
  WheelSpeeds wheels;
  bool saturated = false;
};

// A control law: u = law(e, reference). Built at configure time (where it may throw); never
// throws afterwards. The follower calls, per step that computes a command:
//   control(input, report)  once, then
//   applied(command)        once the command went out (not when the run stopped there).
// A step that holds (the start's turn in place) or finishes calls neither.
class FeedbackLaw {
 public:
  virtual ~FeedbackLaw() = default;

  // The command for the step. `report` receives what the frame records: K (2 x 3, the error's
  // columns; zero when the law has none), the closed loop's spectral radius and status
  // (converged, iterations, residual); it comes in default-constructed.
  virtual UnicycleInput control(const LawInput& input, LqrSolution& report) noexcept = 0;

  // The command of the last control() went out as `command`.
  virtual void applied(const AppliedCommand& /*command*/) noexcept {}

  // Forget the state carried between steps (integrals, commands in flight, warm starts).
  virtual void reset() noexcept {}
};

// The report's LQR: u = -K e + [V_d, omega_d], K from the DARE at (V_d, theta_d).
class LqrLaw final : public FeedbackLaw {
 public:
  // @throws std::invalid_argument as LqrSolver's constructor.
  LqrLaw(const StateMatrix& q, const InputWeight& r, double dt);

  UnicycleInput control(const LawInput& input, LqrSolution& report) noexcept override;

  const LqrSolver& solver() const { return solver_; }

 private:
  LqrSolver solver_;
};

// LQI (lqi.h): u = -K [e; z] + [V_d, omega_d], the integrals z of the along- and cross-track
// errors added once the command went out, as IntegralAction does.
class LqiLaw final : public FeedbackLaw {
 public:
  // @throws std::invalid_argument as IntegralAction's constructor.
  LqiLaw(const StateMatrix& q, const InputWeight& r, const IntegralConfig& config, double dt);

  UnicycleInput control(const LawInput& input, LqrSolution& report) noexcept override;
  void applied(const AppliedCommand& command) noexcept override;
  void reset() noexcept override;

  const IntegralAction& integral() const { return integral_; }

 private:
  IntegralAction integral_;
};

// The law a config asks for: LQI when lqr.integral is given, else the report's LQR, with the
// config's Q, R and dt.
// @throws std::invalid_argument for weights the law's solver rejects.
std::unique_ptr<FeedbackLaw> make_feedback_law(const RunConfig& config);

}  // namespace ddrive
