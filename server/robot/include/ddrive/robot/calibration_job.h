// Runs the foundation's CalibrationProcedure on a robot through its link: holds each requested
// command (re-sent every 50 ms so the robot's watchdog stays fed), measures the mean wheel
// speeds from ENC samples on the robot's own clock, and stores the result before reporting it
// done. A disconnect, a software stop or an abort ends it with a reason and leaves the
// previous calibration in place.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "ddrive/core/calibration.h"
#include "ddrive/robot/robot.h"
#include "ddrive/robot/robot_job.h"

namespace ddrive::robot {

// Its states: running, saving, then done or failed (never fitting).
class CalibrationJob final : public RobotJob {
 public:
  static constexpr const char* kDriver = "calibration";

  // The robot must already be claimed for kDriver.
  CalibrationJob(RobotRegistry& registry, std::shared_ptr<Robot> robot, CalibrationOptions options);

  // {"robot","state","progress","phase","measurements","started","finished","reason",
  //  "calibration_id","options"}
  nlohmann::json status_json() const override;

 private:
  void begin() override;
  void on_tick(boost::system::error_code ec) override;
  void finish(State state, const std::string& reason) override;
  void on_saved(std::int64_t id, std::int64_t created_ms);

  CalibrationOptions options_;
  CalibrationProcedure procedure_;

  // The measurement in progress.
  std::optional<CalibrationRequest> request_;
  Clock::time_point request_start_{};
  std::optional<api::EncMessage> window_start_;

  // Under mutex_, with the shared status.
  std::string phase_;
  int measurements_ = 0;
  std::int64_t calibration_id_ = 0;
};

}  // namespace ddrive::robot
