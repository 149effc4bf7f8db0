#include "ddrive/robot/identification_job.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "ddrive/api/identification_json.h"
#include "ddrive/robot/robot_registry.h"

namespace ddrive::robot {

namespace {

constexpr double kStepSeconds = 0.05;  // [s], IdentificationJob::kPeriod

// The measured and simulated speeds, every k-th sample so that at most `points` remain.
nlohmann::json series_json(const std::vector<SpeedSample>& measured,
                           const std::vector<SpeedSample>& simulated, std::size_t points) {
  using nlohmann::json;
  const auto number = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  json t = json::array();
  json ml = json::array();
  json mr = json::array();
  json sl = json::array();
  json sr = json::array();
  const std::size_t every = std::max<std::size_t>(1, (measured.size() + points - 1) / points);
  for (std::size_t k = 0; k < measured.size(); k += every) {
    t.push_back(measured[k].t_end);
    ml.push_back(number(measured[k].left));
    mr.push_back(number(measured[k].right));
    sl.push_back(k < simulated.size() ? number(simulated[k].left) : json(nullptr));
    sr.push_back(k < simulated.size() ? number(simulated[k].right) : json(nullptr));
  }
  return json{{"t", std::move(t)},
              {"measured", {{"left", std::move(ml)}, {"right", std::move(mr)}}},
              {"simulated", {{"left", std::move(sl)}, {"right", std::move(sr)}}}};
}

// Each wheel's radius scale and the effective half-track from POSE lines beside ENC lines of
// the same robot time: over each stride of poses, the distance along the heading
// ds = (r/2)(k_l dphi_l + k_r dphi_r) and the turn dtheta = (r/(2b))(k_r dphi_r - k_l dphi_l),
// with the wheel angles dphi [rad] from the ticks and r, the announced radius. k_l, k_r are a
// linear least-squares fit of ds; then 1/b one of dtheta. Null without enough of either motion.
nlohmann::json geometry_json(const RobotTrace& trace, std::int64_t ticks_per_rev,
                             const RobotGeometry& geometry) {
  constexpr std::size_t kStride = 5;  // poses per difference: 0.1 s at 50 Hz
  struct Sample {
    double x, y, theta, left, right;  // [m, m, rad, rad, rad]
  };
  std::vector<Sample> samples;
  std::size_t e = 0;
  const double per_tick = 2.0 * std::numbers::pi / static_cast<double>(ticks_per_rev);
  for (const RobotTrace::Pose& line : trace.pose) {
    while (e < trace.enc.size() && trace.enc[e].enc.t_ms < line.pose.t_ms) ++e;
    if (e == trace.enc.size()) break;
    if (trace.enc[e].enc.t_ms != line.pose.t_ms) continue;
    samples.push_back({line.pose.x, line.pose.y, line.pose.theta,
                       static_cast<double>(trace.enc[e].enc.left_ticks) * per_tick,
                       static_cast<double>(trace.enc[e].enc.right_ticks) * per_tick});
  }
  const double r = geometry.wheel_radius;  // [m]
  Eigen::Matrix2d normal = Eigen::Matrix2d::Zero();
  Eigen::Vector2d rhs = Eigen::Vector2d::Zero();
  std::vector<std::array<double, 3>> turns;  // dphi_l, dphi_r, dtheta
  for (std::size_t k = kStride; k < samples.size(); k += kStride) {
    const Sample& a = samples[k - kStride];
    const Sample& b = samples[k];
    const double dtheta = std::remainder(b.theta - a.theta, 2.0 * std::numbers::pi);
    const double heading = a.theta + dtheta / 2.0;
    const double ds = (b.x - a.x) * std::cos(heading) + (b.y - a.y) * std::sin(heading);
    const Eigen::Vector2d row(r / 2.0 * (b.left - a.left), r / 2.0 * (b.right - a.right));
    normal += row * row.transpose();
    rhs += row * ds;
    turns.push_back({b.left - a.left, b.right - a.right, dtheta});
  }
  // Both wheels moved along the heading, and not only together: the scales separate.
  if (samples.size() < 4 * kStride || std::abs(normal.determinant()) < 1e-12) return nullptr;
  const Eigen::Vector2d scale = normal.ldlt().solve(rhs);
  double aa = 0.0;
  double ay = 0.0;
  for (const auto& turn : turns) {
    const double a = r / 2.0 * (scale(1) * turn[1] - scale(0) * turn[0]);
    aa += a * a;
    ay += a * turn[2];
  }
  if (aa < 1e-9 || ay <= 0.0 || !scale.allFinite()) return nullptr;
  return nlohmann::json{{"wheel_radius_scale", {scale(0), scale(1)}},
                        {"half_track", aa / ay},
                        {"announced_half_track", geometry.half_track},
                        {"samples", samples.size()}};
}

// The ENC lines' counts with their times on the job's clock [s]: the robot's clock shifted by
// the least (arrival - robot time) over the lines, the fastest line's link delay counted as
// none.
std::vector<TickSample> ticks_on_job_clock(const RobotTrace& trace, Clock::time_point start) {
  double offset = std::numeric_limits<double>::infinity();  // [s], job time - robot time
  for (const RobotTrace::Enc& line : trace.enc) {
    const double arrived = std::chrono::duration<double>(line.arrived - start).count();
    offset = std::min(offset, arrived - static_cast<double>(line.enc.t_ms) / 1000.0);
  }
  std::vector<TickSample> ticks;
  ticks.reserve(trace.enc.size());
  for (const RobotTrace::Enc& line : trace.enc) {
    ticks.push_back({static_cast<double>(line.enc.t_ms) / 1000.0 + offset, line.enc.left_ticks,
                     line.enc.right_ticks});
  }
  return ticks;
}

}  // namespace

IdentificationJob::IdentificationJob(RobotRegistry& registry, std::shared_ptr<Robot> robot,
                                     ExcitationOptions options)
    : RobotJob(registry, std::move(robot), kDriver, "identification"), options_(options) {
  if (const auto calibration = robot_->calibration()) prior_ = calibration->result.motor_model();
  excitation_ = make_excitation(options_, prior_, kStepSeconds);
  commands_.reserve(excitation_.size() + 64);
}

void IdentificationJob::begin() {
  // The first command now.
  robot_->begin_trace();
  start_ = Clock::now();
  timer_.expires_at(start_);
  on_tick({});
}

nlohmann::json IdentificationJob::status_json() const {
  using nlohmann::json;
  std::lock_guard lock(mutex_);
  json out = common_json();
  out["messages"] = messages_;
  out["options"] = api::excitation_options_to_json(options_);
  out["commands"] = command_count_;
  out["encoder_lines"] = encoder_lines_;
  out["pose_lines"] = pose_lines_;
  out["identification_id"] = identification_id_ ? json(identification_id_) : json(nullptr);
  out["result"] = result_;
  out["series"] = series_;
  return out;
}

nlohmann::json IdentificationJob::event_json() const {
  nlohmann::json status = status_json();
  status.erase("series");
  status.erase("result");
  return status;
}

void IdentificationJob::on_tick(boost::system::error_code ec) {
  if (!tick_continues(ec)) return;
  bool abort_now = false;
  std::string abort_reason;
  const RobotReading reading = robot_->reading();
  if (!reading.connected || reading.epoch != epoch_) {
    finish(State::kFailed, "the robot disconnected during identification");
    return;
  }
  const auto now = Clock::now();
  const double elapsed = std::chrono::duration<double>(now - start_).count();  // [s]
  const double silent = reading.last_sample
                            ? std::chrono::duration<double>(now - *reading.last_sample).count()
                            : elapsed;
  if (elapsed > kSilence && silent > kSilence) {
    finish(State::kFailed, "the robot sends no encoder counts");
    return;
  }
  // Whole steps: the excitation's, then the settling tail's.
  const std::size_t total =
      excitation_.size() + static_cast<std::size_t>(std::lround(kSettle / kStepSeconds));
  if (tick_ >= total) {
    finish(State::kFitting, "");
    return;
  }
  // After the excitation, 0 0 until the wheels have settled: still sent every step, so the
  // robot's watchdog stays fed and each is in the record.
  const std::array<int, 2> n =
      tick_ < excitation_.size() ? excitation_[tick_] : std::array<int, 2>{0, 0};
  double sent = 0.0;  // [s]
  bool delivered = false;
  {
    // An abort between its flag and its 0 0 must not be followed by this command: both
    // happen under the lock, so the robot's last command is the abort's 0 0.
    std::lock_guard lock(mutex_);
    abort_now = abort_requested_;
    abort_reason = abort_reason_;
    if (!abort_now) {
      sent = std::chrono::duration<double>(Clock::now() - start_).count();
      delivered = robot_->command(n[0], n[1]);
    }
  }
  if (abort_now) {
    finish(State::kFailed, abort_reason);
    return;
  }
  if (!delivered) {
    finish(State::kFailed, "the robot disconnected during identification");
    return;
  }
  commands_.push_back({sent, n[0], n[1]});
  ++tick_;
  {
    std::lock_guard lock(mutex_);
    progress_ = static_cast<double>(tick_) / static_cast<double>(total);
    command_count_ = commands_.size();
  }
  publish_throttled(now);
  schedule();
}

void IdentificationJob::finish(State state, const std::string& reason) {
  robot_->stop();
  timer_.cancel();
  if (state == State::kFailed) {
    robot_->take_trace();  // stops keeping lines
    end_job(state, reason);
    return;
  }
  {
    std::lock_guard lock(mutex_);
    state_ = state;
    reason_ = reason;
  }
  // The robot stays claimed while the fit runs (50 ms at most): a second job started on it
  // meanwhile would race this one to the store.
  registry_.run_blocking([self = shared_self<IdentificationJob>()] {
    try {
      self->fit();
    } catch (const std::exception& e) {  // out of memory: the job ends rather than hangs
      self->end_job(State::kFailed, std::string("the fit failed: ") + e.what());
    }
  });
}

void IdentificationJob::fit() {
  const RobotTrace trace = robot_->take_trace();
  const std::int64_t ticks_per_rev = robot_->ticks_per_rev();
  {
    std::lock_guard lock(mutex_);
    encoder_lines_ = trace.enc.size();
    pose_lines_ = trace.pose.size();
  }
  if (ticks_per_rev <= 0 || ticks_per_rev > std::numeric_limits<int>::max()) {
    fail_fit("the robot announced no encoder resolution (ticks_per_rev)", {}, nullptr, nullptr);
    return;
  }
  IdentificationRecord record;
  record.commands = commands_;
  record.speeds =
      speeds_from_ticks(ticks_on_job_clock(trace, start_), static_cast<int>(ticks_per_rev));
  IdentificationOptions options;
  options.amplitude = options_.amplitude;
  const IdentificationResult result = identify(record, options);
  const std::int64_t created_ms = unix_ms();
  nlohmann::json document = result_document(result, trace, ticks_per_rev, created_ms);
  nlohmann::json series = series_json(record.speeds, result.simulated, kSeriesPoints);
  if (!result.ok) {
    const std::string reason = result.messages.empty()
                                   ? std::string("the fit does not explain the data")
                                   : "the data do not suffice: " + result.messages.front();
    fail_fit(reason, result.messages, std::move(document), std::move(series));
    return;
  }
  save(result, trace, std::move(document), std::move(series), created_ms);
}

nlohmann::json IdentificationJob::result_document(const IdentificationResult& result,
                                                  const RobotTrace& trace,
                                                  std::int64_t ticks_per_rev,
                                                  std::int64_t created_ms) const {
  nlohmann::json document = api::identification_to_json(result, robot_->id(), created_ms);
  // With POSE lines: the wheels' radius scales (into the plant block) and the half-track.
  document["geometry"] = trace.pose.empty()
                             ? nlohmann::json(nullptr)
                             : geometry_json(trace, ticks_per_rev, robot_->reading().geometry);
  if (document["geometry"].is_object() && document["plant"].is_object()) {
    document["plant"]["wheel_radius_scale"] = document["geometry"]["wheel_radius_scale"];
  }
  return document;
}

void IdentificationJob::save(const IdentificationResult& result, const RobotTrace& trace,
                             nlohmann::json document, nlohmann::json series,
                             std::int64_t created_ms) {
  {
    std::lock_guard lock(mutex_);
    state_ = State::kSaving;
    messages_ = result.messages;
  }
  // Stored first, acknowledged after: done means it is on disk.
  const nlohmann::json meta = {{"options", api::excitation_options_to_json(options_)},
                               {"commands", commands_.size()},
                               {"encoder_lines", trace.enc.size()},
                               {"pose_lines", trace.pose.size()}};
  std::int64_t id = 0;
  try {
    if (registry_.hooks().save_identification) {
      id = registry_.hooks().save_identification(robot_->id(), document.dump(), created_ms,
                                                 meta.dump());
    }
  } catch (const std::exception& e) {
    fail_fit(std::string("the identification could not be stored: ") + e.what(), result.messages,
             std::move(document), std::move(series));
    return;
  }
  document["id"] = id;
  robot_->set_identification(RobotIdentification{id, created_ms, document});
  end_job(State::kDone, "", [&] {
    identification_id_ = id;
    result_ = std::move(document);
    series_ = std::move(series);
  });
}

void IdentificationJob::fail_fit(const std::string& reason, std::vector<std::string> messages,
                                 nlohmann::json result, nlohmann::json series) {
  end_job(State::kFailed, reason, [&] {
    messages_ = std::move(messages);
    result_ = std::move(result);
    series_ = std::move(series);
  });
}

}  // namespace ddrive::robot
