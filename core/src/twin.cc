#include "ddrive/core/twin.h"

#include <algorithm>
#include <cmath>

namespace ddrive {
namespace {

const RunConfig& checked(const RunConfig& config, double window) {
  RunConfig with_window = config;
  with_window.twin = TwinConfig{window};
  validate(with_window);  // the window's range at /twin/window
  return config;
}

}  // namespace

Twin::Twin(const RunConfig& config, double window)
    : config_(checked(config, window)), plant_(config_) {
  window_steps_ = std::max(1L, std::lround(window / config_.dt));
}

RunConfig Twin::plant_config(const RunConfig& session,
                             const std::optional<MotorModel>& identified_motor) {
  RunConfig config = session;
  config.twin.reset();
  // A robot runs integer commands through a motor map whatever the session's flag says.
  config.constraints.enabled = true;
  if (config.plant) {
    if (identified_motor) config.constraints.motor = *identified_motor;
    PlantConfig& plant = *config.plant;
    // The twin predicts the robot's pose itself: nothing to quantize or to draw.
    plant.encoder_ticks = 0;
    plant.wheel_speed_noise = 0.0;
    plant.pose_source = PoseSource::kExternal;
    plant.pose_noise = {0.0, 0.0};
  }
  return config;
}

Frame::Twin Twin::observe(const Pose& measured) noexcept {
  Frame::Twin out;
  out.pose = plant_.true_pose();
  out.error = std::hypot(measured.x - out.pose.x, measured.y - out.pose.y);
  // A non-finite measured pose would poison the statistics; the session faults on it anyway.
  if (std::isfinite(out.error)) {
    error_sum_ += out.error;
    error_max_ = std::max(error_max_, out.error);
  }
  const bool finite =
      std::isfinite(measured.x) && std::isfinite(measured.y) && std::isfinite(measured.theta);
  if (step_ % window_steps_ == 0 && finite) plant_.set_pose(measured);
  ++step_;
  return out;
}

void Twin::apply(const Frame& frame) noexcept { plant_.apply(frame, config_); }

double Twin::error_mean() const noexcept {
  return step_ > 0 ? error_sum_ / static_cast<double>(step_) : 0.0;
}

}  // namespace ddrive
