#include "ddrive/robot/calibration_job.h"

#include <boost/asio/post.hpp>

#include "ddrive/api/calibration_json.h"
#include "ddrive/robot/robot_registry.h"

namespace ddrive::robot {
namespace asio = boost::asio;

CalibrationJob::CalibrationJob(RobotRegistry& registry, std::shared_ptr<Robot> robot,
                               CalibrationOptions options)
    : RobotJob(registry, std::move(robot), kDriver, "calibration"),
      options_(options),
      procedure_(options) {
  phase_ = procedure_.phase_name();
}

void CalibrationJob::begin() {
  // The first command one period after the start.
  timer_.expires_after(std::chrono::milliseconds(0));
  schedule();
}

nlohmann::json CalibrationJob::status_json() const {
  std::lock_guard lock(mutex_);
  nlohmann::json out = common_json();
  out["phase"] = phase_;
  out["measurements"] = measurements_;
  out["calibration_id"] =
      calibration_id_ ? nlohmann::json(calibration_id_) : nlohmann::json(nullptr);
  out["options"] = {{"settle_time", options_.settle_time},
                    {"measure_time", options_.measure_time},
                    {"fit_points", options_.fit_points},
                    {"stall_speed", options_.stall_speed},
                    {"min_omega_255", options_.min_omega_255}};
  return out;
}

void CalibrationJob::on_tick(boost::system::error_code ec) {
  if (!tick_continues(ec)) return;
  const RobotReading reading = robot_->reading();
  if (!reading.connected || reading.epoch != epoch_) {
    finish(State::kFailed, "the robot disconnected during calibration");
    return;
  }
  const auto now = Clock::now();
  if (!request_) {
    request_ = procedure_.next();
    if (!request_) {
      if (procedure_.done()) {
        finish(State::kSaving, "");
      } else {
        finish(State::kFailed, procedure_.failure());
      }
      return;
    }
    request_start_ = now;
    window_start_.reset();
  }
  if (!robot_->command(request_->left, request_->right)) {
    finish(State::kFailed, "the robot disconnected during calibration");
    return;
  }
  const double held = std::chrono::duration<double>(now - request_start_).count();
  // Encoder silence while the wheels should turn is a fault of its own, not a stall.
  if (held > request_->settle_time + request_->measure_time + 2.0) {
    finish(State::kFailed, "the robot sends no encoder counts");
    return;
  }
  if (!window_start_) {
    if (held >= request_->settle_time && reading.last_enc) window_start_ = reading.last_enc;
  } else if (reading.last_enc) {
    const api::EncMessage& end = *reading.last_enc;
    const double span = static_cast<double>(end.t_ms - window_start_->t_ms) / 1000.0;  // [s]
    if (span >= request_->measure_time) {
      WheelSpeeds mean;
      mean.left = static_cast<double>(end.left_ticks - window_start_->left_ticks) *
                  reading.radians_per_tick / span;
      mean.right = static_cast<double>(end.right_ticks - window_start_->right_ticks) *
                   reading.radians_per_tick / span;
      procedure_.record(mean);
      request_.reset();
      std::lock_guard lock(mutex_);
      progress_ = procedure_.progress();
      phase_ = procedure_.phase_name();
      measurements_ = procedure_.measurements();
    }
  }
  publish_throttled(now);
  schedule();
}

void CalibrationJob::finish(State state, const std::string& reason) {
  robot_->stop();
  timer_.cancel();
  const auto update = [this] {
    phase_ = procedure_.phase_name();
    measurements_ = procedure_.measurements();
  };
  if (state != State::kSaving) {
    end_job(state, reason, update);
    return;
  }
  {
    std::lock_guard lock(mutex_);
    update();
    state_ = state;
    reason_ = reason;
  }
  // Stored first, acknowledged after: done means it is on disk.
  const CalibrationResult result = procedure_.result();
  const std::int64_t created_ms = unix_ms();
  nlohmann::json meta = {{"measurements", procedure_.measurements()},
                         {"options", status_json()["options"]}};
  registry_.run_blocking([self = shared_self<CalibrationJob>(), result, created_ms,
                          meta = meta.dump()] {
    std::int64_t id = 0;
    std::string failure;
    try {
      if (self->registry_.hooks().save_calibration) {
        id = self->registry_.hooks().save_calibration(self->robot_->id(), result, created_ms, meta);
      }
    } catch (const std::exception& e) {
      failure = std::string("the calibration could not be stored: ") + e.what();
    }
    asio::post(self->strand_, [self, id, created_ms, failure] {
      if (!failure.empty()) {
        self->end_job(State::kFailed, failure);
        return;
      }
      self->on_saved(id, created_ms);
    });
  });
}

void CalibrationJob::on_saved(std::int64_t id, std::int64_t created_ms) {
  robot_->set_calibration(RobotCalibration{id, created_ms, procedure_.result()});
  end_job(State::kDone, "", [this, id] { calibration_id_ = id; });
}

}  // namespace ddrive::robot
