#include "ddrive/core/feedback_law.h"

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
  integral_.applied(command.saturated);
}

void LqiLaw::reset() noexcept { integral_.reset(); }

std::unique_ptr<FeedbackLaw> make_feedback_law(const RunConfig& config) {
  if (config.integral) {
    return std::make_unique<LqiLaw>(config.q, config.r, *config.integral, config.dt);
  }
  return std::make_unique<LqrLaw>(config.q, config.r, config.dt);
}

}  // namespace ddrive
