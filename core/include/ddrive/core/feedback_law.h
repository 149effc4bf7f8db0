// The seam between a follower and its control law. A follower (the trajectory tracker, the
// heading path follower, the cross-track path follower) decides the reference and the error
// each step; a FeedbackLaw turns them into the command. The report's LQR and LQI, the lag- and
// latency-aware law (model_law.h) and MPC are laws.
#pragma once

#include <memory>
#include <optional>
#include <vector>

#include "ddrive/core/config.h"
#include "ddrive/core/frame.h"
#include "ddrive/core/lqi.h"
#include "ddrive/core/lqr.h"
#include "ddrive/core/mpc.h"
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
  // For a reference that is a place rather than a time (a path followed from the robot's
  // projection on it): its desired state at the point nearest `pose`, and a step further on;
  // false (the default) for a reference in time, which at() answers.
  virtual bool nearest(const Pose& /*pose*/, DesiredState& /*at*/,
                       DesiredState& /*next*/) noexcept {
    return false;
  }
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
  // The follower heads for a point or waypoint (ahead->at(0)'s position) rather than moving
  // along a reference: a law that predicts the pose (ModelLaw) takes the heading towards it
  // from the predicted position.
  bool heading = false;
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
  // The last control() of this law gave the command; false for a command the follower sent
  // without it (the start's turn in place, the cross-track follower's end approach), which a
  // law that keeps the commands in flight still needs to know of.
  bool from_law = true;
};

// A control law: u = law(e, reference). Built at configure time (where it may throw); never
// throws afterwards. The follower calls, per step that computes a command:
//   control(input, report)  once, then
//   applied(command)        once the command went out (not when the run stopped there).
// A step that sends a command of the follower's own (the start's turn in place) calls only
// applied(), with from_law false; a step that finishes calls neither.
class FeedbackLaw {
 public:
  virtual ~FeedbackLaw() = default;

  // The command for the step. `report` receives what the frame records: K (2 x 3, the error's
  // columns; zero when the law has none), the closed loop's spectral radius and status
  // (converged, iterations, residual); it comes in default-constructed.
  virtual UnicycleInput control(const LawInput& input, LqrSolution& report) noexcept = 0;

  // A command went out as `command`: the last control()'s when command.from_law.
  virtual void applied(const AppliedCommand& /*command*/) noexcept {}

  // What the last control() did beyond the gain, for the frame: the MPC's QP iterations and
  // whether the LQR law took over; none for the other laws.
  virtual std::optional<Frame::Mpc> mpc_report() const noexcept { return std::nullopt; }

  // Forget the state carried between steps (integrals, commands in flight, warm starts).
  virtual void reset() noexcept {}

  // The law integrates the error (LQI, the model's law with lqr.integral).
  virtual bool integrates() const noexcept { return false; }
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
  bool integrates() const noexcept override { return true; }

  const IntegralAction& integral() const { return integral_; }

 private:
  IntegralAction integral_;
};

// MPC (mpc.h) along a moving reference: the horizon's stages are the follower's desired states
// ahead (LawInput::ahead, steps 1..N-1 after the step's own), each with its direction of travel
// chosen against the one before it as the robot would meet it; the terminal weight is the
// DARE's P at the last stage. A step whose QP does not converge takes the LQR law's command.
// `report` is the LQR solution at the step's own reference either way; a converged step's
// mpc_report() has the plan's path from the measured pose (mpc_plan_path(), no lag).
// With MpcSettings::integral the plan's state is LQI's [e; z] (terminal weight LqiSolver's P at
// the last stage), the integrals z kept and anti-wound by IntegralAction (lqi.h) as LqiLaw's,
// and a step that does not converge takes the LQI law's command.
class MpcLaw final : public FeedbackLaw {
 public:
  // @throws std::invalid_argument as LqrSolver's and MpcSolver's constructors.
  MpcLaw(const StateMatrix& q, const InputWeight& r, double dt, const MpcSettings& settings);

  UnicycleInput control(const LawInput& input, LqrSolution& report) noexcept override;
  void applied(const AppliedCommand& command) noexcept override;
  void reset() noexcept override;
  std::optional<Frame::Mpc> mpc_report() const noexcept override { return report_; }
  bool integrates() const noexcept override { return integral_.has_value(); }

  const MpcSolver& solver() const { return mpc_; }
  // The integrals and their anti-windup, with MpcSettings::integral.
  const std::optional<IntegralAction>& integral() const { return integral_; }

 private:
  LqrSolver solver_;
  std::optional<IntegralAction> integral_;
  double dt_;  // [s]
  RobotGeometry robot_;
  MpcSolver mpc_;
  std::vector<MpcStage> stages_;  // the horizon's reference, directions chosen
  std::optional<Frame::Mpc> report_;
};

// Which follower a law is for: what it can do differs.
enum class FollowerKind {
  kTrajectory,  // a moving reference
  kPoint,       // a constant point, headed for
  kHeading,     // the report's path follower, heading for each waypoint
  kCrosstrack,  // the cross-track path follower
};

// The law a config asks for, for a follower of `kind`, with the config's Q, R and dt:
//   - control.law "mpc" with control.model (not zero): ModelMpcLaw (mpc_model_law.h);
//   - control.model (not zero): ModelLaw, with integral action when lqr.integral is given;
//   - control.law "mpc": MpcLaw, for every follower: its horizon is the follower's
//     LawInput::ahead (the cross-track follower's path ahead at its speed profile; a waypoint
//     or point headed for stands still over it); with lqr.integral (either MPC) the plan has
//     the integrals in its state;
//   - lqr.integral: LqiLaw;
//   - else the report's LQR.
// @throws std::invalid_argument for weights the law's solver rejects.
std::unique_ptr<FeedbackLaw> make_feedback_law(const RunConfig& config,
                                               FollowerKind kind = FollowerKind::kTrajectory);

}  // namespace ddrive
