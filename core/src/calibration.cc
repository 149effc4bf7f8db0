#include "ddrive/core/calibration.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace ddrive {
namespace {

constexpr int kWheels = 2;
constexpr const char* kWheelNames[kWheels] = {"left", "right"};
constexpr const char* kDirectionNames[2] = {"forward", "reverse"};
// Bisection over [0, 255] takes ceil(log2(255)) = 8 measurements.
constexpr int kBisectionSteps = 8;
// The fit uses commands from this share of the way between L and 255 upwards, where the
// map is linear; right at the deadband edge stiction bends it.
constexpr double kFitStart = 0.2;

double speed_of(const WheelSpeeds& speeds, int wheel) {
  return wheel == 0 ? speeds.left : speeds.right;
}

}  // namespace

MotorModel CalibrationResult::motor_model() const {
  auto direction = [](const DirectionCalibration& c) {
    return MotorDirection{c.slope, c.deadband};
  };
  MotorModel model;
  model.left = WheelMotor{direction(left.forward), direction(left.reverse)};
  model.right = WheelMotor{direction(right.forward), direction(right.reverse)};
  return model;
}

CalibrationProcedure::CalibrationProcedure(CalibrationOptions options) : options_(options) {
  begin_direction();
}

void CalibrationProcedure::begin_direction() {
  phase_ = Phase::kFullSpeed;
  fit_index_ = 0;
  for (WheelSearch& search : search_) search = WheelSearch{};
}

DirectionCalibration& CalibrationProcedure::slot(int wheel) {
  WheelCalibration& calibration = wheel == 0 ? result_.left : result_.right;
  return direction_ == 0 ? calibration.forward : calibration.reverse;
}

int CalibrationProcedure::fit_command(int wheel, int index) const {
  const double deadband = static_cast<double>(search_[wheel].stall);
  const double span = kMaxCommand - deadband;
  const double share = kFitStart + (1.0 - kFitStart) * index / std::max(1, options_.fit_points - 1);
  return std::clamp(static_cast<int>(std::lround(deadband + share * span)),
                    search_[wheel].stall + 1, kMaxCommand);
}

std::optional<CalibrationRequest> CalibrationProcedure::next() {
  const int sign = direction_ == 0 ? 1 : -1;
  int command[kWheels] = {0, 0};
  switch (phase_) {
    case Phase::kDone:
    case Phase::kFailed:
      return std::nullopt;
    case Phase::kFullSpeed:
      command[0] = command[1] = kMaxCommand;
      break;
    case Phase::kBisect:
      for (int wheel = 0; wheel < kWheels; ++wheel) {
        const WheelSearch& search = search_[wheel];
        command[wheel] = search.moving - search.stall > 1 ? (search.stall + search.moving) / 2 : 0;
      }
      break;
    case Phase::kFit:
      for (int wheel = 0; wheel < kWheels; ++wheel) command[wheel] = fit_command(wheel, fit_index_);
      break;
  }
  pending_ = CalibrationRequest{sign * command[0], sign * command[1], options_.settle_time,
                                options_.measure_time};
  return pending_;
}

