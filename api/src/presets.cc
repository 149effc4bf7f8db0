// The report's scenarios (its figures 2 to 5 and the constant point of its user guide).
#include <cmath>

#include "ddrive/api/handlers.h"
#include "ddrive/core/angle.h"

namespace ddrive::api {

const std::vector<Preset>& presets() {
  static const std::vector<Preset> list = [] {
    std::vector<Preset> out;

    RunConfig figure8;
    figure8.trajectory.x = CurveSpec{Curve::kSin, 1.0, 1.0};
    figure8.trajectory.y = CurveSpec{Curve::kSin, 0.5, 2.0};
    out.push_back({"figure8", "Figure-8 trajectory",
                   "x = sin t, y = 0.5 sin 2t from (0, 0, 0), ideal plant (report Fig. 2).",
                   figure8});

    RunConfig back_and_forth;
    back_and_forth.trajectory.x = CurveSpec{Curve::kSin, 1.0, 1.0};
    back_and_forth.trajectory.y = CurveSpec{Curve::kConstant, 0.0, 1.0};
    back_and_forth.constraints.enabled = true;
    out.push_back({"forward_backward", "Forward and backward, constrained",
                   "x = sin t, y = 0 under the motor constraints: drives backwards instead of "
                   "turning round, and saturates (report Fig. 3).",
                   back_and_forth});

    RunConfig sine_path;
    sine_path.mode = Mode::kPath;
    sine_path.duration = 60.0;
    sine_path.path.speed = 0.3;
    sine_path.path.waypoints.clear();
    for (int i = 1; i <= 12; ++i) {
      const double x = 0.5 * i;
      sine_path.path.waypoints.push_back({x, 0.5 * std::sin(x)});
    }
    sine_path.r << 1.0, 0.0, 0.0, 10.0;  // turning cost 10, as the report tunes it
    sine_path.constraints.enabled = true;
    out.push_back({"sine_path", "Sinusoidal waypoint path, constrained",
                   "Waypoints along y = 0.5 sin x at 0.3 m/s under the motor constraints, "
                   "each reached within 5 cm (report Fig. 4).",
                   sine_path});

    RunConfig circle;
    circle.mode = Mode::kPath;
    circle.duration = 30.0;
    circle.path.speed = 0.8;
    circle.path.waypoints.clear();
    for (int i = 1; i <= 12; ++i) {
      const double angle = 2.0 * kPi * i / 12.0;
      circle.path.waypoints.push_back({std::cos(angle), std::sin(angle)});
    }
    circle.initial_pose = Pose{1.0, 0.0, kPi / 2.0};
    out.push_back({"fast_circle", "Circle of waypoints at 0.8 m/s",
                   "Too fast for Q = I, R = I without constraints: overshoots its second "
                   "waypoint and circles it (report Fig. 5).",
                   circle});

    RunConfig point;
    point.trajectory.x = CurveSpec{Curve::kConstant, 5.0, 1.0};
    point.trajectory.y = CurveSpec{Curve::kConstant, -2.0, 1.0};
    point.duration = 60.0;
    out.push_back({"point", "Constant point (5, -2)",
                   "Both curves \"1\": heads for (5, -2) at 0.3 m/s and stops within 5 cm.",
                   point});
    return out;
  }();
  return list;
}

}  // namespace ddrive::api
