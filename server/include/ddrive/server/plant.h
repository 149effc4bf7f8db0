// What a session drives: a simulated robot (ModelPlant, around core's SimulatedPlant), or a real
// one through the robot bridge (server/robot's RobotPlant). The one server header the robot side
// builds on.
//
// Each control step the session reads pose() (the measured pose for step k) and true_pose(),
// runs the controller, and hands the step's frame to apply(): a simulated plant integrates
// its model, a robot-bound plant sends frame.cmd_left / frame.cmd_right and later reports the
// pose from odometry. reset(), pose(), true_pose(), wheel_speeds(), apply() and fault() come
// from the session's run loop or its REST calls, under the session's lock, one at a time;
// halt() may come from a REST thread or the software stop, and must be safe from any thread.
// A plant that does I/O must not block (queue the command, return).
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "ddrive/api/registry.h"
#include "ddrive/core/config.h"
#include "ddrive/core/frame.h"

namespace ddrive::server {

class Plant {
 public:
  virtual ~Plant() = default;

  // "ideal", "constrained", "realistic" or "robot", as sessions report it.
  virtual std::string_view kind() const = 0;
  // The robot's id for a robot-bound plant, else nothing.
  virtual std::optional<std::string> robot_id() const { return std::nullopt; }
  // Whether the plant runs in real time (a robot): a session then refuses any other rate.
  virtual bool real_time() const { return false; }

  // Back to the start of a run: the session calls it on creation and on reset.
  virtual void reset(const RunConfig& config) = 0;
  // The measured pose for the next control step.
  virtual Pose pose() const = 0;
  // Where the robot truly is, when the plant knows it apart from the measured pose (a
  // realistic simulated plant), else nothing.
  virtual std::optional<Pose> true_pose() const { return std::nullopt; }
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
  // The robot's identified motor map, which its twin takes when the session's config has a
  // plant (a robot-bound plant with an identification), else nothing.
  virtual std::optional<MotorModel> identified_motor() const { return std::nullopt; }
};

}  // namespace ddrive::server
