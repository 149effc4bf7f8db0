// The robot's twin: a simulated plant beside a real robot, fed the commands the robot is
// sent, and put back on the robot's measured pose every `window` seconds. Between two
// re-anchorings the twin predicts where the commands should have taken the robot; the gap
// (twin_error) grows when the robot does something its model does not (a wheel that slips
// or stalls, a robot lifted or blocked).
#pragma once

#include <optional>

#include "ddrive/core/config.h"
#include "ddrive/core/frame.h"
#include "ddrive/core/plant.h"

namespace ddrive {

// Per control step k (t = k dt), with n = max(1, round(window / dt)):
//
//   observe(p_k):  e_k = || (x, y)_k - (x, y)_twin,k ||   [m], the twin's pose p_twin,k being
//                  its prediction of step k from the commands of steps < k;
//                  when k mod n == 0 the twin is then put on p_k (its wheels' speeds, angles
//                  and the commands in flight kept);
//   apply(frame_k): the twin moves over dt with the step's command (cmd_left, cmd_right
//                  through its motor map, its lag and latency), as SimulatedPlant::apply.
//
// So with a twin whose plant is the robot's, fed that robot's poses, e_k = 0 at every step,
// and with n beyond the run the twin is a SimulatedPlant run alone on the same commands.
class Twin {
 public:
  // `config` is the twin's plant as a run config (plant_config()); `window` [s].
  // @throws ConfigError for a config validate() rejects, or a window outside
  //         (0, ConfigLimits::kMaxTwinWindow] (pointer /twin/window).
  Twin(const RunConfig& config, double window);

  // The twin's run config for a robot-bound session's `session` config: the integer
  // commands through the session's motor map (or `identified_motor`, the robot's identified
  // one, when the session's config has a plant), and the session's plant as the twin's, its
  // sensing made exact (no encoder ticks, no noise, the pose the twin's own): absent, the
  // nominal plant (the motor map, no lag).
  static RunConfig plant_config(const RunConfig& session,
                                const std::optional<MotorModel>& identified_motor);

  // Step k's measured pose: the twin's pose and e_k, then the re-anchoring when due.
  Frame::Twin observe(const Pose& measured) noexcept;
  // Step k's command.
  void apply(const Frame& frame) noexcept;

  // Over the steps observed so far: mean and largest e_k [m] (0 before any).
  double error_mean() const noexcept;
  double error_max() const noexcept { return error_max_; }
  long steps() const noexcept { return step_; }
  long window_steps() const noexcept { return window_steps_; }
  const Pose& pose() const noexcept { return plant_.true_pose(); }

 private:
  RunConfig config_;
  SimulatedPlant plant_;
  long window_steps_ = 1;
  long step_ = 0;
  double error_sum_ = 0.0;  // [m]
  double error_max_ = 0.0;  // [m]
};

}  // namespace ddrive
