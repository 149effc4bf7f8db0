// The trajectory tracker (report §4.1) and the path tracker (report §4.2).
#pragma once

#include <algorithm>
#include <memory>
#include <optional>
#include <vector>

#include "ddrive/core/config.h"
#include "ddrive/core/feedback_law.h"
#include "ddrive/core/lqr.h"
#include "ddrive/core/reference.h"

namespace ddrive {

// What a tracker decides at one control step.
struct ControlStep {
  UnicycleInput command;  // u = -K e + u_d
  Pose desired;           // q_d (or the current waypoint with theta_d towards it)
  State error;            // e = q - q_d, angle wrapped; what multiplies K
  double distance = 0.0;  // [m] to the reference point or current waypoint
  int waypoint = -1;      // index of the waypoint being tracked, -1 for trajectories
  bool done = false;      // the point or the last waypoint is reached: command is zero
  bool reversed = false;  // the tracker chose to drive backwards (trajectory only)
  // The reference waits: the robot turns in place first (AlignConfig). The next update gets
  // the same step again; no gain is solved (lqr stays zero).
  bool holding = false;
  LqrSolution lqr;  // what the law reports (FeedbackLaw::control)
  // Under the MPC law, for the frame: QP iterations, and whether the LQR law took over.
  std::optional<Frame::Mpc> mpc;
};

// How far along its goals a tracker is: waypoints reached of the path, the constant point
// (1 of 1 once reached), nothing for a moving reference (0 of 0).
struct TrackerProgress {
  int reached = 0;
  int count = 0;
};

// The seam between the controller and a follower. A tracker turns the measured pose at step k
// into the step's reference and error, and has its FeedbackLaw (feedback_law.h) turn those
// into the command; the controller around it maps the command to the wheels, records the
// frame and keeps the run's state. Trackers never throw once built.
class Tracker {
 public:
  virtual ~Tracker() = default;

  // The control at the reference's step k >= 0 (t = k dt when nothing held it) for the
  // measured pose. Steps come in increasing order, one call each, except that a step comes
  // again after an update that answered `holding`.
  virtual ControlStep update(long step, const Pose& pose) noexcept = 0;

  virtual TrackerProgress progress() const noexcept = 0;

  // The command of the last update() went out as `command` (saturated when a wheel asked for
  // more than its limit); the tracker tells its law, unless that update finished (from_law
  // false when the follower's own command went out: a turn in place, an end approach).
  virtual void applied(const AppliedCommand& command) noexcept = 0;
};

// What a follower's last update sent, for telling its law (FeedbackLaw::applied).
enum class LastCommand {
  kNone,      // nothing (done, or no update since the last applied())
  kLaw,       // the law's command
  kFollower,  // the follower's own
};
// Tells `law` of `command` as `last` says, and forgets `last`.
void tell_law(FeedbackLaw& law, LastCommand& last, AppliedCommand command) noexcept;

// Where a path follower is along its waypoints: the one it approaches, and how many it came
// within the tolerance of. Waypoints are taken in order; every follower shares this cursor.
class WaypointCursor {
 public:
  // `waypoints` is not empty; `tolerance` [m] is the reach distance.
  WaypointCursor(std::vector<Waypoint> waypoints, double tolerance);

  // Passes, in order, every waypoint `pose` is within the tolerance of (several may be at
  // once), and those `left_behind(index)` gives up on, uncounted.
  template <typename LeftBehind>
  void advance(const Pose& pose, LeftBehind left_behind) noexcept {
    while (next_ < count()) {
      if (distance(pose) <= tolerance_) {
        ++reached_;
        ++next_;
      } else if (left_behind(next_)) {
        ++next_;
      } else {
        break;
      }
    }
  }
  void advance(const Pose& pose) noexcept {
    advance(pose, [](int) { return false; });
  }

