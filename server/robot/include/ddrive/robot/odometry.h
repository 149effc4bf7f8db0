// Dead reckoning from cumulative wheel encoder counts (ENC lines), or the pose from external
// localization (POSE lines) when the robot sends it.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "ddrive/api/robot_protocol.h"
#include "ddrive/core/types.h"

namespace ddrive::robot {

class Odometry {
 public:
  Odometry(std::int64_t ticks_per_rev, const RobotGeometry& geometry);

  // Integrates one ENC sample. A sample older than the last one is dropped (returns false).
  bool update(const api::EncMessage& enc);
  // An absolute pose from external localization: it replaces the dead-reckoned one.
  void update(const api::PoseMessage& pose);
  // Places the robot: the pose from here on is integrated from `pose`.
  void set_pose(const Pose& pose);

  Pose pose() const { return pose_; }
  // The mean wheel speeds [rad/s] over the last kSpeedWindow of samples.
  WheelSpeeds speeds() const { return speeds_; }
  bool has_sample() const { return last_.has_value(); }
  std::optional<api::EncMessage> last_sample() const { return last_; }
  double radians_per_tick() const { return radians_per_tick_; }
  const RobotGeometry& geometry() const { return geometry_; }

  std::uint64_t jumps() const { return jumps_; }  // samples dropped as impossible jumps

  static constexpr std::int64_t kSpeedWindow = 100;  // [ms]
  static constexpr double kMaxWheelSpeed = 200.0;    // [rad/s], about 1900 rpm

 private:
  double radians_per_tick_;  // [rad]
  RobotGeometry geometry_;
  Pose pose_;
  WheelSpeeds speeds_;
  std::optional<api::EncMessage> last_;
  // Recent samples for the speed estimate, oldest first once full.
  std::array<api::EncMessage, 16> history_{};
  std::size_t history_size_ = 0;
  std::size_t history_head_ = 0;
  std::uint64_t jumps_ = 0;
};

}  // namespace ddrive::robot
