#include "ddrive/robot/robot_job.h"

#include <boost/asio/post.hpp>

#include "ddrive/robot/robot_registry.h"

namespace ddrive::robot {
namespace asio = boost::asio;

std::string_view job_state_name(RobotJob::State state) {
  switch (state) {
    case RobotJob::State::kRunning:
      return "running";
    case RobotJob::State::kFitting:
      return "fitting";
    case RobotJob::State::kSaving:
      return "saving";
    case RobotJob::State::kDone:
      return "done";
    case RobotJob::State::kFailed:
      return "failed";
  }
  return "unknown";
}

RobotJob::RobotJob(RobotRegistry& registry, std::shared_ptr<Robot> robot, const char* driver,
                   const char* event)
    : registry_(registry),
      robot_(std::move(robot)),
      driver_(driver),
      event_(event),
      strand_(asio::make_strand(registry.io_context())),
      timer_(strand_),
      started_ms_(unix_ms()) {}

void RobotJob::start() {
  asio::post(strand_, [self = shared_from_this()] {
    self->epoch_ = self->robot_->reading().epoch;
    self->begin();
  });
}

void RobotJob::abort(const std::string& reason) {
  {
    std::lock_guard lock(mutex_);
    if (state_ != State::kRunning) return;
    abort_requested_ = true;
    abort_reason_ = reason;
    robot_->stop();  // now, not at the next tick; under the lock, after any tick's command
  }
  asio::post(strand_, [self = shared_from_this()] {
    self->timer_.cancel();
    self->on_tick({});
  });
}

RobotJob::State RobotJob::state() const {
  std::lock_guard lock(mutex_);
  return state_;
}

bool RobotJob::finished() const {
  const State s = state();
  return s == State::kDone || s == State::kFailed;
}

void RobotJob::schedule() {
  timer_.expires_at(timer_.expiry() + kPeriod);
  timer_.async_wait(
      [self = shared_from_this()](boost::system::error_code ec) { self->on_tick(ec); });
}

bool RobotJob::tick_continues(boost::system::error_code ec) {
  bool abort_now = false;
  std::string abort_reason;
  {
    std::lock_guard lock(mutex_);
    if (state_ != State::kRunning) return false;
    abort_now = abort_requested_;
    abort_reason = abort_reason_;
  }
  if (abort_now) {
    finish(State::kFailed, abort_reason);
    return false;
  }
  return ec != asio::error::operation_aborted;
}

nlohmann::json RobotJob::common_json() const {
  using nlohmann::json;
  json out = {{"robot", robot_->id()},
              {"state", job_state_name(state_)},
              {"progress", progress_},
              {"started", started_ms_}};
  out["finished"] = finished_ms_ ? json(finished_ms_) : json(nullptr);
  out["reason"] = reason_.empty() ? json(nullptr) : json(reason_);
  return out;
}

void RobotJob::publish() { registry_.emit(event_, robot_->id(), {{"job", event_json()}}); }

void RobotJob::publish_throttled(Clock::time_point now) {
  if (now - last_publish_ < kPublishEvery) return;
  last_publish_ = now;
  publish();
}

}  // namespace ddrive::robot
