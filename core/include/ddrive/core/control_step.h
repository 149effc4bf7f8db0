// One control step of a controller driving a plant, the same for a simulated robot (the
// scorecard, ddrive-sim) and for a session's plant (a simulated or a real robot).
#pragma once

#include <concepts>
#include <optional>

#include "ddrive/core/config.h"
#include "ddrive/core/controller.h"
#include "ddrive/core/frame.h"
#include "ddrive/core/plant_reading.h"

namespace ddrive {

// A plant a control step can drive: it reports its measurements for the step and takes the
// step's frame (its command over config.dt). apply() must not throw: the step is noexcept.
template <class P>
concept ControlledPlant = requires(P& plant, const Frame& frame, const RunConfig& config) {
  { static_cast<const P&>(plant).reading() } -> std::same_as<PlantReading>;
  plant.apply(frame, config);
};

// The controller's part of step k for the plant's reading:
//   frame_k = controller.update(reading.pose, reading.true_pose), then
//   frame_k.measured_left / measured_right = reading.wheel_speeds.
// Returns frame_k, or nothing when the controller had stopped before the step or faulted in it
// (then nothing is to be applied). With `controller_time`, adds the update's own time to it
// [s] (steady clock). Never throws.
std::optional<Frame> control_update(Controller& controller, const PlantReading& reading,
                                    double* controller_time = nullptr) noexcept;

// Control step k: reads the plant, runs control_update() and applies the frame to the plant
// under `plant_config` (the controller's, or a session's that a paused run has patched).
// Returns the applied frame, or nothing (nothing applied) when the controller had stopped or
// faulted. Never throws.
template <ControlledPlant P>
std::optional<Frame> control_step(Controller& controller, P& plant, const RunConfig& plant_config,
                                  double* controller_time = nullptr) noexcept {
  if (controller.stop_reason() != StopReason::kNone) return std::nullopt;
  std::optional<Frame> frame =
      control_update(controller, static_cast<const P&>(plant).reading(), controller_time);
  if (frame) plant.apply(*frame, plant_config);
  return frame;
}

}  // namespace ddrive