void CalibrationProcedure::record(const WheelSpeeds& measured) {
  if (phase_ == Phase::kDone || phase_ == Phase::kFailed) return;
  ++measurements_;
  const int sign = direction_ == 0 ? 1 : -1;
  const int requested[kWheels] = {pending_.left, pending_.right};
  for (int wheel = 0; wheel < kWheels; ++wheel) {
    const double speed = speed_of(measured, wheel);
    const std::string name =
        std::string(kWheelNames[wheel]) + " wheel " + kDirectionNames[direction_];
    if (!std::isfinite(speed)) {
      phase_ = Phase::kFailed;
      failure_ = name + ": the measured speed is not a number";
      return;
    }
    // A wheel turning against its command means swapped wiring or encoder polarity.
    if (requested[wheel] != 0 && speed * sign < -options_.stall_speed) {
      phase_ = Phase::kFailed;
      failure_ = name + ": turns the wrong way (" + std::to_string(speed) +
                 " rad/s); check the motor wiring and the encoder polarity";
      return;
    }
    const double magnitude = std::abs(speed);
    WheelSearch& search = search_[wheel];
    switch (phase_) {
      case Phase::kFullSpeed:
        if (magnitude < options_.min_omega_255) {
          phase_ = Phase::kFailed;
          failure_ =
              name + ": never moves (" + std::to_string(magnitude) + " rad/s at command 255)";
          return;
        }
        slot(wheel).omega_255 = magnitude;
        search.samples.emplace_back(kMaxCommand, magnitude);
        break;
      case Phase::kBisect: {
        if (requested[wheel] == 0) break;
        const int command = std::abs(requested[wheel]);
        if (magnitude < options_.stall_speed) {
          search.stall = command;
        } else {
          search.moving = command;
        }
        break;
      }
      case Phase::kFit:
        search.samples.emplace_back(std::abs(requested[wheel]), magnitude);
        break;
      case Phase::kDone:
      case Phase::kFailed:
        break;
    }
  }

  switch (phase_) {
    case Phase::kFullSpeed:
      phase_ = Phase::kBisect;
      break;
    case Phase::kBisect:
      if (search_[0].moving - search_[0].stall <= 1 && search_[1].moving - search_[1].stall <= 1) {
        phase_ = Phase::kFit;
      }
      break;
    case Phase::kFit:
      if (++fit_index_ >= options_.fit_points) finish_direction();
      break;
    case Phase::kDone:
    case Phase::kFailed:
      break;
  }
}

void CalibrationProcedure::finish_direction() {
  for (int wheel = 0; wheel < kWheels; ++wheel) {
    const WheelSearch& search = search_[wheel];
    DirectionCalibration& out = slot(wheel);
    out.deadband = search.stall;
    // Least squares n = slope * omega + intercept over the samples (omega_i, n_i).
    const auto count = static_cast<Eigen::Index>(search.samples.size());
    Eigen::MatrixX2d design(count, 2);
    Eigen::VectorXd commands(count);
    for (Eigen::Index i = 0; i < count; ++i) {
      design(i, 0) = search.samples[static_cast<std::size_t>(i)].second;
      design(i, 1) = 1.0;
      commands(i) = search.samples[static_cast<std::size_t>(i)].first;
    }
    const Eigen::Vector2d fit = design.colPivHouseholderQr().solve(commands);
    out.slope = fit(0);
    out.intercept = fit(1);
    out.samples = static_cast<int>(count);
    if (!(out.slope > 0.0) || !std::isfinite(out.slope)) {
      phase_ = Phase::kFailed;
      failure_ = std::string(kWheelNames[wheel]) + " wheel " + kDirectionNames[direction_] +
                 ": speed does not grow with the command";
      return;
    }
    // Residual in speed: omega_i against (n_i - intercept) / slope.
    double squares = 0.0;
    for (Eigen::Index i = 0; i < count; ++i) {
      const double predicted = (commands(i) - out.intercept) / out.slope;
      squares += (design(i, 0) - predicted) * (design(i, 0) - predicted);
    }
    out.residual = std::sqrt(squares / static_cast<double>(std::max<Eigen::Index>(count, 1)));
  }
  if (direction_ == 0) {
    direction_ = 1;
    begin_direction();
  } else {
    phase_ = Phase::kDone;
  }
}

double CalibrationProcedure::progress() const {
  if (phase_ == Phase::kDone) return 1.0;
  const double per_direction = 1.0 + kBisectionSteps + options_.fit_points;
  return std::min(0.99, measurements_ / (2.0 * per_direction));
}

std::string CalibrationProcedure::phase_name() const {
  const std::string direction = kDirectionNames[direction_];
  switch (phase_) {
    case Phase::kFullSpeed:
      return direction + ": full speed";
    case Phase::kBisect:
      return direction + ": deadband search";
    case Phase::kFit:
      return direction + ": slope fit";
    case Phase::kDone:
      return "done";
    case Phase::kFailed:
      return "failed";
  }
  return "";
}

std::optional<CalibrationResult> run_calibration(MotorRig& rig, const CalibrationOptions& options,
                                                 std::string* failure) {
  CalibrationProcedure procedure(options);
  while (std::optional<CalibrationRequest> request = procedure.next()) {
    procedure.record(rig.measure(*request));
  }
  if (procedure.failed()) {
    if (failure) *failure = procedure.failure();
    return std::nullopt;
  }
  return procedure.result();
}

}  // namespace ddrive
