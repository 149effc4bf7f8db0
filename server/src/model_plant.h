// A session's simulated plant: core's model of the robot behind the server's Plant interface.
#pragma once

#include <optional>
#include <string_view>

#include "ddrive/core/plant.h"
#include "ddrive/server/plant.h"

namespace ddrive::server {

// The simulated robot of core (ideal, constrained or realistic, as the config says) as a
// session's plant.
class ModelPlant final : public Plant {
 public:
  explicit ModelPlant(const RunConfig& config) : model_(config) {}

  std::string_view kind() const override { return model_.kind(); }
  void reset(const RunConfig& config) override { model_.reset(config); }
  Pose pose() const override { return model_.measured_pose(); }
  std::optional<Pose> true_pose() const override {
    if (!model_.realistic()) return std::nullopt;
    return model_.true_pose();
  }
  WheelSpeeds wheel_speeds() const override { return model_.measured_wheel_speeds(); }
  void apply(const Frame& frame, const RunConfig& config) override { model_.apply(frame, config); }

 private:
  ddrive::SimulatedPlant model_;
};

}  // namespace ddrive::server
