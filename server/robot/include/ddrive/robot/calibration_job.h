// Runs the foundation's CalibrationProcedure on a robot through its link: holds each requested
// command (re-sent every 50 ms so the robot's watchdog stays fed), measures the mean wheel
// speeds from ENC samples on the robot's own clock, and stores the result before reporting it
// done. A disconnect, a software stop or an abort ends it with a reason and leaves the
// previous calibration in place.
#pragma once

#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <chrono>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "ddrive/core/calibration.h"
#include "ddrive/robot/robot.h"

namespace ddrive::robot {

class RobotRegistry;

class CalibrationJob : public std::enable_shared_from_this<CalibrationJob> {
 public:
  enum class State { kRunning, kSaving, kDone, kFailed };
  static constexpr const char* kDriver = "calibration";
  static constexpr std::chrono::milliseconds kPeriod{50};

  // The robot must already be claimed for kDriver.
  CalibrationJob(RobotRegistry& registry, std::shared_ptr<Robot> robot, CalibrationOptions options);

  void start();
  // Ends the job (thread-safe); the robot gets 0 0.
  void abort(const std::string& reason);

  State state() const;
  bool finished() const;
  // {"robot","state","progress","phase","measurements","started","finished","reason",
  //  "calibration_id"}
  nlohmann::json status_json() const;

 private:
  void do_tick();
  void on_tick(boost::system::error_code ec);
  void finish(State state, const std::string& reason);
  void on_saved(std::int64_t id, std::int64_t created_ms);
  void publish();

  RobotRegistry& registry_;
  std::shared_ptr<Robot> robot_;
  CalibrationOptions options_;
  CalibrationProcedure procedure_;
  boost::asio::strand<boost::asio::io_context::executor_type> strand_;
  boost::asio::steady_timer timer_;
  std::uint64_t epoch_ = 0;

  // The measurement in progress.
  std::optional<CalibrationRequest> request_;
  Clock::time_point request_start_{};
  std::optional<api::EncMessage> window_start_;

  mutable std::mutex mutex_;  // guards what status_json() reads
  State state_ = State::kRunning;
  double progress_ = 0.0;
  std::string phase_;
  int measurements_ = 0;
  std::string reason_;
  std::int64_t started_ms_ = 0;
  std::int64_t finished_ms_ = 0;
  std::int64_t calibration_id_ = 0;
  bool abort_requested_ = false;
  std::string abort_reason_;
  Clock::time_point last_publish_{};
};

std::string_view job_state_name(CalibrationJob::State state);

}  // namespace ddrive::robot
