// The trajectory tracker (report §4.1) and the path tracker (report §4.2).
#pragma once

#include <memory>
#include <optional>
#include <vector>

#include "ddrive/core/config.h"
#include "ddrive/core/frame.h"
#include "ddrive/core/lqi.h"
#include "ddrive/core/lqr.h"
#include "ddrive/core/model_law.h"
#include "ddrive/core/mpc.h"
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
  LqrSolution lqr;
  // Under the MPC law, for the frame: QP iterations, and whether the LQR law took over.
  std::optional<Frame::Mpc> mpc;
};

// How far along its goals a tracker is: waypoints reached of the path, the constant point
// (1 of 1 once reached), nothing for a moving reference (0 of 0).
struct TrackerProgress {
  int reached = 0;
  int count = 0;
};

// The seam between the controller and a control law. A tracker turns the measured pose at
// step k into the step's command and reference; the controller around it maps the command to
// the wheels, records the frame and keeps the run's state. Trackers never throw once built.
class Tracker {
 public:
  virtual ~Tracker() = default;

  // The control at the reference's step k >= 0 (t = k dt when nothing held it) for the
  // measured pose. Steps come in increasing order, one call each, except that a step comes
  // again after an update that answered `holding`.
  virtual ControlStep update(long step, const Pose& pose) noexcept = 0;

  virtual TrackerProgress progress() const noexcept = 0;

  // The command of the last update() went out; `saturated` when a wheel asked for more than
  // its limit. Integral action integrates (or, saturated, may not) here.
  virtual void applied(bool /*saturated*/) noexcept {}

  // Every command sent, as its wheel speeds [rad/s] (a turn in place too), before applied():
  // the lag- and latency-aware law keeps the commands in flight.
  virtual void sent(const WheelSpeeds& /*wheels*/, bool /*saturated*/) noexcept {}
};

// The tracker a config asks for, its reference on `timing`: the trajectory tracker, or for a
// path the cross-track follower (path.follower "crosstrack", with two distinct waypoints or
// more) or the report's heading follower.
// @throws std::invalid_argument for weights LqrSolver rejects.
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
  // @throws std::invalid_argument for weights LqrSolver rejects.
  TrajectoryTracker(const TrajectoryConfig& reference, const StateMatrix& q, const InputWeight& r,
                    double dt, double tolerance);
  // The reference on a time-scaled timing (time_scaling.h), with integral action when
  // `integral` is given (a moving reference only: a point has no position error to integrate),
  // and the start's turn in place when reference.align is given (a moving reference only).
  // With `mpc` (and no integral action), a moving reference is tracked by MpcSolver over the
  // reference's next mpc->horizon steps, the LQR law taking any step whose QP fails.
  TrajectoryTracker(const TrajectoryConfig& reference, const StateMatrix& q, const InputWeight& r,
                    const ReferenceTiming& timing, double tolerance,
                    const std::optional<IntegralConfig>& integral = std::nullopt,
                    const std::optional<MpcSettings>& mpc = std::nullopt);

  // The control at step k for the measured pose. A moving reference:
  //   e = q - q_d (angle wrapped), u = -K e + [V_d, omega_d].
  // A constant point: V_d = point_speed, omega_d = 0, theta_d towards the point, and the
  // tracker steers its heading as the path tracker does, e = [0, 0, theta - theta_d].
  // With align, before the first moving step: while the heading is more than the tolerance
  // off the curve's initial direction of travel (or its reverse, whichever is nearer, as
  // choose_direction would pick), u = [0, -clamp(gain e_theta, +-max_omega)] and `holding`.
  ControlStep update(long step, const Pose& pose) noexcept override;
  TrackerProgress progress() const noexcept override;
  void applied(bool saturated) noexcept override;
  void sent(const WheelSpeeds& wheels, bool saturated) noexcept override;

  bool is_point() const { return reference_.is_point(); }
  // The lag- and latency-aware law (model_law.h) in place of the LQR or LQI one.
  void set_model_law(std::unique_ptr<ModelLaw> law) { model_ = std::move(law); }

 private:
  // The start's turn in place (AlignConfig), until done.
  bool turn_in_place(const Pose& pose, ControlStep& out) noexcept;
  // The MPC's command for the step, `out` holding the step's error, LQR solution and
  // reference (theta_d and v_d as chosen), or the LQR law's when the QP fails.
  void mpc_control(long step, double v_d, double omega_d, ControlStep& out) noexcept;
  // The reference's desired state at step k, from the preview (k >= the last step asked less
  // the horizon); steps ahead are asked of it in increasing order.
  const DesiredState& ahead(long step) noexcept;

  TrajectoryReference reference_;
  LqrSolver solver_;
  std::optional<IntegralAction> integral_;
  std::unique_ptr<ModelLaw> model_;
  double point_speed_;                   // [m/s]
  double tolerance_;                     // [m]
  bool reached_ = false;                 // the constant point
  std::optional<AlignConfig> align_;     // while the start's turn is still to come or going on
  std::optional<double> start_heading_;  // [rad], the curve's initial direction of travel
  long held_steps_ = 0;                  // of the turn in place so far
  bool held_ = false;                    // the last update held the reference
  std::optional<MpcSolver> mpc_;
  std::optional<TrajectoryReference> preview_;  // a copy of the reference, asked ahead
  std::vector<DesiredState> ahead_;             // ring of the preview's states, by step
  long ahead_next_ = 0;                         // the next step the preview computes
  std::vector<MpcStage> stages_;                // the horizon's reference, directions chosen
};

class PathTracker final : public Tracker {
 public:
  // @throws std::invalid_argument for weights LqrSolver rejects.
  PathTracker(std::vector<Waypoint> waypoints, double speed, const StateMatrix& q,
              const InputWeight& r, double dt, double tolerance);

  // theta_d = atan2(y_d - y, x_d - x) towards the current waypoint, e = [0, 0, theta - theta_d],
  // u = -K e + [V_d, 0]; the next waypoint once within the tolerance, done after the last.
  // The step does not matter: a path has no timing.
  ControlStep update(long step, const Pose& pose) noexcept override;
  TrackerProgress progress() const noexcept override { return {next_, waypoint_count()}; }
  void sent(const WheelSpeeds& wheels, bool saturated) noexcept override;
  void set_model_law(std::unique_ptr<ModelLaw> law) { model_ = std::move(law); }

  int reached() const { return next_; }  // waypoints reached so far
  int waypoint_count() const { return static_cast<int>(waypoints_.size()); }

 private:
  std::vector<Waypoint> waypoints_;
  LqrSolver solver_;
  std::unique_ptr<ModelLaw> model_;
  double speed_;      // [m/s]
  double tolerance_;  // [m]
  int next_ = 0;      // index of the waypoint being tracked
};

}  // namespace ddrive
