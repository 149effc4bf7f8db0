// What a session drives: a simulated robot now, a real one through the robot bridge.
//
// Each control step the session reads pose() (the measured pose for step k), runs the
// controller, and hands the step's frame to apply(): a simulated plant integrates the model,
// a robot-bound plant sends frame.cmd_left / frame.cmd_right and later reports the pose from
// odometry. All calls come from the session's strand, one at a time; a plant that does I/O
// must not block in them (queue the command, return).
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "ddrive/api/registry.h"
#include "ddrive/core/config.h"
#include "ddrive/core/simulation.h"

namespace ddrive::server {

class Plant {
 public:
  virtual ~Plant() = default;

  // "ideal", "constrained" or "robot".
  virtual std::string_view kind() const = 0;
  // The robot's id for a robot-bound plant, else nothing.
  virtual std::optional<std::string> robot_id() const { return std::nullopt; }

  // Back to the start of a run: the session calls it on creation and on reset.
  virtual void reset(const RunConfig& config) = 0;
  // The measured pose for the next control step.
  virtual Pose pose() const = 0;
  // The wheel speeds [rad/s] measured with that pose (over the last step).
  virtual WheelSpeeds wheel_speeds() const = 0;
  // Applies the step's command over `dt` [s] (the frame's v/omega and cmd_left/cmd_right).
  virtual void apply(const Frame& frame, const RunConfig& config) = 0;
  // Called when the run ends for any reason and when it pauses: a robot plant sends zero
  // commands.
  virtual void halt() {}
  // A fault that must end the run (e.g. the robot link dropped), else nothing.
  virtual std::optional<std::string> fault() const { return std::nullopt; }
  // The robot link's figures for a robot-bound plant (the fleet summary shows them), else
  // nothing.
  virtual std::optional<api::LinkFigures> link() const { return std::nullopt; }
  // A JSON merge patch the plant imposes on the session's config when bound, e.g. a robot's
  // calibrated motor map, so that the frames show the commands the robot gets.
  virtual std::optional<nlohmann::json> config_patch() const { return std::nullopt; }
};

// The ideal unicycle, or the constrained plant when config.constraints.enabled (integer
// commands through the motor map, stall in the deadband, cap at +-255): what
// ddrive::Simulation::step does.
class SimulatedPlant final : public Plant {
 public:
  explicit SimulatedPlant(const RunConfig& config) { reset(config); }

  std::string_view kind() const override { return constrained_ ? "constrained" : "ideal"; }
  void reset(const RunConfig& config) override;
  Pose pose() const override { return pose_; }
  WheelSpeeds wheel_speeds() const override { return wheels_; }
  void apply(const Frame& frame, const RunConfig& config) override;

 private:
  Pose pose_;
  WheelSpeeds wheels_;  // [rad/s], applied over the last step
  bool constrained_ = false;
};

}  // namespace ddrive::server