  bool finished() const { return next_ >= count(); }
  int next() const { return next_; }               // the waypoint approached; count() once finished
  int reached() const { return reached_; }         // waypoints come within the tolerance of
  double tolerance() const { return tolerance_; }  // [m]
  int count() const { return static_cast<int>(waypoints_.size()); }
  // The waypoint approached, or the last one once finished.
  const Waypoint& target() const {
    return waypoints_[static_cast<std::size_t>(std::min(next_, count() - 1))];
  }
  double distance(const Pose& pose) const noexcept;  // [m] from pose to target()
  const std::vector<Waypoint>& waypoints() const { return waypoints_; }
  TrackerProgress progress() const { return {reached_, count()}; }
  // The step once finished: path_finished().
  ControlStep finished_step(const Pose& pose) const noexcept;

 private:
  std::vector<Waypoint> waypoints_;
  double tolerance_;  // [m]
  int next_ = 0;
  int reached_ = 0;
};

// Heading for a waypoint as the report's path follower does: theta_d = atan2(y_w - y, x_w - x),
// e = [0, 0, wrap(theta - theta_d)], and the distance [m] to it.
struct HeadingApproach {
  double theta_d = 0.0;  // [rad]
  double distance = 0.0;
  State error = State::Zero();
};
HeadingApproach approach(const Waypoint& target, const Pose& pose) noexcept;

// What a heading follower integrates (LawInput::integrand): the robot's offset [m] (world
// frame) from the line of the leg `from` -> `to`, perpendicular to it; zero for a leg of no
// length. Its error [0, 0, e_theta] has no position part, and the leg is the path it keeps to.
Eigen::Vector2d offset_from_leg(const Waypoint& from, const Waypoint& to,
                                const Pose& pose) noexcept;

// What a heading follower's integrating law integrates at a step that heads along theta_d
// [rad] with heading error e_theta [rad]: the part of offset_from_leg across theta_d,
// (n . d) n with n = (-sin theta_d, cos theta_d), so that the integral acts on the turn and
// not on the speed; zero (the integrals held) while |e_theta| > kIntegratingHeadingError or
// the robot is more than kIntegratingOffset tolerances off the leg. A robot turning towards a
// waypoint, or thrown off its leg, is not off it by a steady bias: integrating then winds the
// integrals up, and a wound-up integral drives the robot round the waypoint instead of onto
// it (seen on the lab motors entering a ring from its centre).
inline constexpr double kIntegratingHeadingError = 0.5;  // [rad]
inline constexpr double kIntegratingOffset = 4.0;        // tolerances
// Within this many tolerances of its waypoint an integrating heading follower slows while it
// faces away from it (PathTracker::update).
inline constexpr double kSlowingDistance = 4.0;  // tolerances
Eigen::Vector2d leg_integrand(const Waypoint& from, const Waypoint& to, const Pose& pose,
                              double theta_d, double heading_error, double tolerance) noexcept;

// A reference that stands still over the steps ahead (a waypoint or point to head for).
class ConstantAhead final : public ReferenceAhead {
 public:
  explicit ConstantAhead(const DesiredState& desired) : desired_(desired) {}
  DesiredState at(int /*steps*/) noexcept override { return desired_; }

 private:
  DesiredState desired_;
};

// The tracker a config asks for, its reference on `timing`: the trajectory tracker, or for a
// path the cross-track follower (path.follower "crosstrack", with two distinct waypoints or
// more) or the report's heading follower; each with the law make_feedback_law() builds.
// @throws std::invalid_argument for weights the law rejects.
std::unique_ptr<Tracker> make_tracker(const RunConfig& config, const ReferenceTiming& timing);

bool has_two_distinct_waypoints(const std::vector<Waypoint>& waypoints);

// A path follower's step once its last waypoint is reached: done, zero command and error, the
// last waypoint as the reference with the robot's own heading. `waypoints` is not empty.
ControlStep path_finished(const std::vector<Waypoint>& waypoints, const Pose& pose) noexcept;

// GetInput (report §4.1): when theta_d is more than pi/2 from theta, driving backwards is
// shorter: theta_d turns by pi and V_d changes sign. Returns true when it flipped.
bool choose_direction(double theta, double& theta_d, double& v_d) noexcept;

class TrajectoryTracker final : public Tracker {
 public:
  // The reference on `timing` (time_scaling.h) with `law` (not null), and the start's turn in
  // place when reference.align is given (a moving reference only).
  TrajectoryTracker(const TrajectoryConfig& reference, const ReferenceTiming& timing,
                    double tolerance, std::unique_ptr<FeedbackLaw> law);
  // With the report's LQR.
  // @throws std::invalid_argument for weights LqrSolver rejects.
  TrajectoryTracker(const TrajectoryConfig& reference, const StateMatrix& q, const InputWeight& r,
                    double dt, double tolerance);
  // With integral action (LqiLaw) when `integral` is given, else the report's LQR. A point's
  // law integrates the robot's offset from the line from its start to the point. Any other
  // law (ModelLaw, MpcLaw): the constructor above, with make_feedback_law().
  // @throws std::invalid_argument for weights the law rejects.
  TrajectoryTracker(const TrajectoryConfig& reference, const StateMatrix& q, const InputWeight& r,
                    const ReferenceTiming& timing, double tolerance,
                    const std::optional<IntegralConfig>& integral = std::nullopt);

