#include "ddrive/core/control_step.h"

#include <chrono>

namespace ddrive {

std::optional<Frame> control_update(Controller& controller, const PlantReading& reading,
                                    double* controller_time) noexcept {
  if (controller.stop_reason() != StopReason::kNone) return std::nullopt;
  using Clock = std::chrono::steady_clock;
  const Clock::time_point start = controller_time ? Clock::now() : Clock::time_point{};
  Frame frame = controller.update(reading.pose, reading.true_pose);
  if (controller_time) {
    *controller_time += std::chrono::duration<double>(Clock::now() - start).count();
  }
  if (controller.faulted()) return std::nullopt;
  frame.measured_left = reading.wheel_speeds.left;
  frame.measured_right = reading.wheel_speeds.right;
  return frame;
}

}  // namespace ddrive
