// One emulated wheel: the report's constrained motor (§4.3) with a first-order lag, speed
// noise, battery sag and an encoder. Pure computation, no I/O, so tests can drive it directly.
#pragma once

#include <cstdint>
#include <random>

#include "ddrive/core/motor_map.h"

namespace ddrive::emulator {

struct WheelPhysics {
  WheelMotor motor;             // per-direction slope and deadband L
  double time_constant = 0.05;  // [s], the motor's first-order lag
  double noise = 0.03;          // [rad/s], standard deviation of the speed noise while moving
  double battery_sag = 0.02;    // [fraction of speed lost per hour of driving]
  double min_battery = 0.7;     // [fraction], the sag stops here
  std::int64_t ticks_per_rev = 1440;
};

class EmulatedWheel {
 public:
  EmulatedWheel(const WheelPhysics& physics, std::uint64_t seed);

  void set_command(int counts);  // [counts], clamped to [-255, 255]
  int command() const { return command_; }
  // Advances the wheel by dt [s] at the current command; noise is drawn once per call.
  void advance(double dt);
  // A stalled wheel is blocked: it stops at once and turns no more, whatever the command.
  void set_stalled(bool stalled) { stalled_ = stalled; }
  bool stalled() const { return stalled_; }

  double angle() const { return angle_; }      // [rad], cumulative
  double speed() const { return speed_; }      // [rad/s], actual
  std::int64_t ticks() const;                  // the encoder: floor(angle * ticks_per_rev / 2 pi)
  double battery() const { return battery_; }  // [fraction] of full-charge speed
  bool moving() const { return speed_ != 0.0 || target_ != 0.0; }

 private:
  WheelPhysics physics_;
  std::mt19937_64 random_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  int command_ = 0;
  double target_ = 0.0;   // [rad/s], steady-state speed for the command at full battery
  double speed_ = 0.0;    // [rad/s]
  double angle_ = 0.0;    // [rad]
  double battery_ = 1.0;  // [fraction]
  bool stalled_ = false;
};

}  // namespace ddrive::emulator
