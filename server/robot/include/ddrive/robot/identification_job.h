// Identifies a robot through its link: drives core's excitation (make_excitation, the one
// ddrive-sim identify --plant drives) on both wheels, one command every kPeriod, records every
// CMD as it leaves and every ENC and POSE line with the robot's own timestamps, then fits the
// wheels' motor map, time constants and the dead time with core's identify(), and with POSE
// lines each wheel's radius scale and the effective half-track (the result's "geometry"). A
// result whose data suffice is stored before the job reports done; one whose data do not is
// reported failed with the fit's messages and stored as nothing. A disconnect, the software
// stop or an abort ends it with a reason, the robot gets 0 0 and the previous identification
// stays in use.
//
// The robot's clock is mapped onto this one by the least (arrival - robot time) over the ENC
// lines: the fastest line's link delay is taken as none, so the dead time fitted is the one
// from a command leaving the server to the wheels' response (the link and the driver).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ddrive/core/identification.h"
#include "ddrive/robot/robot.h"
#include "ddrive/robot/robot_job.h"

namespace ddrive::robot {

// Its states: running, fitting, saving, then done or failed. Its step is kPeriod.
class IdentificationJob final : public RobotJob {
 public:
  static constexpr const char* kDriver = "identification";
  // [s] recorded after the excitation's last command, at 0 0: the lag's tail of the last step.
  static constexpr double kSettle = 0.5;
  // [s] of encoder silence while running that fails the job.
  static constexpr double kSilence = 2.0;

  // The robot must already be claimed for kDriver. The excitation's levels start from the
  // robot's calibration when it has one, else from the report's motor map.
  IdentificationJob(RobotRegistry& registry, std::shared_ptr<Robot> robot,
                    ExcitationOptions options);

  // abort() ends the job while it drives; once fitting, the robot is no longer driven and
  // the fit runs to its end.

  // {"robot", "state", "progress", "started", "finished", "reason", "messages", "options",
  //  "commands", "encoder_lines", "pose_lines", "identification_id", "result", "series"}:
  // "result" is the fit (identification_to_json) once made, "series" the measured and
  // simulated wheel speeds at most kSeriesPoints of them, for a plot.
  nlohmann::json status_json() const override;

  static constexpr std::size_t kSeriesPoints = 400;

 private:
  void begin() override;
  void on_tick(boost::system::error_code ec) override;
  // Ends the driving: kFailed with `reason`, or kFitting (the fit and the store follow).
  void finish(State state, const std::string& reason) override;
  // The status without "series" and "result": the plot's data are for GET, not for every
  // fleet client.
  nlohmann::json event_json() const override;
  // On the registry's blocking worker: the trace's fit, then save() or fail_fit().
  void fit();
  // identification_to_json of `result`, with POSE lines in `trace` its "geometry" and the
  // wheels' radius scales in its plant block.
  nlohmann::json result_document(const IdentificationResult& result, const RobotTrace& trace,
                                 std::int64_t ticks_per_rev, std::int64_t created_ms) const;
  // Stores a fit whose data suffice, then ends the job done (or failed, when the store throws).
  void save(const IdentificationResult& result, const RobotTrace& trace, nlohmann::json document,
            nlohmann::json series, std::int64_t created_ms);
  // Ends the job failed with the fit's messages, document and series (null before a fit).
  void fail_fit(const std::string& reason, std::vector<std::string> messages, nlohmann::json result,
                nlohmann::json series);

  ExcitationOptions options_;
  MotorModel prior_;
  std::vector<std::array<int, 2>> excitation_;
  Clock::time_point start_{};
  std::size_t tick_ = 0;
  std::vector<IdentificationCommand> commands_;  // as they left, on the job's clock [s]

  // Under mutex_, with the shared status.
  std::vector<std::string> messages_;
  std::int64_t identification_id_ = 0;
  std::size_t command_count_ = 0;
  std::size_t encoder_lines_ = 0;
  std::size_t pose_lines_ = 0;
  nlohmann::json result_;  // null until fitted
  nlohmann::json series_;  // null until fitted
};

}  // namespace ddrive::robot
