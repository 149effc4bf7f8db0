// ddrive's runs in the formats robotics tools read: the channels of a run (topics, schemas,
// JSON payloads), shared by the MCAP files (RunMcap) and the live Foxglove connection.
//
// Channels, JSON-encoded with `jsonschema` schemas; every time is the run's time t [s] as
// nanoseconds (log time, publish time and the payloads' timestamps):
//   /ddrive/pose       foxglove.PoseInFrame  the pose the controller saw (x, y, theta)
//   /ddrive/pose_true  foxglove.PoseInFrame  the true pose, on the realistic plant only
//   /ddrive/reference  foxglove.PoseInFrame  (x_ref, y_ref, theta_ref)
//   /ddrive/frame      ddrive.Frame          the whole frame, as the REST API writes it
//   /ddrive/scene      foxglove.SceneUpdate  the reference curve, or the waypoints' polyline
//                                            with a disc of the reach tolerance at each
//   /ddrive/log        foxglove.Log          the run's events and faults
// Poses are in the frame "world": the run's x, y plane at z = 0, the heading a rotation about z.
// The run's config (encode_config) is the metadata record "ddrive.config", key "config".
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "ddrive/api/mcap_writer.h"
#include "ddrive/core/config.h"
#include "ddrive/core/frame.h"

namespace ddrive::api {

enum class RunTopic : std::uint8_t { kPose, kPoseTrue, kReference, kFrame, kScene, kLog };
inline constexpr std::size_t kRunTopicCount = 6;

struct RunTopicInfo {
  RunTopic topic;
  std::string_view name;         // "pose": the topic is /ddrive/pose, or /sessions/{id}/pose live
  std::string_view schema_name;  // "foxglove.PoseInFrame"
  std::string_view schema;       // its JSON Schema
};
std::span<const RunTopicInfo, kRunTopicCount> run_topics();
const RunTopicInfo& run_topic(RunTopic topic);

// The frame every pose is in.
inline constexpr std::string_view kWorldFrame = "world";

// [s] -> [ns], rounded; negative or non-finite times are 0.
std::uint64_t run_time_ns(double t);

// foxglove.PoseInFrame at time t [s] of the pose (x, y [m], heading theta [rad]).
void append_pose_in_frame(std::string& out, double t, double x, double y, double theta);

// foxglove.SceneUpdate at time t [s] of what the run follows: in trajectory mode the reference
// curve (its x(tau), y(tau) over tau in [0, duration], at most 512 segments) or, for a
// constant point, that point's tolerance disc; in path mode the polyline from the waypoints
// with a disc of radius `tolerance` at each.
void append_scene_update(std::string& out, const RunConfig& config, double t);

// foxglove.Log levels.
enum class LogLevel : int { kInfo = 2, kWarning = 3, kError = 4 };
// foxglove.Log at time t [s], from `name` (the process or node: "ddrive").
void append_log(std::string& out, double t, LogLevel level, std::string_view message);

// How a run ended, for its last log message.
struct RunEnd {
  std::string_view state;  // "finished", "stopped", "faulted", or "" (still running)
  StopReason stop_reason = StopReason::kNone;
  std::optional<std::string> fault;  // the fault's reason, when faulted
};

// One event of the run, as the log channel says it.
struct RunEvent {
  double t = 0.0;  // [s]
  LogLevel level = LogLevel::kInfo;
  std::string message;
};

// Finds a run's events in its frames, as they come: "run started" at the first frame, and
// "waypoint N reached" when the tracked waypoint moves on.
class RunEventFinder {
 public:
  // `started`: the run began before the first frame this finder sees (a live feed joining a
  // run midway): no "run started" then.
  explicit RunEventFinder(bool started = false) : started_(started) {}

  std::optional<RunEvent> on_frame(const Frame& frame);
  // The end's event at time t [s] (the last frame's): none while the run is still going.
  static std::optional<RunEvent> on_end(const RunEnd& end, double t);

 private:
  bool started_ = false;
  bool seen_ = false;  // a frame has been seen
  int waypoint_ = -1;
};

// A run written as an MCAP file, frame by frame: the header, the schemas and channels, the
// config's metadata and the scene first; then each frame's messages (pose, pose_true when the
// frame has one, reference, frame, and a log message for an event); finish() adds the end's
// log message and closes the file. take_bytes() may be called at any time to stream it out.
class RunMcap {
 public:
  // `config_json`: the config as stored (encode_config's text). `metadata`: more entries for
  // the "ddrive.run" metadata record (id, session, plant, ...).
  RunMcap(const RunConfig& config, std::string_view config_json,
          const mcap::KeyValues& metadata = {}, mcap::WriterOptions options = {});

  void add(const Frame& frame);
  void finish(const RunEnd& end);

  std::string take_bytes() { return writer_.take_bytes(); }
  std::size_t pending_bytes() const { return writer_.pending_bytes(); }
  const mcap::Writer& writer() const { return writer_; }
  long frames() const { return frames_; }

  // The channel id of a topic in the files RunMcap writes (1 + its index).
  static std::uint16_t channel_id(RunTopic topic) {
    return static_cast<std::uint16_t>(static_cast<int>(topic) + 1);
  }

 private:
  void log(const RunEvent& event);

  mcap::Writer writer_;
  RunEventFinder events_;
  std::array<std::uint32_t, kRunTopicCount> sequence_{};
  std::string payload_;  // reused for every message
  long frames_ = 0;
  double last_t_ = 0.0;  // [s]
};

// A whole run at once.
std::string run_to_mcap(const RunConfig& config, std::string_view config_json,
                        std::span<const Frame> frames, const RunEnd& end,
                        const mcap::KeyValues& metadata = {});

}  // namespace ddrive::api
