// What a job that drives a robot on its own shares (a calibration, an identification): the
// robot claimed for the job's driver, a timer on a strand ticking every kPeriod, the robot's
// link epoch (a reconnect mid-job fails it), the abort that stops the robot now and ends the
// job at its next tick, and the status every job reports under one lock: "robot", "state",
// "progress", "started", "finished" and "reason". The job releases the robot when it ends,
// and publishes its status as a fleet event at most every kPublishEvery while it runs.
#pragma once

#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "ddrive/robot/robot.h"

namespace ddrive::robot {

class RobotRegistry;

class RobotJob : public std::enable_shared_from_this<RobotJob> {
 public:
  // kFitting and kSaving come after the driving, before kDone; a job without a fit skips
  // kFitting.
  enum class State { kRunning, kFitting, kSaving, kDone, kFailed };
  static constexpr std::chrono::milliseconds kPeriod{50};
  static constexpr std::chrono::milliseconds kPublishEvery{500};

  virtual ~RobotJob() = default;
  RobotJob(const RobotJob&) = delete;
  RobotJob& operator=(const RobotJob&) = delete;

  void start();
  // Ends the job while it drives (thread-safe): the robot gets 0 0 now, the job fails with
  // `reason` at its next tick.
  void abort(const std::string& reason);

  State state() const;
  bool finished() const;
  virtual nlohmann::json status_json() const = 0;

 protected:
  // The robot must already be claimed for `driver`; `event` names the fleet event.
  RobotJob(RobotRegistry& registry, std::shared_ptr<Robot> robot, const char* driver,
           const char* event);

  // On the strand once start() ran, after epoch_ is taken: the first tick's timing.
  virtual void begin() = 0;
  virtual void on_tick(boost::system::error_code ec) = 0;
  // Ends the driving with `state` (kFailed with `reason`, or the state the result goes on in).
  virtual void finish(State state, const std::string& reason) = 0;
  // What the fleet event carries: the status, by default.
  virtual nlohmann::json event_json() const { return status_json(); }

  // The next tick, kPeriod after the last one was due.
  void schedule();
  // The tick's start: false when it is to end here, because the job is over, its timer was
  // cancelled, or it was aborted (then finish(kFailed, the abort's reason) has run).
  bool tick_continues(boost::system::error_code ec);
  // The shared fields of status_json(); the caller holds mutex_.
  nlohmann::json common_json() const;
  void publish();
  // publish(), unless the last one was less than kPublishEvery before `now`.
  void publish_throttled(Clock::time_point now);
  // The job's end: `update` and the state, reason and finish time under the lock (kDone
  // brings progress to 1), then the robot released and the status published.
  template <class Update>
  void end_job(State state, const std::string& reason, Update&& update) {
    {
      std::lock_guard lock(mutex_);
      update();
      state_ = state;
      reason_ = reason;
      if (state == State::kDone) progress_ = 1.0;
      finished_ms_ = unix_ms();
    }
    robot_->release(driver_);
    publish();
  }
  void end_job(State state, const std::string& reason) {
    end_job(state, reason, [] {});
  }
  // shared_from_this() as the job's own type, for the handlers the job hands out.
  template <class Job>
  std::shared_ptr<Job> shared_self() {
    return std::static_pointer_cast<Job>(shared_from_this());
  }

  RobotRegistry& registry_;
  std::shared_ptr<Robot> robot_;
  const char* driver_;
  const char* event_;
  boost::asio::strand<boost::asio::io_context::executor_type> strand_;
  boost::asio::steady_timer timer_;
  std::uint64_t epoch_ = 0;  // the robot's link when the job started

  mutable std::mutex mutex_;  // guards what status_json() reads and the abort request
  State state_ = State::kRunning;
  double progress_ = 0.0;
  std::string reason_;
  std::int64_t started_ms_ = 0;
  std::int64_t finished_ms_ = 0;
  bool abort_requested_ = false;
  std::string abort_reason_;

 private:
  Clock::time_point last_publish_{};
};

std::string_view job_state_name(RobotJob::State state);

}  // namespace ddrive::robot
