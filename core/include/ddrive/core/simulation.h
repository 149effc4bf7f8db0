// A tracker driving a simulated robot, one frame per control step.
#pragma once

#include <optional>
#include <vector>

#include "ddrive/core/config.h"
#include "ddrive/core/controller.h"
#include "ddrive/core/plant.h"

namespace ddrive {

// A controller driving a simulated robot (SimulatedPlant: ideal, constrained or realistic).
class Simulation {
 public:
  // @throws ConfigError for a config validate() rejects.
  explicit Simulation(const RunConfig& config);

  // Runs one control step and returns its frame, or nothing once the run has stopped
  // (duration over, point or last waypoint reached, numerical fault). Never throws and
  // never returns a frame with a non-finite value.
  std::optional<Frame> step() noexcept;

  bool stopped() const { return controller_.stop_reason() != StopReason::kNone; }
  StopReason stop_reason() const { return controller_.stop_reason(); }
  const Pose& pose() const { return plant_.true_pose(); }
  RunMetrics metrics() const { return controller_.metrics(); }
  const Controller& controller() const { return controller_; }
  const SimulatedPlant& plant() const { return plant_; }

 private:
  Controller controller_;
  SimulatedPlant plant_;
};

// One step of a controller against a simulated plant: the controller reads the plant's
// measured pose, the frame records what the wheels measured, and the plant takes the
// command. Returns the frame, or nothing when the controller had stopped or faulted. With
// `controller_time`, adds the controller's own time for the step to it [s] (steady clock).
std::optional<Frame> step_simulation(Controller& controller, SimulatedPlant& plant,
                                     double* controller_time = nullptr) noexcept;

// Runs a whole simulation and returns every frame.
std::vector<Frame> run_to_end(Simulation& simulation);

}  // namespace ddrive
