#include "ddrive/core/feedback_law.h"

#include "ddrive/core/model_law.h"
#include "ddrive/core/mpc_model_law.h"
#include "ddrive/core/trackers.h"

namespace ddrive {

LqrLaw::LqrLaw(const StateMatrix& q, const InputWeight& r, double dt) : solver_(q, r, dt) {}

UnicycleInput LqrLaw::control(const LawInput& input, LqrSolution& report) noexcept {
  report = solver_.solve(input.v_d, input.theta_d);
  // u = -K e + u_d.
  Input u;
  u.noalias() = -report.k * input.error;
  return UnicycleInput{u(0) + input.v_d, u(1) + input.omega_d};
}

LqiLaw::LqiLaw(const StateMatrix& q, const InputWeight& r, const IntegralConfig& config, double dt)
    : integral_(q, r, config, dt) {}

UnicycleInput LqiLaw::control(const LawInput& input, LqrSolution& report) noexcept {
  return integral_.control(input.error, input.v_d, input.omega_d, input.theta_d, report,
                           input.integrand ? &*input.integrand : nullptr);
}

void LqiLaw::applied(const AppliedCommand& command) noexcept {
  if (command.from_law) integral_.applied(command.saturated);
}

void LqiLaw::reset() noexcept { integral_.reset(); }

MpcLaw::MpcLaw(const StateMatrix& q, const InputWeight& r, double dt, const MpcSettings& settings)
    : solver_(q, r, dt),
      dt_(dt),
      robot_(settings.robot),
      mpc_(q, r, dt, settings.robot, settings.limits, settings.bounded, settings.horizon,
           settings.max_iterations, std::nullopt,
           settings.integral ? std::optional<std::array<double, 2>>(settings.integral->q)
                             : std::nullopt),
      stages_(static_cast<std::size_t>(settings.horizon)) {
  if (settings.integral) integral_.emplace(q, r, *settings.integral, dt);
}

UnicycleInput MpcLaw::control(const LawInput& input, LqrSolution& report) noexcept {
  // The fallback: the LQI law (its integrals restart first when the desired frame turned), or
  // the LQR law.
  UnicycleInput fallback;
  if (integral_) {
    fallback = integral_->control(input.error, input.v_d, input.omega_d, input.theta_d, report,
                                  input.integrand ? &*input.integrand : nullptr);
  } else {
    report = solver_.solve(input.v_d, input.theta_d);
    // u = -K e + u_d.
    Input u;
    u.noalias() = -report.k * input.error;
    fallback = UnicycleInput{u(0) + input.v_d, u(1) + input.omega_d};
  }
  // The horizon's reference: the step's own, then each step ahead with its direction of
  // travel chosen against the one before it, as the robot would meet it.
  const int horizon = mpc_.horizon();
  stages_[0] = MpcStage{input.v_d, input.theta_d, input.omega_d};
  for (int j = 1; j < horizon; ++j) {
    const DesiredState desired = input.ahead->at(j);
    MpcStage& stage = stages_[static_cast<std::size_t>(j)];
    stage = MpcStage{desired.v, desired.pose.theta, desired.omega};
    choose_direction(stages_[static_cast<std::size_t>(j - 1)].theta_d, stage.theta_d, stage.v_d);
  }
  const MpcStage& last = stages_.back();
  MpcStep answer;
  if (integral_) {
    const AugmentedMatrix p = integral_->solver().solve(last.v_d, last.theta_d).p;
    MpcSolver::IntegralState x0;
    x0 << input.error, integral_->integrals();
    answer = mpc_.solve_integral(x0, stages_, p);
  } else {
    const StateMatrix p = horizon == 1 ? report.p : solver_.solve(last.v_d, last.theta_d).p;
    answer = mpc_.solve(input.error, stages_, p);
  }
  report_ = Frame::Mpc{answer.iterations, !answer.converged};
  if (!answer.converged) return fallback;
  mpc_plan_path(input.pose, WheelSpeeds{}, mpc_.wheel_speeds(), dt_, robot_, LagDiscretization{},
                *report_);
  return answer.command;
}

void MpcLaw::applied(const AppliedCommand& command) noexcept {
  // LQI's anti-windup: the step's increment, once the command went out.
  if (integral_ && command.from_law) integral_->applied(command.saturated);
}

void MpcLaw::reset() noexcept {
  mpc_.reset();
  if (integral_) integral_->reset();
}

std::unique_ptr<FeedbackLaw> make_feedback_law(const RunConfig& config, FollowerKind /*kind*/) {
  // Every follower integrates: the heading followers their offset from the leg they are on
  // (LawInput::integrand).
  const bool integral = config.integral.has_value();
  if (config.control.law == ControlLaw::kMpc && ModelLaw::wanted(config)) {
    return std::make_unique<ModelMpcLaw>(config);
  }
  if (ModelLaw::wanted(config)) return std::make_unique<ModelLaw>(config, integral);
  if (config.control.law == ControlLaw::kMpc) {
    const MpcSettings settings{config.control.horizon,
                               config.control.max_iterations,
                               config.robot,
                               wheel_limits(config.constraints.motor),
                               config.constraints.enabled,
                               config.integral};
    return std::make_unique<MpcLaw>(config.q, config.r, config.dt, settings);
  }
  if (integral) {
    return std::make_unique<LqiLaw>(config.q, config.r, *config.integral, config.dt);
  }
  return std::make_unique<LqrLaw>(config.q, config.r, config.dt);
}

}  // namespace ddrive
