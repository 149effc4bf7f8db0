// Every robot the bridge knows, by id: the links attach to it, sessions and calibrations
// claim it, the REST routes read it. Thread-safe.
#pragma once

#include <atomic>
#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/thread_pool.hpp>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "ddrive/core/calibration.h"
#include "ddrive/core/identification.h"
#include "ddrive/robot/robot.h"
#include "ddrive/robot/robot_auth.h"

namespace ddrive::robot {

class CalibrationJob;
class IdentificationJob;
class RobotJob;

// What the registry tells the rest of the server; every hook is optional.
struct RegistryHooks {
  // A robot said HELLO (persist it). Runs on the blocking pool.
  std::function<void(const Robot& robot)> robot_seen;
  // A calibration finished: store it and return its id; it is acknowledged (the job reports
  // done) only after this returns. Throwing fails the job and keeps the previous calibration.
  // Runs on the blocking pool.
  std::function<std::int64_t(const std::string& robot_id, const CalibrationResult& result,
                             std::int64_t created_ms, const std::string& meta_json)>
      save_calibration;
  // An identification finished with data that suffice: store its document (JSON text, as
  // GET .../identification answers it) and return its id; the job reports done only after
  // this returns. Throwing fails the job and keeps the previous identification. Runs on the
  // blocking pool.
  std::function<std::int64_t(const std::string& robot_id, const std::string& document_json,
                             std::int64_t created_ms, const std::string& meta_json)>
      save_identification;
  // A fleet event as a JSON message: {"type":"event","event":NAME,"robot":ID,...}.
  std::function<void(const std::string& message)> event;
  // A connection was refused for its credentials (log it: never with a key or an answer).
  // `robot_id` is what the connection claimed, "-" when it did not get that far; `limited`
  // tells that this failure used up its address's budget.
  std::function<void(const std::string& peer, const std::string& robot_id, AuthRefusal refusal,
                     bool limited)>
      auth_refused;
};

// What became of a HELLO: the robot, now attached to the link; or a refusal for the
// credentials (the link answers "ERR auth"); or neither, when a connected robot already has
// the id (the link closes without a word).
struct Admission {
  std::shared_ptr<Robot> robot;
  std::optional<AuthRefusal> refusal;
};

class RobotRegistry {
 public:
  RobotRegistry(boost::asio::io_context& ioc, RegistryHooks hooks);
  ~RobotRegistry();

  boost::asio::io_context& io_context() { return ioc_; }

  // A link said HELLO in answer to its challenge `nonce`: checked against the keys and the
  // policy (auth()), then against the connected robots, and attached, in one step under the
  // registry's lock, so that a key changed meanwhile cannot be missed. A refusal for the
  // credentials is counted and reported (hooks().auth_refused) here.
  Admission attach(const api::HelloMessage& hello, std::shared_ptr<RobotLink> link,
                   std::string_view nonce);
  void detach(const std::shared_ptr<Robot>& robot, const RobotLink* link);
  void count_refused() { ++refused_; }
  // A refusal the link decided itself (a rate-limited address, a malformed answer): counted
  // and reported like those of attach().
  void refuse(const RobotLink& link, const std::string& robot_id, AuthRefusal refusal);

  // The keys and the policy. Change keys through set_key() and revoke_key() below, which also
  // drop the robots connected without the new key.
  RobotAuth& auth() { return auth_; }
  const RobotAuth& auth() const { return auth_; }
  // Enrolls `id` with `key` (a robot not known yet becomes known). A robot connected with any
  // other credential (none, or the key this one replaces) is sent 0 0 and dropped.
  void set_key(const std::string& id, Bytes key);
  // Revokes the key of `id`; the robot connected with it is sent 0 0 and dropped. False when
  // `id` has no key.
  bool revoke_key(std::string_view id);

  std::shared_ptr<Robot> find(std::string_view id) const;
  std::vector<std::shared_ptr<Robot>> robots() const;  // by id
  // Known from the store, not connected yet.
  void restore(const std::string& id, const std::string& transport, std::int64_t ticks_per_rev,
               std::optional<RobotGeometry> geometry, std::int64_t last_seen_ms,
               std::optional<RobotCalibration> calibration);
  // Forgets a robot that is not connected and not driven, with its key. False otherwise.
  bool forget(std::string_view id);

  // Calibration jobs, one per robot at a time.
  // @throws api::ApiError 404 (unknown robot), 409 (not connected, driven, latched, running).
  std::shared_ptr<CalibrationJob> start_calibration(std::string_view id,
                                                    const CalibrationOptions& options);
  std::shared_ptr<CalibrationJob> calibration_job(std::string_view id) const;
  // Identification jobs, one per robot at a time, as calibrations.
  // @throws api::ApiError 404 (unknown robot), 409 (not connected, driven, latched, running).
  std::shared_ptr<IdentificationJob> start_identification(std::string_view id,
                                                          const ExcitationOptions& options);
  std::shared_ptr<IdentificationJob> identification_job(std::string_view id) const;
  // Runs `work` off the I/O threads (database writes), then `done` on the io_context.
  void run_blocking(std::function<void()> work);

  // The software stop: every robot gets 0 0 now, calibrations and identifications end; while
  // latched nothing new may start. Releasing starts nothing.
  void stop_all(const std::string& reason);
  void set_latched(bool latched);
  bool latched() const;
  std::uint64_t refused() const { return refused_; }

  // Every kHeartbeat the bridge's io_context stamps the time (Robot::reading().heard): a
  // robot's silence counts only while the threads that read its link were running.
  static constexpr std::chrono::milliseconds kHeartbeat{20};

  // The fleet event hook, for the links and jobs.
  void emit(const std::string& event, const std::string& robot_id,
            nlohmann::json extra = nlohmann::json::object());
  const RegistryHooks& hooks() const { return hooks_; }

 private:
  template <class Job>
  using JobMap = std::map<std::string, std::shared_ptr<Job>, std::less<>>;
  // Under mutex_: the robot `id`, claimed for `driver`.
  // @throws api::ApiError 404 (unknown robot), 409 (latched, not connected, driven: by
  // `driver` itself, `already_running`).
  std::shared_ptr<Robot> claim_for_job(std::string_view id, const char* driver,
                                       const char* already_running);
  // A job of `Job` on the claimed robot, started and kept as the robot's latest in `jobs`.
  template <class Job, class Options>
  std::shared_ptr<Job> start_job(JobMap<Job>& jobs, std::string_view id, const Options& options,
                                 const char* already_running);
  template <class Job>
  std::shared_ptr<Job> find_job(const JobMap<Job>& jobs, std::string_view id) const;

  // A robot known from now on, with the bridge's heartbeat.
  std::shared_ptr<Robot> make_robot(const std::string& id) const;
  void beat();

  boost::asio::io_context& ioc_;
  RegistryHooks hooks_;
  // [Clock ticks since its epoch]; shared with the robots, which may outlive the registry.
  std::shared_ptr<std::atomic<Clock::rep>> heard_ =
      std::make_shared<std::atomic<Clock::rep>>(Clock::now().time_since_epoch().count());
  boost::asio::steady_timer heartbeat_;
  boost::asio::thread_pool blocking_{1};
  mutable std::mutex mutex_;
  std::map<std::string, std::shared_ptr<Robot>, std::less<>> robots_;
  JobMap<CalibrationJob> calibration_jobs_;  // each robot's latest
  JobMap<IdentificationJob> identification_jobs_;
  bool latched_ = false;
  std::atomic<std::uint64_t> refused_{0};
  RobotAuth auth_;
};

}  // namespace ddrive::robot
