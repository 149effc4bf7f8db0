// The plant of a session bound to a real robot: the step's wheel speeds go out as integer
// commands through the robot's calibrated motor map, the pose comes back from odometry on
// its encoders (or from its POSE lines). It holds the robot for its whole life: one session
// drives a robot at a time.
#pragma once

#include <atomic>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "ddrive/robot/robot.h"
#include "ddrive/server/plant.h"

namespace ddrive::robot {

class RobotPlant final : public server::Plant {
 public:
  // `robot` must already be claimed for `driver`; the plant releases it when destroyed.
  RobotPlant(std::shared_ptr<Robot> robot, std::string driver);
  ~RobotPlant() override;
  RobotPlant(const RobotPlant&) = delete;
  RobotPlant& operator=(const RobotPlant&) = delete;

  std::string_view kind() const override { return "robot"; }
  std::optional<std::string> robot_id() const override { return robot_->id(); }
  bool real_time() const override { return true; }
  void reset(const RunConfig& config) override;
  Pose pose() const override;
  WheelSpeeds wheel_speeds() const override;
  void apply(const Frame& frame, const RunConfig& config) override;
  void halt() override;
  std::optional<std::string> fault() const override;
  std::optional<api::LinkFigures> link() const override { return robot_->link_figures(); }

  // The motor map the robot's commands go through: its calibration, else the report's.
  const MotorModel& motor() const { return motor_; }
  // {"constraints": {"enabled": true, "motor": {...}}}: what a bound session's config takes,
  // so that its frames show the commands the robot gets.
  static nlohmann::json motor_patch(const MotorModel& motor);
  std::optional<nlohmann::json> config_patch() const override { return motor_patch(motor_); }
  std::optional<MotorModel> identified_motor() const override;

 private:
  // Whether the step at `now` comes over kStallSteps periods after the last one.
  bool stalled(Clock::time_point now) const;

  std::shared_ptr<Robot> robot_;
  std::string driver_;
  MotorModel motor_;
  std::uint64_t epoch_ = 0;
  static constexpr double kEncoderStaleAfter = 0.35;  // [s], at dt = 0.05
  double stale_after_ = kEncoderStaleAfter;  // [s] without encoder data while running is a fault
  bool running_ = false;                     // between the first apply() and halt()
  // Silence is the robot's fault only while this server was there to hear it: after a step
  // that came over kStallSteps periods late (the process or the machine was not running it,
  // nor the links' reads, nor perhaps the robot), the encoders get kStallGraceSteps periods
  // of steps on time to be heard again before their age counts.
  static constexpr double kStallSteps = 2.0;
  static constexpr double kStallGraceSteps = 3.0;
  // The bridge's heartbeat this much older than now is not late yet (two of its periods).
  static constexpr Clock::duration kHeardSlack = std::chrono::milliseconds(40);
  double dt_ = 0.05;                     // [s], the run's period
  Clock::time_point last_step_{};        // the last apply()
  Clock::time_point observing_since_{};  // the first step after the last stall
  std::optional<std::string> fault_;
  // Whether this spell of bytes waiting past the timeout (the bridge behind) has been logged.
  mutable std::atomic<bool> behind_logged_{false};
};

}  // namespace ddrive::robot
