// What the handlers need from the session registry. The server implements it with Asio timers
// and strands (server/session_manager.h); tests and the fuzzer use small fakes. Keeping it
// abstract keeps api/ free of any transport or event loop.
#pragma once

#include <cstddef>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "ddrive/core/config.h"
#include "ddrive/core/controller.h"

namespace ddrive::api {

// created -> running <-> paused -> finished | stopped | faulted; reset -> created.
enum class SessionState { kCreated, kRunning, kPaused, kFinished, kStopped, kFaulted };
std::string_view state_name(SessionState state);
bool is_terminal(SessionState state);

// Times real time: 1, 2 or 10; 0 means as fast as possible ("max").
struct Rate {
  int factor = 1;
  bool is_max() const { return factor == 0; }
  friend bool operator==(Rate, Rate) = default;
};
// @throws ApiError 422 at `pointer` unless the value is 1, 2, 10 or "max".
Rate rate_from_json(const nlohmann::json& value, const std::string& pointer);
void append_rate_json(std::string& out, Rate rate);

enum class Command { kStart, kPause, kStop, kReset };

// The link of a robot-bound session's robot, as a supervisor watches it.
struct LinkFigures {
  bool connected = false;
  std::optional<double> command_latency_ms;  // [ms] CMD sent -> ENC applied, mean; none yet
  double line_rate = 0.0;                    // [lines/s] received from the robot
};

// The figures of the latest frame that the fleet stream's map view sends (api/stream_codec.h).
struct LatestPose {
  double t = 0.0;      // [s] the frame's time
  Pose pose;           // [m, m, rad] the frame's x, y, theta: the pose the tracker measured
  double error = 0.0;  // [m] the frame's error
  std::optional<double> twin_error;  // [m] the frame's, when the session runs a twin
};

// A consistent view of one session, taken under the session's lock. The JSON pieces are
// shared, immutable buffers the session made once (the config when it changed, the frame
// when it was stepped), so a view costs a few reference counts.
struct SessionSnapshot {
  std::string id;
  SessionState state = SessionState::kCreated;
  Rate rate;
  Mode mode = Mode::kTrajectory;
  std::string_view plant = "ideal";  // "ideal", "constrained" or "robot"
  std::optional<std::string> robot;  // the bound robot's id
  long step = 0;                     // frames recorded
  long total_steps = 0;
  StopReason stop_reason = StopReason::kNone;
  std::optional<std::string> fault;  // what faulted the run, when stop_reason is kFault
  // Shares of the steps with a wheel command capped at +-255: over the run so far, and over
  // the last kRecentSteps steps (fewer at the start of a run); 0 without steps.
  double saturated_fraction = 0.0;
  double saturated_recent = 0.0;
  std::optional<LinkFigures> link;                  // for a robot-bound session
  std::shared_ptr<const std::string> config_json;   // encode_config(), compact
  std::shared_ptr<const std::string> frame_holder;  // keeps frame_json alive
  std::string_view frame_json;                      // the latest frame, empty when none
  std::optional<LatestPose> latest;                 // of frame_json, none when it is empty
  std::shared_ptr<const std::string> metrics_json;  // when asked for, else null
  // feasibility_to_json() of the config, made with config_json; null when not known.
  std::shared_ptr<const std::string> feasibility_json;
};

class SessionRegistry {
 public:
  virtual ~SessionRegistry() = default;

  // @throws ApiError 429 when the registry is full, 422 for a run longer than allowed.
  virtual SessionSnapshot create(const RunConfig& config) = 0;
  // Oldest first.
  virtual std::vector<SessionSnapshot> list() = 0;
  // @throws ApiError 404 for an unknown id.
  virtual SessionSnapshot get(std::string_view id, bool with_metrics) = 0;
  // A JSON merge patch of the config. @throws ApiError 404, 409; ConfigError (422).
  virtual SessionSnapshot patch(std::string_view id, const nlohmann::json& patch) = 0;
  // @throws ApiError 404.
  virtual void remove(std::string_view id) = 0;
  // @throws ApiError 404, or 409 for a command the state does not allow.
  virtual SessionSnapshot control(std::string_view id, Command command, Rate rate) = 0;
  // Binds to a robot (or unbinds with nothing). @throws ApiError 404, 409, 422.
  virtual SessionSnapshot bind(std::string_view id, const std::optional<std::string>& robot) = 0;
  // Frames with from <= step < to (a copy). @throws ApiError 404.
  virtual std::vector<Frame> frames(std::string_view id, long from, long to) = 0;
  virtual std::size_t size() = 0;

  // The software stop latch: engaging stops every running or paused session and refuses
  // starts until released. Returns the number of sessions it stopped.
  virtual bool estop_engaged() = 0;
  virtual int set_estop(bool engaged) = 0;
};

// How many of the latest steps `saturated_recent` covers (1 s at Ts = 0.05 s).
inline constexpr int kRecentSteps = 20;

// Session JSON, assembled from a snapshot's pieces (the schemas of api/openapi.yaml).
// {"id","state","rate","step","stop_reason","fault","mode","plant","robot","total_steps",
//  "saturated_fraction","saturated_recent","link","frame"}
void append_summary_json(std::string& out, const SessionSnapshot& session);
// The summary with "config", "feasibility" and "metrics" (when the snapshot has them).
void append_session_json(std::string& out, const SessionSnapshot& session);
// The state's members, "id","state","rate","step","stop_reason","fault" (no braces): the
// summary's first and the state message's (stream_codec.h).
void append_state_members(std::string& out, const SessionSnapshot& session);

}  // namespace ddrive::api
