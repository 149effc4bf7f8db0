// The cross-track path follower: the reference moves along the polyline of the waypoints,
// its corners rounded within the tolerance, at a speed that comes down before each turn.
#pragma once

#include <optional>
#include <vector>

#include "ddrive/core/config.h"
#include "ddrive/core/feasibility.h"
#include "ddrive/core/feedback_law.h"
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
  // From the config's path (waypoints, speed, margin, max_accel), dt, tolerance, the motor
  // map's limits when constraints are on, and `law` (not null).
  // @throws std::invalid_argument for a path SmoothedPath rejects.
  CrosstrackFollower(const RunConfig& config, std::unique_ptr<FeedbackLaw> law);
  // With the law the config asks for (make_feedback_law()).
  // @throws std::invalid_argument for weights the law rejects or a path SmoothedPath rejects.
  explicit CrosstrackFollower(const RunConfig& config);

  // The reference is the robot's projection on the path ahead: e = q - q_s with q_s its point
  // and tangent heading, u = -K e + [V_s, V_s kappa_s] with K at (V_s, theta_s), V_s the speed
  // profile there. A waypoint counts when the robot comes within the tolerance of it, and
  // none is skipped: off the path (more than twice the tolerance from it) or past the
  // waypoint approached without reaching it, the follower heads for that waypoint as the
  // report's follower does, and follows the path on once it is reached. Done at the last.
  ControlStep update(long step, const Pose& pose) noexcept override;
  TrackerProgress progress() const noexcept override { return cursor_.progress(); }
  void applied(const AppliedCommand& command) noexcept override;

  // The speed profile [m/s] at `s` along the path.
  double speed_at(double s) const noexcept;
  const SmoothedPath& path() const { return path_; }

 private:
  // The path's desired states ahead: from s along the profile, s[i+1] = s[i] + V(s[i]) dt.
  class Ahead final : public ReferenceAhead {
   public:
    Ahead(const CrosstrackFollower& follower, double s, double v_d)
        : follower_(&follower), s0_(s), v0_(v_d), s_(s), v_(v_d) {}
    DesiredState at(int steps) noexcept override;
    // The path's point nearest `pose` (near the robot's projection), at the step's V_d.
    bool nearest(const Pose& pose, DesiredState& at, DesiredState& next) noexcept override;

   private:
    const CrosstrackFollower* follower_;
    double s0_;     // [m], the current step's
    double v0_;     // [m/s]
    double s_;      // [m] at step `done_`
    double v_;      // [m/s] there
    int done_ = 0;  // steps ahead s_ is at
  };

  // update()'s two ways of making the step's command into `out`: heading for the waypoint
  // approached (off the path, or past its end), or along the path from the robot's
  // projection `here`; `target_s` [m] is where the waypoint approached lies along the path.
  void head_for_waypoint(long step, const Pose& pose, double target_s, ControlStep& out) noexcept;
  void follow_path(long step, const Pose& pose, const SmoothedPath::Projection& here,
                   double target_s, ControlStep& out) noexcept;

  WaypointCursor cursor_;
  SmoothedPath path_;
  std::unique_ptr<FeedbackLaw> law_;
  // Past the path's end the follower heads for the last waypoint, e = [0, 0, e_theta]: with
  // the report's LQR, whatever the law (there is no path to integrate or predict along).
  LqrLaw end_law_;
  double tolerance_;              // [m]
  double dt_;                     // [s]
  double max_accel_;              // [m/s^2]
  double profile_step_ = 0.0;     // [m] between samples of the profile
  std::vector<double> profile_;   // [m/s]
  std::size_t element_ = 0;       // where the robot's projection is
  bool approaching_end_ = false;  // past the path's end, heading for its last waypoint
  bool recovering_ = false;       // heading for waypoint recovering_for_, off the path
  int recovering_for_ = 0;
  LastCommand last_ = LastCommand::kNone;
  double last_omega_ = 0.0;
  double lookahead_ = 0.0;  // [m], of the step's steering for the path
};

}  // namespace ddrive
