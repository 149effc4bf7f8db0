#include "ddrive/robot/calibration_job.h"

#include <boost/asio/post.hpp>

#include "ddrive/api/calibration_json.h"
#include "ddrive/robot/robot_registry.h"

namespace ddrive::robot {
namespace asio = boost::asio;

std::string_view job_state_name(CalibrationJob::State state) {
  switch (state) {
    case CalibrationJob::State::kRunning:
      return "running";
    case CalibrationJob::State::kSaving:
      return "saving";
    case CalibrationJob::State::kDone:
      return "done";
    case CalibrationJob::State::kFailed:
      return "failed";
  }
  return "unknown";
}

CalibrationJob::CalibrationJob(RobotRegistry& registry, std::shared_ptr<Robot> robot,
                               CalibrationOptions options)
    : registry_(registry),
      robot_(std::move(robot)),
      options_(options),
      procedure_(options),
      strand_(asio::make_strand(registry.io_context())),
      timer_(strand_) {
  started_ms_ = unix_ms();
  phase_ = procedure_.phase_name();
}

void CalibrationJob::start() {
  asio::post(strand_, [self = shared_from_this()] {
    self->epoch_ = self->robot_->reading().epoch;
    self->timer_.expires_after(std::chrono::milliseconds(0));
    self->do_tick();
  });
}

void CalibrationJob::abort(const std::string& reason) {
  {
    std::lock_guard lock(mutex_);
    if (state_ != State::kRunning) return;
    abort_requested_ = true;
    abort_reason_ = reason;
  }
  robot_->stop();  // now, not at the next tick
  asio::post(strand_, [self = shared_from_this()] {
    self->timer_.cancel();
    self->on_tick({});
  });
}

CalibrationJob::State CalibrationJob::state() const {
  std::lock_guard lock(mutex_);
  return state_;
}

bool CalibrationJob::finished() const {
  const State s = state();
  return s == State::kDone || s == State::kFailed;
}

nlohmann::json CalibrationJob::status_json() const {
  std::lock_guard lock(mutex_);
  nlohmann::json out = {{"robot", robot_->id()},         {"state", job_state_name(state_)},
                        {"progress", progress_},         {"phase", phase_},
                        {"measurements", measurements_}, {"started", started_ms_}};
  out["finished"] = finished_ms_ ? nlohmann::json(finished_ms_) : nlohmann::json(nullptr);
  out["reason"] = reason_.empty() ? nlohmann::json(nullptr) : nlohmann::json(reason_);
  out["calibration_id"] =
      calibration_id_ ? nlohmann::json(calibration_id_) : nlohmann::json(nullptr);
  out["options"] = {{"settle_time", options_.settle_time},
                    {"measure_time", options_.measure_time},
                    {"fit_points", options_.fit_points},
                    {"stall_speed", options_.stall_speed},
                    {"min_omega_255", options_.min_omega_255}};
  return out;
}

void CalibrationJob::do_tick() {
  timer_.expires_at(timer_.expiry() + kPeriod);
  timer_.async_wait(
      [self = shared_from_this()](boost::system::error_code ec) { self->on_tick(ec); });
}

void CalibrationJob::on_tick(boost::system::error_code ec) {
  if (ec == asio::error::operation_aborted) {
    bool requested = false;
    {
      std::lock_guard lock(mutex_);
      requested = abort_requested_;
    }
    if (!requested) return;
  }
  bool abort_now = false;
  std::string abort_reason;
  {
    std::lock_guard lock(mutex_);
    if (state_ != State::kRunning) return;
    abort_now = abort_requested_;
    abort_reason = abort_reason_;
  }
  if (abort_now) {
    finish(State::kFailed, abort_reason);
    return;
  }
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
  if (now - last_publish_ >= std::chrono::milliseconds(500)) {
    last_publish_ = now;
    publish();
  }
  do_tick();
}

void CalibrationJob::publish() {
  nlohmann::json status = status_json();
  registry_.emit("calibration", robot_->id(), {{"job", std::move(status)}});
}

void CalibrationJob::finish(State state, const std::string& reason) {
  robot_->stop();
  timer_.cancel();
  {
    std::lock_guard lock(mutex_);
    state_ = state;
    reason_ = reason;
    phase_ = procedure_.phase_name();
    measurements_ = procedure_.measurements();
    if (state != State::kSaving) finished_ms_ = unix_ms();
  }
  if (state != State::kSaving) {
    robot_->release(kDriver);
    publish();
    return;
  }
  // Stored first, acknowledged after: done means it is on disk.
  const CalibrationResult result = procedure_.result();
  const std::int64_t created_ms = unix_ms();
  nlohmann::json meta = {{"measurements", procedure_.measurements()},
                         {"options", status_json()["options"]}};
  registry_.run_blocking([self = shared_from_this(), result, created_ms, meta = meta.dump()] {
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
        {
          std::lock_guard lock(self->mutex_);
          self->state_ = State::kFailed;
          self->reason_ = failure;
          self->finished_ms_ = unix_ms();
        }
        self->robot_->release(kDriver);
        self->publish();
        return;
      }
      self->on_saved(id, created_ms);
    });
  });
}

void CalibrationJob::on_saved(std::int64_t id, std::int64_t created_ms) {
  robot_->set_calibration(RobotCalibration{id, created_ms, procedure_.result()});
  {
    std::lock_guard lock(mutex_);
    state_ = State::kDone;
    progress_ = 1.0;
    calibration_id_ = id;
    finished_ms_ = unix_ms();
  }
  robot_->release(kDriver);
  publish();
}

}  // namespace ddrive::robot
