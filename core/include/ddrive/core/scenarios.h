// The report's scenarios (its figures 2 to 5 and the constant point of its user guide), as
// configs. The scenario tests check each one behaves as the report says; the API serves them
// as presets.
#pragma once

#include <string_view>
#include <vector>

#include "ddrive/core/config.h"

namespace ddrive {

struct Scenario {
  std::string_view id;           // stable key, e.g. "figure8"
  std::string_view title;        // one line for a menu
  std::string_view description;  // what it shows and which figure
  RunConfig config;
};

// Fig. 2: x = sin t, y = 0.5 sin 2t from (0, 0, 0), ideal plant, Q = I, R = I, 20 s.
RunConfig figure_eight_scenario();
// Fig. 3: x = sin t, y = 0 under the motor constraints: backwards instead of turning round.
RunConfig forward_backward_scenario(bool constraints = true);
// Fig. 4: waypoints every 0.3 m along y = 0.5 sin x up to x = 6 m at 0.3 m/s, turning cost 10,
// under the motor constraints.
RunConfig sine_path_scenario();
// Fig. 5: eight waypoints around the unit circle at 0.8 m/s, Q = I, R = I, no constraints.
RunConfig fast_circle_scenario();
// §5.1: both curves "1" with amplitudes (5, -2): a constant point at 0.3 m/s.
RunConfig constant_point_scenario();

// §4.1's example of GetInput: from (0, 0) facing +x, a point behind at (-1, 0) is reached
// driving backwards, not by turning round.
RunConfig reverse_point_scenario();

// All of them but the last, in the order above.
const std::vector<Scenario>& report_scenarios();

// The lab robot as it really is: 60 ms motor lag, one step (50 ms) of latency, 1440-tick
// encoders and a 5 % gain error on the right motor, its pose from odometry.
PlantConfig lab_robot_plant();
// Fig. 4's sinusoidal path on the lab robot as it really is: the report's motor map and
// constraints with lab_robot_plant().
RunConfig lab_robot_scenario();

// What the dashboard offers: the report's scenarios, then the lab robot.
const std::vector<Scenario>& preset_scenarios();

}  // namespace ddrive