  // The control at step k for the measured pose. A moving reference:
  //   e = q - q_d (angle wrapped), u = -K e + [V_d, omega_d].
  // A constant point: V_d = point_speed, omega_d = 0, theta_d towards the point, and the
  // tracker steers its heading as the path tracker does, e = [0, 0, theta - theta_d].
  // With align, before the first moving step: while the heading is more than the tolerance
  // off the curve's initial direction of travel (or its reverse, whichever is nearer, as
  // choose_direction would pick), u = [0, -clamp(gain e_theta, +-max_omega)] and `holding`.
  ControlStep update(long step, const Pose& pose) noexcept override;
  TrackerProgress progress() const noexcept override;
  void applied(const AppliedCommand& command) noexcept override;

  bool is_point() const { return reference_.is_point(); }

 private:
  // The start's turn in place (AlignConfig), until done.
  bool turn_in_place(const Pose& pose, ControlStep& out) noexcept;

  // The curve's desired states ahead of a step, from a copy of the reference.
  class Ahead final : public ReferenceAhead {
   public:
    Ahead(const TrajectoryReference& reference, long step) : reference_(&reference), step_(step) {}
    DesiredState at(int steps) noexcept override;

   private:
    const TrajectoryReference* reference_;
    std::optional<TrajectoryReference> copy_;  // made at the first at()
    long step_;
  };

  TrajectoryReference reference_;
  std::unique_ptr<FeedbackLaw> law_;
  double point_speed_;                   // [m/s]
  double tolerance_;                     // [m]
  bool reached_ = false;                 // the constant point
  std::optional<AlignConfig> align_;     // while the start's turn is still to come or going on
  std::optional<double> start_heading_;  // [rad], the curve's initial direction of travel
  long held_steps_ = 0;                  // of the turn in place so far
  LastCommand last_ = LastCommand::kNone;
  std::optional<Waypoint> start_;  // where a point's approach began
};

// The report's heading path follower.
class PathTracker final : public Tracker {
 public:
  // `waypoints` is not empty; `law` is not null.
  PathTracker(std::vector<Waypoint> waypoints, double speed, double tolerance,
              std::unique_ptr<FeedbackLaw> law);
  // With the report's LQR.
  // @throws std::invalid_argument for weights LqrSolver rejects.
  PathTracker(std::vector<Waypoint> waypoints, double speed, const StateMatrix& q,
              const InputWeight& r, double dt, double tolerance);

  // theta_d = atan2(y_d - y, x_d - x) towards the current waypoint, e = [0, 0, theta - theta_d],
  // u = -K e + [V_d, 0]; the next waypoint once within the tolerance, done after the last.
  // An integrating law integrates the offset from the leg into the waypoint (offset_from_leg;
  // the first leg starts where the robot started). The step does not matter: a path has no
  // timing.
  ControlStep update(long step, const Pose& pose) noexcept override;
  TrackerProgress progress() const noexcept override { return cursor_.progress(); }
  void applied(const AppliedCommand& command) noexcept override;

  int reached() const { return cursor_.reached(); }  // waypoints reached so far
  int waypoint_count() const { return cursor_.count(); }

 private:
  WaypointCursor cursor_;
  std::unique_ptr<FeedbackLaw> law_;
  double speed_;  // [m/s]
  LastCommand last_ = LastCommand::kNone;
  std::optional<Waypoint> start_;  // where the robot started
};

}  // namespace ddrive
