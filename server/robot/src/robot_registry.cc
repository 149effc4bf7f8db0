#include "ddrive/robot/robot_registry.h"

#include <boost/asio/post.hpp>

#include "ddrive/api/problem.h"
#include "ddrive/robot/calibration_job.h"
#include "ddrive/robot/identification_job.h"
#include "ddrive/threads/priority.h"

namespace ddrive::robot {

RobotRegistry::RobotRegistry(boost::asio::io_context& ioc, RegistryHooks hooks)
    : ioc_(ioc), hooks_(std::move(hooks)), heartbeat_(ioc) {
  beat();
  // The blocking thread writes SQLite (run records of thousands of frames at a run's end);
  // niced, it yields the cores to the control steps and the streams instead of delaying them.
  boost::asio::post(blocking_, [] { static_cast<void>(threads::lower_this_threads_priority()); });
}

RobotRegistry::~RobotRegistry() { blocking_.join(); }

void RobotRegistry::beat() {
  heard_->store(Clock::now().time_since_epoch().count(), std::memory_order_relaxed);
  heartbeat_.expires_after(kHeartbeat);
  heartbeat_.async_wait([this](const boost::system::error_code& ec) {
    if (!ec) beat();  // aborted: the registry is going, `this` with it
  });
}

std::shared_ptr<Robot> RobotRegistry::make_robot(const std::string& id) const {
  auto robot = std::make_shared<Robot>(id);
  robot->set_heard(heard_);
  return robot;
}

Admission RobotRegistry::attach(const api::HelloMessage& hello, std::shared_ptr<RobotLink> link,
                                std::string_view nonce) {
  std::shared_ptr<Robot> robot;
  {
    std::lock_guard lock(mutex_);
    // The credentials first: a connection without them learns nothing, not even whether the
    // id is connected, and leaves no robot behind.
    const AuthVerdict verdict = auth_.check(hello, nonce, link->transport());
    if (verdict.refusal) {
      refuse(*link, hello.robot_id, *verdict.refusal);
      return {nullptr, verdict.refusal};
    }
    auto it = robots_.find(hello.robot_id);
    if (it == robots_.end()) {
      it = robots_.emplace(hello.robot_id, make_robot(hello.robot_id)).first;
    }
    robot = it->second;
    // Checked and attached under the registry's lock, so two links racing for one id
    // cannot both win.
    if (robot->connected()) return {nullptr, std::nullopt};
    robot->attach(std::move(link), hello, verdict.authenticated);
  }
  if (hooks_.robot_seen) {
    run_blocking([this, robot] { hooks_.robot_seen(*robot); });
  }
  emit("robot_connected", robot->id(),
       {{"transport", robot->transport()}, {"authenticated", robot->authenticated()}});
  return {robot, std::nullopt};
}

void RobotRegistry::refuse(const RobotLink& link, const std::string& robot_id,
                           AuthRefusal refusal) {
  const std::string peer = link.peer();
  const bool limited = auth_.refuse(peer_address(link.transport(), peer), refusal);
  if (hooks_.auth_refused) {
    try {
      hooks_.auth_refused(peer, robot_id, refusal, limited);
    } catch (...) {  // a log line lost is not worth failing the refusal
    }
  }
}

void RobotRegistry::set_key(const std::string& id, Bytes key) {
  std::lock_guard lock(mutex_);
  auth_.set_key(id, std::move(key));
  auto it = robots_.find(id);
  if (it == robots_.end()) it = robots_.emplace(id, make_robot(id)).first;
  // Whatever the link proved, it was not this key.
  it->second->disconnect();
}

bool RobotRegistry::revoke_key(std::string_view id) {
  std::lock_guard lock(mutex_);
  if (!auth_.remove_key(id)) return false;
  if (const auto it = robots_.find(id); it != robots_.end()) it->second->disconnect();
  return true;
}

void RobotRegistry::detach(const std::shared_ptr<Robot>& robot, const RobotLink* link) {
  robot->detach(link);
  // The last-seen time, for the robots view after a restart.
  if (hooks_.robot_seen) {
    run_blocking([this, robot] { hooks_.robot_seen(*robot); });
  }
  emit("robot_disconnected", robot->id());
}

std::shared_ptr<Robot> RobotRegistry::find(std::string_view id) const {
  std::lock_guard lock(mutex_);
  const auto it = robots_.find(id);
  return it == robots_.end() ? nullptr : it->second;
}

std::vector<std::shared_ptr<Robot>> RobotRegistry::robots() const {
  std::lock_guard lock(mutex_);
  std::vector<std::shared_ptr<Robot>> out;
  out.reserve(robots_.size());
  for (const auto& [id, robot] : robots_) out.push_back(robot);
  return out;
}

void RobotRegistry::restore(const std::string& id, const std::string& transport,
                            std::int64_t ticks_per_rev, std::optional<RobotGeometry> geometry,
                            std::int64_t last_seen_ms,
                            std::optional<RobotCalibration> calibration) {
  std::lock_guard lock(mutex_);
  auto it = robots_.find(id);
  if (it == robots_.end()) it = robots_.emplace(id, make_robot(id)).first;
  it->second->restore(transport, ticks_per_rev, geometry, last_seen_ms);
  if (calibration && !it->second->calibration()) it->second->set_calibration(*calibration);
}

bool RobotRegistry::forget(std::string_view id) {
  std::lock_guard lock(mutex_);
  const auto it = robots_.find(id);
  if (it == robots_.end() || it->second->connected() || it->second->driver()) return false;
  robots_.erase(it);
  auth_.remove_key(id);
  return true;
}

std::shared_ptr<Robot> RobotRegistry::claim_for_job(std::string_view id, const char* driver,
                                                    const char* already_running) {
  const auto it = robots_.find(id);
  if (it == robots_.end()) throw api::ApiError(404, "no robot '" + std::string(id) + "'");
  const auto& robot = it->second;
  if (latched_) throw api::ApiError(409, "the software stop is engaged");
  if (!robot->connected()) throw api::ApiError(409, "the robot is not connected");
  if (!robot->claim(driver)) {
    const auto current = robot->driver().value_or("another driver");
    throw api::ApiError(409, current == driver ? already_running
                             : current == CalibrationJob::kDriver
                                 ? "a calibration is running"
                                 : "the robot is driven by " + current);
  }
  return robot;
}

template <class Job, class Options>
std::shared_ptr<Job> RobotRegistry::start_job(JobMap<Job>& jobs, std::string_view id,
                                              const Options& options, const char* already_running) {
  std::lock_guard lock(mutex_);
  auto job =
      std::make_shared<Job>(*this, claim_for_job(id, Job::kDriver, already_running), options);
  jobs[std::string(id)] = job;
  job->start();
  return job;
}

template <class Job>
std::shared_ptr<Job> RobotRegistry::find_job(const JobMap<Job>& jobs, std::string_view id) const {
  std::lock_guard lock(mutex_);
  const auto it = jobs.find(id);
  return it == jobs.end() ? nullptr : it->second;
}

std::shared_ptr<CalibrationJob> RobotRegistry::start_calibration(
    std::string_view id, const CalibrationOptions& options) {
  return start_job(calibration_jobs_, id, options, "a calibration is already running");
}

std::shared_ptr<CalibrationJob> RobotRegistry::calibration_job(std::string_view id) const {
  return find_job(calibration_jobs_, id);
}

std::shared_ptr<IdentificationJob> RobotRegistry::start_identification(
    std::string_view id, const ExcitationOptions& options) {
  return start_job(identification_jobs_, id, options, "an identification is already running");
}

std::shared_ptr<IdentificationJob> RobotRegistry::identification_job(std::string_view id) const {
  return find_job(identification_jobs_, id);
}

void RobotRegistry::run_blocking(std::function<void()> work) {
  boost::asio::post(blocking_, [work = std::move(work)] {
    try {
      work();
    } catch (...) {  // a failed write is reported by the work itself where it matters
    }
  });
}

void RobotRegistry::stop_all(const std::string& reason) {
  std::vector<std::shared_ptr<Robot>> all;
  std::vector<std::shared_ptr<RobotJob>> jobs;
  {
    std::lock_guard lock(mutex_);
    for (const auto& [id, robot] : robots_) all.push_back(robot);
    for (const auto& [id, job] : calibration_jobs_) jobs.push_back(job);
    for (const auto& [id, job] : identification_jobs_) jobs.push_back(job);
  }
  for (const auto& robot : all) robot->stop();
  for (const auto& job : jobs) job->abort(reason);
}

void RobotRegistry::set_latched(bool latched) {
  {
    std::lock_guard lock(mutex_);
    latched_ = latched;
  }
  if (latched) stop_all("stopped by the software stop");
}

bool RobotRegistry::latched() const {
  std::lock_guard lock(mutex_);
  return latched_;
}

void RobotRegistry::emit(const std::string& event, const std::string& robot_id,
                         nlohmann::json extra) {
  if (!hooks_.event) return;
  try {
    nlohmann::json message = {{"type", "event"}, {"event", event}};
    if (!robot_id.empty()) message["robot"] = robot_id;
    for (auto& [key, value] : extra.items()) message[key] = std::move(value);
    hooks_.event(message.dump());
  } catch (...) {  // an event lost is not worth failing the caller
  }
}

}  // namespace ddrive::robot
