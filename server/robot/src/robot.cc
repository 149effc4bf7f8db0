#include "ddrive/robot/robot.h"

#include <cmath>

#include "ddrive/api/calibration_json.h"

namespace ddrive::robot {

std::int64_t unix_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

Robot::Robot(std::string id) : id_(std::move(id)) {}

void Robot::attach(std::shared_ptr<RobotLink> link, const api::HelloMessage& hello,
                   bool authenticated) {
  std::lock_guard lock(mutex_);
  link_ = link;
  authenticated_ = authenticated;
  transport_ = std::string(link->transport());
  peer_ = link->peer();
  ticks_per_rev_ = hello.ticks_per_rev;
  if (hello.wheel_radius && hello.half_track) {
    announced_geometry_ = RobotGeometry{*hello.wheel_radius, *hello.half_track};
  }
  odometry_ = Odometry(ticks_per_rev_, announced_geometry_.value_or(RobotGeometry{}));
  ++epoch_;
  last_sample_.reset();
  link_clock_.reset();
  last_acked_.reset();
  window_start_ = Clock::now();
  window_lines_ = 0;
  line_rate_ = 0.0;
  last_seen_ms_ = unix_ms();
  if (first_seen_ms_ == 0) first_seen_ms_ = last_seen_ms_;
  // Whatever the robot did before it dropped, it starts from standstill and waits.
  sent_at_[next_seq_ % sent_at_.size()] = Clock::now();
  link->send(api::format_cmd(next_seq_++, 0, 0));
  ++link->counters().commands;
}

void Robot::detach(const RobotLink* link) {
  std::lock_guard lock(mutex_);
  if (link_.lock().get() != link) return;
  link_.reset();
  last_seen_ms_ = unix_ms();
}

bool Robot::disconnect() noexcept {
  std::shared_ptr<RobotLink> link;
  {
    std::lock_guard lock(mutex_);
    link = link_.lock();
    if (!link) return false;
    try {
      sent_at_[next_seq_ % sent_at_.size()] = Clock::now();
      link->send(api::format_cmd(next_seq_++, 0, 0));
      ++link->counters().commands;
    } catch (...) {  // allocation failure: the close below stops it all the same (watchdog)
    }
    // Under the lock: no command() can slip in between the 0 0 and the close.
    link->close();
    link_.reset();
    authenticated_ = false;
    last_seen_ms_ = unix_ms();
  }
  return true;
}

void Robot::on_line() {
  const auto now = Clock::now();
  std::lock_guard lock(mutex_);
  ++window_lines_;
  const double elapsed = std::chrono::duration<double>(now - window_start_).count();
  if (elapsed >= 1.0) {
    line_rate_ = static_cast<double>(window_lines_) / elapsed;
    window_lines_ = 0;
    window_start_ = now;
    last_seen_ms_ = unix_ms();  // to a second: enough for "last seen", and cheap
  }
}

void Robot::on_enc(const api::EncMessage& enc) {
  const auto now = Clock::now();
  std::lock_guard lock(mutex_);
  if (!odometry_.update(enc)) return;
  const Clock::time_point sent = link_clock_.sent(enc.t_ms, now);
  if (!external_pose_) last_sample_ = sent;
  if (trace_ && trace_->enc.size() < RobotTrace::kMaxLines) {
    try {
      trace_->enc.push_back({now, enc});
    } catch (...) {  // out of memory: the trace has a gap, which the fit's checks see
    }
  }
  if (enc.last_cmd_seq && (!last_acked_ || *enc.last_cmd_seq != *last_acked_)) {
    const std::uint32_t seq = *enc.last_cmd_seq;
    // Only seqs still in the ring (sent in the last 64 commands) give a latency.
    if (next_seq_ - seq <= sent_at_.size() && next_seq_ != seq) {
      const double ms =
          std::chrono::duration<double, std::milli>(now - sent_at_[seq % sent_at_.size()]).count();
      latency_ms_ = latency_ms_ < 0.0 ? ms : 0.9 * latency_ms_ + 0.1 * ms;
      max_latency_ms_ = std::max(max_latency_ms_, ms);
    }
    last_acked_ = seq;
  }
}

void Robot::on_pose(const api::PoseMessage& pose) {
  std::lock_guard lock(mutex_);
  const auto now = Clock::now();
  odometry_.update(pose);
  external_pose_ = true;
  last_sample_ = link_clock_.sent(pose.t_ms, now);
  if (trace_ && trace_->pose.size() < RobotTrace::kMaxLines) {
    try {
      trace_->pose.push_back({now, pose});
    } catch (...) {  // out of memory: the trace has a gap
    }
  }
}

void Robot::set_heard(std::shared_ptr<const std::atomic<Clock::rep>> heard) {
  std::lock_guard lock(mutex_);
  heard_ = std::move(heard);
}

void Robot::begin_trace() {
  std::lock_guard lock(mutex_);
  trace_.emplace();
}

RobotTrace Robot::take_trace() {
  std::lock_guard lock(mutex_);
  RobotTrace out = trace_ ? std::move(*trace_) : RobotTrace{};
  trace_.reset();
  return out;
}

bool Robot::command(int left, int right) noexcept {
  try {
    std::lock_guard lock(mutex_);
    const std::shared_ptr<RobotLink> link = link_.lock();
    if (!link) return false;
    sent_at_[next_seq_ % sent_at_.size()] = Clock::now();
    link->send(api::format_cmd(next_seq_++, left, right));
    ++link->counters().commands;
    return true;
  } catch (...) {  // allocation failure: the watchdog stops the robot
    return false;
  }
}

bool Robot::claim(const std::string& driver) {
  std::lock_guard lock(mutex_);
  if (driver_) return false;  // held, even under the same name: one driver at a time
  driver_ = driver;
  return true;
}

void Robot::release(const std::string& driver) {
  std::lock_guard lock(mutex_);
  if (driver_ && *driver_ == driver) driver_.reset();
}

std::optional<std::string> Robot::driver() const {
  std::lock_guard lock(mutex_);
  return driver_;
}

void Robot::set_pose(const Pose& pose) {
  std::lock_guard lock(mutex_);
  odometry_.set_pose(pose);
}

RobotReading Robot::reading() const {
  std::lock_guard lock(mutex_);
  RobotReading r;
  r.connected = !link_.expired();
  r.epoch = epoch_;
  r.pose = odometry_.pose();
  r.speeds = odometry_.speeds();
  r.last_sample = last_sample_;
  if (heard_) r.heard = Clock::time_point(Clock::duration(heard_->load(std::memory_order_relaxed)));
  r.geometry = odometry_.geometry();
  r.radians_per_tick = odometry_.radians_per_tick();
  r.last_enc = odometry_.last_sample();
  return r;
}

std::size_t Robot::unread() const noexcept {
  std::shared_ptr<RobotLink> link;
  {
    std::lock_guard lock(mutex_);
    link = link_.lock();
  }
  return link ? link->unread() : 0;
}

bool Robot::connected() const {
  std::lock_guard lock(mutex_);
  return !link_.expired();
}

bool Robot::authenticated() const {
  std::lock_guard lock(mutex_);
  return !link_.expired() && authenticated_;
}

std::optional<RobotCalibration> Robot::calibration() const {
  std::lock_guard lock(mutex_);
  return calibration_;
}

void Robot::set_calibration(const RobotCalibration& calibration) {
  std::lock_guard lock(mutex_);
  calibration_ = calibration;
}

std::optional<RobotIdentification> Robot::identification() const {
  std::lock_guard lock(mutex_);
  return identification_;
}

void Robot::set_identification(const RobotIdentification& identification) {
  std::lock_guard lock(mutex_);
  identification_ = identification;
}

void Robot::restore(const std::string& transport, std::int64_t ticks_per_rev,
                    std::optional<RobotGeometry> geometry, std::int64_t last_seen_ms) {
  std::lock_guard lock(mutex_);
  if (!link_.expired()) return;  // it connected before the store was read: the link knows better
  transport_ = transport;
  ticks_per_rev_ = ticks_per_rev;
  announced_geometry_ = geometry;
  last_seen_ms_ = last_seen_ms;
  if (first_seen_ms_ == 0) first_seen_ms_ = last_seen_ms;
}

std::string Robot::transport() const {
  std::lock_guard lock(mutex_);
  return transport_;
}
std::int64_t Robot::ticks_per_rev() const {
  std::lock_guard lock(mutex_);
  return ticks_per_rev_;
}
std::optional<RobotGeometry> Robot::announced_geometry() const {
  std::lock_guard lock(mutex_);
  return announced_geometry_;
}
std::int64_t Robot::first_seen_ms() const {
  std::lock_guard lock(mutex_);
  return first_seen_ms_;
}
std::int64_t Robot::last_seen_ms() const {
  std::lock_guard lock(mutex_);
  return !link_.expired() ? unix_ms() : last_seen_ms_;
}

api::LinkFigures Robot::link_figures() const {
  const auto now = Clock::now();
  std::lock_guard lock(mutex_);
  api::LinkFigures out;
  out.connected = !link_.expired();
  // A rate from a window that ended over two seconds ago is stale: nothing arrives.
  const double idle = std::chrono::duration<double>(now - window_start_).count();
  out.line_rate = out.connected && idle <= 2.0 ? line_rate_ : 0.0;
  if (latency_ms_ >= 0.0) out.command_latency_ms = latency_ms_;
  return out;
}

nlohmann::json Robot::status_json() const {
  using nlohmann::json;
  const auto now = Clock::now();
  std::lock_guard lock(mutex_);
  const bool connected = !link_.expired();
  json out = {{"id", id_},
              {"transport", transport_},
              {"connected", connected},
              {"authenticated", connected && authenticated_}};
  out["peer"] = connected ? json(peer_) : json(nullptr);
  out["last_seen"] = connected ? unix_ms() : last_seen_ms_;
  out["ticks_per_rev"] = ticks_per_rev_;
  const RobotGeometry geometry = odometry_.geometry();
  out["geometry"] = {{"wheel_radius", geometry.wheel_radius},
                     {"half_track", geometry.half_track},
                     {"announced", announced_geometry_.has_value()}};
  json link = {{"line_rate", 0.0}, {"lines", 0}, {"malformed", 0}, {"commands", 0}, {"dropped", 0}};
  if (const std::shared_ptr<RobotLink> live = link_.lock()) {
    const double idle = std::chrono::duration<double>(now - window_start_).count();
    link["line_rate"] = idle > 2.0 ? 0.0 : line_rate_;
    const LinkCounters& c = live->counters();
    link["lines"] = c.lines.load();
    link["malformed"] = c.malformed.load();
    link["commands"] = c.commands.load();
    link["dropped"] = c.dropped.load();
  }
  link["command_latency_ms"] = latency_ms_ < 0.0 ? json(nullptr) : json(latency_ms_);
  link["max_command_latency_ms"] = max_latency_ms_;
  out["link"] = std::move(link);
  if (calibration_) {
    json c = api::calibration_to_json(calibration_->result);
    c["id"] = calibration_->id;
    c["created"] = calibration_->created_ms;
    c["age_s"] = static_cast<double>(unix_ms() - calibration_->created_ms) / 1000.0;
    out["calibration"] = std::move(c);
  } else {
    out["calibration"] = nullptr;
  }
  out["driver"] = driver_ ? json(*driver_) : json(nullptr);
  out["session"] = nullptr;
  const Pose pose = odometry_.pose();
  out["pose"] = {{"x", pose.x}, {"y", pose.y}, {"theta", pose.theta}};
  const WheelSpeeds speeds = odometry_.speeds();
  out["wheel_speeds"] = {{"left", speeds.left}, {"right", speeds.right}};
  return out;
}

}  // namespace ddrive::robot
