#include "ddrive/robot/robot_plant.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "ddrive/api/identification_json.h"

namespace ddrive::robot {

namespace {
double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }
}  // namespace

RobotPlant::RobotPlant(std::shared_ptr<Robot> robot, std::string driver)
    : robot_(std::move(robot)), driver_(std::move(driver)) {
  if (const auto calibration = robot_->calibration()) motor_ = calibration->result.motor_model();
  epoch_ = robot_->reading().epoch;
}

RobotPlant::~RobotPlant() {
  robot_->stop();
  robot_->release(driver_);
}

nlohmann::json RobotPlant::motor_patch(const MotorModel& motor) {
  auto direction = [](const MotorDirection& d) {
    return nlohmann::json{{"slope", d.slope}, {"deadband", d.deadband}};
  };
  auto wheel = [&](const WheelMotor& w) {
    return nlohmann::json{{"forward", direction(w.forward)}, {"reverse", direction(w.reverse)}};
  };
  return {{"constraints",
           {{"enabled", true},
            {"motor", {{"left", wheel(motor.left)}, {"right", wheel(motor.right)}}}}}};
}

void RobotPlant::reset(const RunConfig& config) {
  robot_->stop();
  robot_->set_pose(config.initial_pose);
  // The calibration may have changed since the binding (a new one applies from the next run).
  if (const auto calibration = robot_->calibration()) motor_ = calibration->result.motor_model();
  const RobotReading reading = robot_->reading();
  epoch_ = reading.epoch;
  // Short enough that the fault's 0 0 reaches the robot within half a second of its last ENC
  // line (the fault is seen at the next step), long enough for seven missed lines at the
  // protocol's slowest 20 Hz.
  stale_after_ = std::max(kEncoderStaleAfter, 5.0 * config.dt);
  dt_ = config.dt;
  running_ = false;
  fault_.reset();
}

Pose RobotPlant::pose() const { return robot_->reading().pose; }

WheelSpeeds RobotPlant::wheel_speeds() const { return robot_->reading().speeds; }

void RobotPlant::apply(const Frame& frame, const RunConfig&) {
  if (fault_) return;
  const Clock::time_point now = Clock::now();
  if (!running_) {
    // From the first step of a run (or of a resume) on, a reconnection is a dropped link.
    epoch_ = robot_->reading().epoch;
    running_ = true;
    last_step_ = now;
  }
  if (stalled(now)) observing_since_ = now;
  last_step_ = now;
  // The controller never emits a non-finite command; this is the last gate before the wire.
  if (!std::isfinite(frame.omega_left) || !std::isfinite(frame.omega_right) ||
      !std::isfinite(frame.v) || !std::isfinite(frame.omega)) {
    fault_ = "a non-finite command was refused";
    robot_->stop();
    return;
  }
  const int left = to_command(motor_.left, frame.omega_left).counts;
  const int right = to_command(motor_.right, frame.omega_right).counts;
  if (!robot_->command(left, right)) fault_ = "the robot link is down";
}

std::optional<MotorModel> RobotPlant::identified_motor() const {
  const auto identification = robot_->identification();
  if (!identification || !identification->document.contains("motor")) return std::nullopt;
  try {
    return api::identified_motor(identification->document);
  } catch (const ConfigError&) {  // a stored document this build no longer reads
    return std::nullopt;
  }
}

bool RobotPlant::stalled(Clock::time_point now) const {
  return seconds(now - last_step_) > kStallSteps * dt_;
}

void RobotPlant::halt() {
  running_ = false;
  robot_->stop();
}

std::optional<std::string> RobotPlant::fault() const {
  if (fault_) return fault_;
  const RobotReading reading = robot_->reading();
  if (!reading.connected) return "the robot is not connected";
  if (running_ && reading.epoch != epoch_) return "the robot link dropped";
  if (running_) {
    if (!reading.last_sample) return "no encoder data from the robot";
    const Clock::time_point now = Clock::now();
    // Late, or just after being late: the lines that would say the robot is alive may be
    // waiting to be read (or to be sent, by a robot starved as this server was).
    if (stalled(now) || seconds(now - observing_since_) < kStallGraceSteps * dt_) {
      return std::nullopt;
    }
    // Counted until the bridge last listened: while its threads are held up the lines wait in
    // the socket, and this step (on another thread) would blame the robot for them.
    Clock::time_point until = now;
    if (reading.heard) until = std::min(now, *reading.heard + kHeardSlack);
    const double age = seconds(until - *reading.last_sample);
    if (age <= stale_after_) {
      behind_logged_ = false;
      return std::nullopt;
    }
    // Bytes waiting in the link: the robot sent and the bridge's thread has not read them yet
    // (behind its queue, its heartbeat on time among the reads). Their lines, once read, are
    // aged by their stamps; a robot that sends nothing has nothing waiting and is faulted here.
    const std::size_t waiting = robot_->unread();
    if (waiting == 0) return "no encoder data from the robot for " + std::to_string(age) + " s";
    // The bridge this far behind is near the encoder's timeout: worth a warning, once a spell.
    if (!behind_logged_.exchange(true)) {
      spdlog::warn("robot {}: its last line read is {:.3f} s old, {} bytes wait in its link",
                   robot_->id(), age, waiting);
    }
  }
  return std::nullopt;
}

}  // namespace ddrive::robot
