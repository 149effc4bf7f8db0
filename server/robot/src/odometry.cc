#include "ddrive/robot/odometry.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "ddrive/core/model.h"

namespace ddrive::robot {

Odometry::Odometry(std::int64_t ticks_per_rev, const RobotGeometry& geometry)
    : radians_per_tick_(2.0 * std::numbers::pi / static_cast<double>(ticks_per_rev)),
      geometry_(geometry) {}

bool Odometry::update(const api::EncMessage& enc) {
  if (last_ && enc.t_ms < last_->t_ms) return false;
  // Differences of int64 counters; a double holds any realistic step exactly.
  const double d_left =
      last_ ? static_cast<double>(enc.left_ticks - last_->left_ticks) * radians_per_tick_ : 0.0;
  const double d_right =
      last_ ? static_cast<double>(enc.right_ticks - last_->right_ticks) * radians_per_tick_ : 0.0;
  const double span = last_ ? static_cast<double>(enc.t_ms - last_->t_ms) / 1000.0 : 0.0;  // [s]
  // A jump no wheel can make (the firmware restarted its counters, a corrupted line): start
  // again from this sample instead of teleporting the robot.
  const double limit = kMaxWheelSpeed * std::max(span, 0.001);
  if (last_ && (std::abs(d_left) > limit || std::abs(d_right) > limit)) {
    ++jumps_;
    history_size_ = 0;
    last_ = enc;
    return true;
  }
  if (last_) {
    const Pose next = integrate_odometry(pose_, d_left, d_right, geometry_);
    if (std::isfinite(next.x) && std::isfinite(next.y) && std::isfinite(next.theta)) pose_ = next;
  }
  last_ = enc;

  history_[history_head_] = enc;
  history_head_ = (history_head_ + 1) % history_.size();
  if (history_size_ < history_.size()) ++history_size_;
  // The oldest sample at least kSpeedWindow before this one, else the oldest there is.
  const std::size_t n = history_.size();
  const std::size_t oldest = (history_head_ + n - history_size_) % n;
  std::size_t pick = oldest;
  for (std::size_t k = 0; k < history_size_; ++k) {
    const std::size_t i = (oldest + k) % n;
    if (enc.t_ms - history_[i].t_ms >= kSpeedWindow) pick = i;
  }
  const auto& base = history_[pick];
  const double dt = static_cast<double>(enc.t_ms - base.t_ms) / 1000.0;
  if (dt > 0.0) {
    speeds_.left = static_cast<double>(enc.left_ticks - base.left_ticks) * radians_per_tick_ / dt;
    speeds_.right =
        static_cast<double>(enc.right_ticks - base.right_ticks) * radians_per_tick_ / dt;
  }
  return true;
}

void Odometry::update(const api::PoseMessage& pose) { pose_ = Pose{pose.x, pose.y, pose.theta}; }

void Odometry::set_pose(const Pose& pose) { pose_ = pose; }

}  // namespace ddrive::robot
