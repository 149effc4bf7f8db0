// What a command leaving the controller meets when it reaches the wheels: the pose and the
// wheel speeds predicted for that moment from the measured pose, the commands still in
// flight and the wheels' lag, as the controller's model (ControlModel) believes the robot.
#pragma once

#include <vector>

#include "ddrive/core/config.h"
#include "ddrive/core/types.h"

namespace ddrive {

// A first-order lag d omega / dt = (u - omega) / tau held over one step of dt with u
// constant, discretized exactly:
//   omega[k+1] = a omega[k] + (1 - a) u,          a = exp(-dt / tau)
//   angle[k+1] = angle[k] + dt (beta omega[k] + (1 - beta) u),  beta = tau (1 - a) / dt
// beta is the share of the step's travel owed to the speed at its start. tau = 0: a = beta = 0.
struct LagDiscretization {
  double a = 0.0;
  double beta = 0.0;
};
LagDiscretization discretize_lag(double motor_lag, double dt) noexcept;

// The state a command lands on.
struct Landing {
  Pose pose;               // where the robot is when the command reaches the wheels
  WheelSpeeds wheels;      // [rad/s], the wheels' speeds then (their lag state)
  UnicycleInput velocity;  // [m/s, rad/s], the same as the chassis' V and omega
};

// The plant as SimulatedPlant models it (plant.h), with the believed lag tau and latency
// L = m dt + f (m whole steps, f in [0, dt)): step k's command reaches the wheels at
// k dt + L, so over [k dt, k dt + L] the wheels follow commands k - m - 1 (for f) to k - 1,
// all already sent. predict() integrates the lag exactly over those pieces and the pose
// along the arc each piece's wheel travel gives (integrate_arc, the nominal geometry). The
// wheel speeds at k dt are the model's own, run open loop from the commands sent (the
// encoders' one-step averages are too coarse to seed a lag of a few steps).
//
// Usage, once per control step k:
//   const Landing landing = predictor.predict(measured_pose);  // the law acts on this
//   ... the law's command, mapped to the wheels ...
//   predictor.sent(wheel_targets);  // what the motors make of the command, e.g. the
//                                   // motor map's speeds for the integer counts
// With tau = L = 0, predict() returns the measured pose and the last target.
class LandingPredictor {
 public:
  // `dt` [s] is the control period.
  // @throws std::invalid_argument if dt is not finite and positive.
  // @throws std::invalid_argument if a time of the model is not finite and in [0, 1] s.
  LandingPredictor(const ControlModel& model, double dt, const RobotGeometry& robot);

  // The state at k dt + L from the pose measured at k dt.
  Landing predict(const Pose& measured) const noexcept;

  // The pose at (k + 1) dt from the pose measured at k dt, with `target` step k's command
  // (not yet sent): what the next measurement should read if the robot is as believed.
  Pose next_pose(const Pose& measured, const WheelSpeeds& target) const noexcept;

  // The wheel speeds [rad/s] step k's command asks of the motors: it joins the commands in
  // flight and the believed wheel speeds advance to (k + 1) dt. Once per step, after predict().
  void sent(const WheelSpeeds& target) noexcept;

  // Back to the start of a run: the wheels at rest, nothing in flight.
  void reset() noexcept;

  double latency() const { return latency_; }      // [s]
  double motor_lag() const { return motor_lag_; }  // [s]
  long delay_steps() const { return delay_steps_; }
  // The wheels' believed speeds at the current step's time k dt [rad/s].
  const WheelSpeeds& wheels_now() const { return wheels_; }

 private:
  // Wheel speeds and pose over h seconds of a constant target.
  void advance(double h, double decay, const WheelSpeeds& target, WheelSpeeds& wheels,
               Pose* pose) const noexcept;
  const WheelSpeeds& target(long k) const noexcept;  // sent at step k; zero before the first

  double motor_lag_;  // [s]
  double latency_;    // [s]
  double dt_;         // [s]
  RobotGeometry robot_;
  long delay_steps_ = 0;         // m
  double delay_fraction_ = 0.0;  // f [s]
  double decay_fraction_ = 0.0;  // exp(-f / tau), 0 without lag
  double decay_step_ = 0.0;      // exp(-dt / tau)
  double decay_rest_ = 0.0;      // exp(-(dt - f) / tau)
  long step_ = 0;
  WheelSpeeds wheels_;                // [rad/s] at step_ dt
  std::vector<WheelSpeeds> targets_;  // the last m + 2 sent, by step modulo the size
};

}  // namespace ddrive
