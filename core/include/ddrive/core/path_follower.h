// The cross-track path follower: the reference moves along the polyline of the waypoints,
// its corners rounded within the tolerance, at a speed that comes down before each turn.
#pragma once

#include <optional>
#include <vector>

#include "ddrive/core/config.h"
#include "ddrive/core/feasibility.h"
#include "ddrive/core/lqi.h"
#include "ddrive/core/lqr.h"
#include "ddrive/core/trackers.h"

namespace ddrive {

// The smoothed path: the polyline's segments joined by circular fillets. At a corner turning
// by Delta, the fillet of radius rho is tangent to both segments and passes the waypoint at
// rho (1 / cos(Delta / 2) - 1), kept within half the tolerance (and within half of each
// segment), so that a robot on the path reaches every waypoint.
class SmoothedPath {
 public:
  // @throws std::invalid_argument for fewer than two distinct waypoints.
  SmoothedPath(const std::vector<Waypoint>& waypoints, double corner_tolerance);

  struct Point {
    double x = 0.0;          // [m]
    double y = 0.0;          // [m]
    double heading = 0.0;    // [rad], of the tangent
    double curvature = 0.0;  // [1/m], signed, positive turning left
  };
  struct Projection {
    std::size_t element = 0;
    double s = 0.0;         // [m] along the whole path
    double distance = 0.0;  // [m] to it
    Point point;
  };

  double length() const { return length_; }
  Point at(double s) const;
  // The closest point on elements [first, first + window) (the path ahead of the robot).
  Projection project(double x, double y, std::size_t first, std::size_t window) const;
  // Where each waypoint is along the path: its fillet's middle, or the path's ends.
  const std::vector<double>& waypoint_s() const { return waypoint_s_; }
  std::size_t element_count() const { return elements_.size(); }

 private:
  struct Element {
    double x = 0.0, y = 0.0;  // [m] start
    double heading = 0.0;     // [rad] at the start
    double curvature = 0.0;   // [1/m], 0 for a line
    double length = 0.0;      // [m]
    double s = 0.0;           // [m] where it starts along the path
  };
  Point point_on(const Element& element, double along) const;
  double project_on(const Element& element, double x, double y) const;  // along, clamped

  std::vector<Element> elements_;
  std::vector<double> waypoint_s_;
  double length_ = 0.0;
};

class CrosstrackFollower final : public Tracker {
 public:
  // From the config's path (waypoints, speed, margin, max_accel), weights, dt, tolerance, the
  // motor map's limits when constraints are on, and the integral action when configured.
  // @throws std::invalid_argument for weights LqrSolver rejects or a path SmoothedPath rejects.
  explicit CrosstrackFollower(const RunConfig& config);

  // The reference is the robot's projection on the path ahead: e = q - q_s with q_s its point
  // and tangent heading, u = -K e + [V_s, V_s kappa_s] with K at (V_s, theta_s), V_s the speed
  // profile there. A waypoint counts when the robot comes within the tolerance of it; one the
  // projection passes by more than the tolerance is left behind uncounted. Done at the last.
  ControlStep update(long step, const Pose& pose) noexcept override;
  TrackerProgress progress() const noexcept override { return {reached_, count()}; }
  void applied(bool saturated) noexcept override;
  void sent(const WheelSpeeds& wheels, bool saturated) noexcept override;
  void set_model_law(std::unique_ptr<ModelLaw> law) { model_ = std::move(law); }

  // The speed profile [m/s] at `s` along the path.
  double speed_at(double s) const noexcept;
  const SmoothedPath& path() const { return path_; }

 private:
  int count() const { return static_cast<int>(waypoints_.size()); }

  std::vector<Waypoint> waypoints_;
  SmoothedPath path_;
  LqrSolver solver_;
  std::optional<IntegralAction> integral_;
  std::unique_ptr<ModelLaw> model_;
  double tolerance_;              // [m]
  double dt_;                     // [s]
  double max_accel_;              // [m/s^2]
  double profile_step_ = 0.0;     // [m] between samples of the profile
  std::vector<double> profile_;   // [m/s]
  std::size_t element_ = 0;       // where the robot's projection is
  int next_ = 0;                  // the waypoint being approached
  int reached_ = 0;               // waypoints come within the tolerance of
  bool approaching_end_ = false;  // past the path's end, heading for its last waypoint
};

}  // namespace ddrive
