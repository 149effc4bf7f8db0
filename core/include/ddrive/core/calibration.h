// The motor calibration procedure (report §4.3), independent of any transport.
//
// For each wheel and direction it measures omega_255 at full command, finds the deadband L
// (the largest command that still gives zero speed) by bisection, then fits the linear map
// n = slope * omega + intercept by least squares over commands between L and 255.
// Both wheels are calibrated at once: each request carries a command per wheel.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "ddrive/core/motor_map.h"
#include "ddrive/core/types.h"

namespace ddrive {

struct CalibrationOptions {
  double stall_speed = 0.12;   // [rad/s], below this a wheel counts as stalled
  double settle_time = 0.4;    // [s], to wait after a command changes before measuring
  double measure_time = 0.6;   // [s], to average encoder speed over
  int fit_points = 8;          // commands in (L, 255] for the least-squares fit
  double min_omega_255 = 0.5;  // [rad/s], a wheel slower than this at 255 "never moves"
};

struct DirectionCalibration {
  double omega_255 = 0.0;  // [rad/s], measured speed at full command
  double deadband = 0.0;   // L [counts], by bisection
  double slope = 0.0;      // [counts per rad/s], fitted
  double intercept = 0.0;  // [counts], fitted (equals L for an ideal motor)
  double residual = 0.0;   // [rad/s], RMS of the fit
  int samples = 0;         // points in the fit
};

struct WheelCalibration {
  DirectionCalibration forward;
  DirectionCalibration reverse;
};

struct CalibrationResult {
  WheelCalibration left;
  WheelCalibration right;
  // The motor map this calibration gives (slope and L per wheel and direction).
  MotorModel motor_model() const;
};

// One measurement the procedure asks for: hold these commands for settle_time, then report
// the mean wheel speeds over measure_time.
struct CalibrationRequest {
  int left = 0;               // [counts]
  int right = 0;              // [counts]
  double settle_time = 0.0;   // [s]
  double measure_time = 0.0;  // [s]
};

// Step-driven so that a caller can run it synchronously (run_calibration) or over an
// asynchronous link: call next() for what to command, then record() what was measured.
class CalibrationProcedure {
 public:
  explicit CalibrationProcedure(CalibrationOptions options = {});

  // The next measurement to take, or nothing when the procedure has ended (done or failed).
  std::optional<CalibrationRequest> next();
  // The mean speeds [rad/s] measured for the request next() returned last.
  void record(const WheelSpeeds& measured);

  bool done() const { return phase_ == Phase::kDone; }
  bool failed() const { return phase_ == Phase::kFailed; }
  const std::string& failure() const { return failure_; }
  double progress() const;  // in [0, 1]
  std::string phase_name() const;
  const CalibrationResult& result() const { return result_; }
  int measurements() const { return measurements_; }

 private:
  enum class Phase { kFullSpeed, kBisect, kFit, kDone, kFailed };
  struct WheelSearch {
    int stall = 0;                                // largest command known to stall
    int moving = 255;                             // smallest command known to move
    std::vector<std::pair<int, double>> samples;  // (|command|, |speed|) for the fit
  };

  void begin_direction();
  void finish_direction();
  DirectionCalibration& slot(int wheel);
  int fit_command(int wheel, int index) const;

  CalibrationOptions options_;
  Phase phase_ = Phase::kFullSpeed;
  int direction_ = 0;  // 0 forward, 1 reverse
  int fit_index_ = 0;
  WheelSearch search_[2];
  CalibrationRequest pending_;
  CalibrationResult result_;
  std::string failure_;
  int measurements_ = 0;
};

// A rig the synchronous runner drives: set commands, wait, read mean encoder speeds.
class MotorRig {
 public:
  virtual ~MotorRig() = default;
  virtual WheelSpeeds measure(const CalibrationRequest& request) = 0;
};

// Runs the whole procedure against `rig`; returns the result, or nothing with `failure` set.
std::optional<CalibrationResult> run_calibration(MotorRig& rig, const CalibrationOptions& options,
                                                 std::string* failure = nullptr);

}  // namespace ddrive
