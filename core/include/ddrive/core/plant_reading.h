// What a plant, simulated or real, reports to the control step before the controller runs.
#pragma once

#include <optional>

#include "ddrive/core/types.h"

namespace ddrive {

// The plant's measurements for control step k.
struct PlantReading {
  Pose pose;  // the measured pose the controller sees
  // Where the robot truly is, when the plant knows it apart from the measured pose (a
  // realistic simulated plant); the frame's error and the metrics are then taken on it.
  std::optional<Pose> true_pose;
  WheelSpeeds wheel_speeds;  // [rad/s], measured with the pose (over step k - 1)
};

}  // namespace ddrive
