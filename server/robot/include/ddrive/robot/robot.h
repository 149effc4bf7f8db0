// One robot the bridge knows: connected or not, its link, odometry, calibration and
// identification, and the one driver (a session, a calibration or an identification) allowed
// to command it. Thread-safe.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "ddrive/api/registry.h"
#include "ddrive/api/robot_protocol.h"
#include "ddrive/core/calibration.h"
#include "ddrive/robot/link_clock.h"
#include "ddrive/robot/odometry.h"
#include "ddrive/robot/robot_link.h"

namespace ddrive::robot {

using Clock = std::chrono::steady_clock;

struct RobotCalibration {
  std::int64_t id = 0;          // in the store, 0 when not stored
  std::int64_t created_ms = 0;  // [ms since the Unix epoch]
  CalibrationResult result;
};

// The identification in use: the document GET /api/v1/robots/{id}/identification answers
// (api::identification_to_json with "id"), whose plant block "plant": {"robot": ID} resolves to.
struct RobotIdentification {
  std::int64_t id = 0;          // in the store
  std::int64_t created_ms = 0;  // [ms since the Unix epoch]
  nlohmann::json document;
};

// What a driver reads each control step.
struct RobotReading {
  bool connected = false;
  std::uint64_t epoch = 0;  // connections so far; a change means the link dropped meanwhile
  Pose pose;
  WheelSpeeds speeds;  // [rad/s], measured
  // When the last ENC or POSE left the robot, on this clock: its t_ms through the least
  // delay seen on this link (a line read late, behind others in the socket, is as old as it
  // says, not as fresh as its reading).
  std::optional<Clock::time_point> last_sample;
  // When the bridge's threads last ran (its heartbeat), if the robot has a bridge: silence
  // after it is the bridge's, not the robot's.
  std::optional<Clock::time_point> heard;
  RobotGeometry geometry;
  double radians_per_tick = 0.0;
  std::optional<api::EncMessage> last_enc;
};

// Every ENC and POSE line a robot sent while traced, each with the time it arrived here.
struct RobotTrace {
  struct Enc {
    Clock::time_point arrived;
    api::EncMessage enc;
  };
  struct Pose {
    Clock::time_point arrived;
    api::PoseMessage pose;
  };
  static constexpr std::size_t kMaxLines = 1'000'000;  // per kind: 120 s at 1 kHz is 120,000
  std::vector<Enc> enc;
  std::vector<Pose> pose;
};

class Robot {
 public:
  explicit Robot(std::string id);

  const std::string& id() const { return id_; }

  // --- the link side -------------------------------------------------------------------
  // A connection said HELLO: the robot gets "CMD <seq> 0 0" before anything else.
  // `authenticated`: the HELLO answered the link's challenge with the robot's key.
  void attach(std::shared_ptr<RobotLink> link, const api::HelloMessage& hello, bool authenticated);
  // The link is gone (if it is still this robot's link).
  void detach(const RobotLink* link);
  // Drops the link from the bridge's side: "CMD <seq> 0 0" is the last line it is sent, then
  // it closes; the robot is not connected from this call on. False if it was not connected.
  bool disconnect() noexcept;
  void on_enc(const api::EncMessage& enc);
  void on_pose(const api::PoseMessage& pose);
  void on_line();  // any line, for the line rate and last seen

  // --- the driver side -----------------------------------------------------------------
  // Sends CMD with the next seq; false when not connected. Never throws.
  bool command(int left, int right) noexcept;
  bool stop() noexcept { return command(0, 0); }
  // One driver at a time: "session" (a bound session's plant) or "calibration". False if any
  // driver holds it. Which session drives it is the session registry's to say (robot_json()).
  bool claim(const std::string& driver);
  void release(const std::string& driver);
  std::optional<std::string> driver() const;
  void set_pose(const Pose& pose);
  RobotReading reading() const;
  // [bytes] the robot sent that wait in its link, not read yet (RobotLink::unread()): a robot
  // with bytes waiting is not silent, whatever its last line's age. 0 when not connected.
  std::size_t unread() const noexcept;
  // Keeps every ENC and POSE line from now on (an identification records them all, not the
  // last one each step); take_trace() hands them over and stops keeping them.
  void begin_trace();
  RobotTrace take_trace();
  // The heartbeat of the bridge that reads this robot's links (RobotRegistry::kHeartbeat).
  void set_heard(std::shared_ptr<const std::atomic<Clock::rep>> heard);

  // --- state ---------------------------------------------------------------------------
  bool connected() const;
  // Connected over a link that proved the robot's key.
  bool authenticated() const;
  std::optional<RobotCalibration> calibration() const;
  void set_calibration(const RobotCalibration& calibration);
  std::optional<RobotIdentification> identification() const;
  void set_identification(const RobotIdentification& identification);
  // What the store restored: known from a previous run, not connected yet.
  void restore(const std::string& transport, std::int64_t ticks_per_rev,
               std::optional<RobotGeometry> geometry, std::int64_t last_seen_ms);
  std::string transport() const;
  std::int64_t ticks_per_rev() const;
  std::optional<RobotGeometry> announced_geometry() const;
  std::int64_t first_seen_ms() const;
  std::int64_t last_seen_ms() const;

  // What the fleet summary shows of the link: connected, command latency, line rate.
  api::LinkFigures link_figures() const;

  // The REST shape (Robot in api/openapi.yaml): {"id","transport","connected","authenticated",
  // "peer","last_seen","ticks_per_rev","geometry","link":{...},"calibration":{...}|null,
  // "driver","session","pose","wheel_speeds"}; "session" is null here, robot_json() fills it in
  // ("has_key" too).
  nlohmann::json status_json() const;

 private:
  const std::string id_;
  mutable std::mutex mutex_;
  // Weak: the link lives by its own pending reads and writes (and holds this robot), so a
  // strong pointer here would make a cycle that outlives the io_context at shutdown.
  std::weak_ptr<RobotLink> link_;
  std::string transport_ = "tcp";
  std::string peer_;
  bool authenticated_ = false;  // of the current link
  std::int64_t ticks_per_rev_ = 0;
  std::optional<RobotGeometry> announced_geometry_;
  Odometry odometry_{1, RobotGeometry{}};
  std::uint64_t epoch_ = 0;
  std::uint32_t next_seq_ = 0;
  std::optional<Clock::time_point> last_sample_;
  LinkClock link_clock_;  // when each line was sent, from its stamp
  std::int64_t first_seen_ms_ = 0;
  std::int64_t last_seen_ms_ = 0;
  std::optional<std::string> driver_;
  std::optional<RobotCalibration> calibration_;
  std::optional<RobotIdentification> identification_;
  bool external_pose_ = false;
  std::optional<RobotTrace> trace_;
  std::shared_ptr<const std::atomic<Clock::rep>> heard_;

  // Command latency: CMD written -> an ENC that says the robot applied it.
  std::array<Clock::time_point, 64> sent_at_{};
  std::optional<std::uint32_t> last_acked_;
  double latency_ms_ = -1.0;  // exponentially weighted mean, -1 until measured
  double max_latency_ms_ = 0.0;
  // Line rate over one-second windows.
  Clock::time_point window_start_{};
  std::uint64_t window_lines_ = 0;
  double line_rate_ = 0.0;  // [lines/s]
};

std::int64_t unix_ms();

}  // namespace ddrive::robot
