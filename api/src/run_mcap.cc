#include "ddrive/api/run_mcap.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "ddrive/api/frame_codec.h"
#include "ddrive/api/json_input.h"
#include "ddrive/api/number_text.h"

namespace ddrive::api {
namespace {

// The JSON Schemas: the parts of Foxglove's own (github.com/foxglove/schemas) that the
// payloads use, under the same names, so Foxglove's panels recognise them.
#define DDRIVE_VECTOR3                                                                  \
  R"({"title":"foxglove.Vector3","type":"object","properties":{"x":{"type":"number"},)" \
  R"("y":{"type":"number"},"z":{"type":"number"}}})"
#define DDRIVE_POSE                                                                      \
  R"({"title":"foxglove.Pose","type":"object","properties":{"position":)" DDRIVE_VECTOR3 \
  R"(,"orientation":{"title":"foxglove.Quaternion","type":"object","properties":{)"      \
  R"("x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"},)"                \
  R"("w":{"type":"number"}}}}})"
#define DDRIVE_TIME                                                           \
  R"({"type":"object","title":"time","properties":{"sec":{"type":"integer",)" \
  R"("minimum":0},"nsec":{"type":"integer","minimum":0,"maximum":999999999}}})"
#define DDRIVE_COLOR                                                                  \
  R"({"title":"foxglove.Color","type":"object","properties":{"r":{"type":"number"},)" \
  R"("g":{"type":"number"},"b":{"type":"number"},"a":{"type":"number"}}})"

constexpr std::string_view kPoseInFrameSchema =
    R"({"title":"foxglove.PoseInFrame","description":"A timestamped pose in a reference frame",)"
    R"("type":"object","properties":{"timestamp":)" DDRIVE_TIME
    R"(,"frame_id":{"type":"string"},"pose":)" DDRIVE_POSE R"(}})";

constexpr std::string_view kLogSchema =
    R"({"title":"foxglove.Log","description":"A log message","type":"object","properties":{)"
    R"("timestamp":)" DDRIVE_TIME
    R"(,"level":{"title":"foxglove.LogLevel","oneOf":[{"title":"UNKNOWN","const":0},)"
    R"({"title":"DEBUG","const":1},{"title":"INFO","const":2},{"title":"WARNING","const":3},)"
    R"({"title":"ERROR","const":4},{"title":"FATAL","const":5}]},"message":{"type":"string"},)"
    R"("name":{"type":"string"},"file":{"type":"string"},"line":{"type":"integer","minimum":0}}})";

constexpr std::string_view kSceneUpdateSchema =
    R"({"title":"foxglove.SceneUpdate","description":"An update to the entities of a 3D scene",)"
    R"("type":"object","properties":{"deletions":{"type":"array","items":{)"
    R"("title":"foxglove.SceneEntityDeletion","type":"object","properties":{"timestamp":)" DDRIVE_TIME
    R"(,"type":{"oneOf":[{"title":"MATCHING_ID","const":0},{"title":"ALL","const":1}]},)"
    R"("id":{"type":"string"}}}},"entities":{"type":"array","items":{)"
    R"("title":"foxglove.SceneEntity","type":"object","properties":{"timestamp":)" DDRIVE_TIME
    R"(,"frame_id":{"type":"string"},"id":{"type":"string"},"lifetime":{"type":"object",)"
    R"("title":"duration","properties":{"sec":{"type":"integer"},"nsec":{"type":"integer",)"
    R"("minimum":0,"maximum":999999999}}},"frame_locked":{"type":"boolean"},)"
    R"("lines":{"type":"array","items":{"title":"foxglove.LinePrimitive","type":"object",)"
    R"("properties":{"type":{"title":"foxglove.LineType","oneOf":[{"title":"LINE_STRIP",)"
    R"("const":0},{"title":"LINE_LOOP","const":1},{"title":"LINE_LIST","const":2}]},)"
    R"("pose":)" DDRIVE_POSE R"(,"thickness":{"type":"number"},)"
    R"("scale_invariant":{"type":"boolean"},"points":{"type":"array","items":{)"
    R"("title":"foxglove.Point3","type":"object","properties":{"x":{"type":"number"},)"
    R"("y":{"type":"number"},"z":{"type":"number"}}}},"color":)" DDRIVE_COLOR R"(}}},)"
    R"("cylinders":{"type":"array","items":{"title":"foxglove.CylinderPrimitive",)"
    R"("type":"object","properties":{"pose":)" DDRIVE_POSE R"(,"size":)" DDRIVE_VECTOR3
    R"(,"bottom_scale":{"type":"number"},"top_scale":{"type":"number"},"color":)" DDRIVE_COLOR
    R"(}}}}}}}})";

constexpr std::string_view kFrameSchema =
    R"({"title":"ddrive.Frame","description":"One control step of a ddrive run",)"
    R"("type":"object","properties":{"step":{"type":"integer","minimum":0},)"
    R"("t":{"type":"number","description":"[s]"},"x":{"type":"number","description":"[m]"},)"
    R"("y":{"type":"number","description":"[m]"},"theta":{"type":"number","description":"[rad]"},)"
    R"("x_ref":{"type":"number"},"y_ref":{"type":"number"},"theta_ref":{"type":"number"},)"
    R"("error":{"type":"number","description":"[m]"},"v":{"type":"number","description":"[m/s]"},)"
    R"("omega":{"type":"number","description":"[rad/s]"},"omega_left":{"type":"number"},)"
    R"("omega_right":{"type":"number"},"cmd_left":{"type":"integer","minimum":-255,"maximum":255},)"
    R"("cmd_right":{"type":"integer","minimum":-255,"maximum":255},"saturated":{"type":"boolean"},)"
    R"("waypoint":{"type":"integer","minimum":-1},"k":{"type":"array","items":{"type":"array",)"
    R"("items":{"type":"number"}}},"spectral_radius":{"type":"number"},)"
    R"("measured_left":{"type":"number"},"measured_right":{"type":"number"},)"
    R"("tau":{"type":"number","description":"[s]"},"x_true":{"type":"number"},)"
    R"("y_true":{"type":"number"},"theta_true":{"type":"number"}},)"
    R"("required":["step","t","x","y","theta","x_ref","y_ref","theta_ref","error"]})";

#undef DDRIVE_VECTOR3
#undef DDRIVE_POSE
#undef DDRIVE_TIME
#undef DDRIVE_COLOR

constexpr std::array<RunTopicInfo, kRunTopicCount> kTopics{{
    {RunTopic::kPose, "pose", "foxglove.PoseInFrame", kPoseInFrameSchema},
    {RunTopic::kPoseTrue, "pose_true", "foxglove.PoseInFrame", kPoseInFrameSchema},
    {RunTopic::kReference, "reference", "foxglove.PoseInFrame", kPoseInFrameSchema},
    {RunTopic::kFrame, "frame", "ddrive.Frame", kFrameSchema},
    {RunTopic::kScene, "scene", "foxglove.SceneUpdate", kSceneUpdateSchema},
    {RunTopic::kLog, "log", "foxglove.Log", kLogSchema},
}};

void put_number(std::string& out, double value) {
  char buffer[kMaxNumberChars];
  out.append(buffer, write_number(buffer, value));
}
void put_integer(std::string& out, long value) {
  char buffer[24];
  out.append(buffer, write_integer(buffer, value));
}

void put_time(std::string& out, double t) {
  const std::uint64_t ns = run_time_ns(t);
  out += R"({"sec":)";
  put_integer(out, static_cast<long>(ns / 1000000000U));
  out += R"(,"nsec":)";
  put_integer(out, static_cast<long>(ns % 1000000000U));
  out += '}';
}

// {"position":{x,y,z},"orientation":{x,y,z,w}}: a heading theta about z is the quaternion
// (0, 0, sin(theta / 2), cos(theta / 2)).
void put_pose(std::string& out, double x, double y, double theta) {
  out += R"({"position":{"x":)";
  put_number(out, x);
  out += R"(,"y":)";
  put_number(out, y);
  out += R"(,"z":0},"orientation":{"x":0,"y":0,"z":)";
  put_number(out, std::sin(theta / 2.0));
  out += R"(,"w":)";
  put_number(out, std::cos(theta / 2.0));
  out += "}}";
}

void put_point(std::string& out, double x, double y) {
  out += R"({"x":)";
  put_number(out, x);
  out += R"(,"y":)";
  put_number(out, y);
  out += R"(,"z":0})";
}

void put_color(std::string& out, double r, double g, double b, double a) {
  out += R"({"r":)";
  put_number(out, r);
  out += R"(,"g":)";
  put_number(out, g);
  out += R"(,"b":)";
  put_number(out, b);
  out += R"(,"a":)";
  put_number(out, a);
  out += '}';
}

// One scene entity: `lines` and `cylinders` are the arrays' contents, already written.
void put_entity(std::string& out, double t, std::string_view id, std::string_view lines,
                std::string_view cylinders) {
  out += R"({"timestamp":)";
  put_time(out, t);
  out += R"(,"frame_id":")";
  out += kWorldFrame;
  out += R"(","id":")";
  out += id;
  out += R"(","lifetime":{"sec":0,"nsec":0},"frame_locked":false,"metadata":[],"arrows":[],)";
  out += R"("cubes":[],"spheres":[],"cylinders":[)";
  out += cylinders;
  out += R"(],"lines":[)";
  out += lines;
  out += R"(],"triangles":[],"texts":[],"models":[]})";
}

// A polyline of `points` (x, y pairs) as a LinePrimitive.
template <typename Points>
void put_line(std::string& out, int type, const Points& points, double thickness) {
  out += R"({"type":)";
  put_integer(out, type);
  out += R"(,"pose":)";
  put_pose(out, 0.0, 0.0, 0.0);
  out += R"(,"thickness":)";
  put_number(out, thickness);
  out += R"(,"scale_invariant":false,"points":[)";
  bool first = true;
  for (const auto& [x, y] : points) {
    if (!first) out += ',';
    first = false;
    put_point(out, x, y);
  }
  out += R"(],"color":)";
  put_color(out, 0.2, 0.5, 1.0, 1.0);
  out += R"(,"colors":[],"indices":[]})";
}

// A flat disc of `radius` [m] at (x, y): the reach tolerance.
void put_disc(std::string& out, double x, double y, double radius) {
  out += R"({"pose":)";
  put_pose(out, x, y, 0.0);
  out += R"(,"size":{"x":)";
  put_number(out, 2.0 * radius);
  out += R"(,"y":)";
  put_number(out, 2.0 * radius);
  out += R"(,"z":0.002},"bottom_scale":1,"top_scale":1,"color":)";
  put_color(out, 1.0, 0.6, 0.1, 0.35);
  out += '}';
}

constexpr int kMaxCurveSegments = 512;
constexpr double kLineThickness = 0.01;  // [m]

std::string_view end_text(const RunEnd& end) {
  switch (end.stop_reason) {
    case StopReason::kDuration:
      return "run finished: duration reached";
    case StopReason::kReached:
      return "run finished: goal reached";
    case StopReason::kFault:
      return "run faulted";
    case StopReason::kNone:
      break;
  }
  return "run stopped";
}

}  // namespace

std::span<const RunTopicInfo, kRunTopicCount> run_topics() { return kTopics; }

const RunTopicInfo& run_topic(RunTopic topic) { return kTopics[static_cast<std::size_t>(topic)]; }

std::uint64_t run_time_ns(double t) {
  if (!(t > 0.0) || !std::isfinite(t)) return 0;
  return static_cast<std::uint64_t>(std::llround(t * 1e9));
}

void append_pose_in_frame(std::string& out, double t, double x, double y, double theta) {
  // One stack buffer, one append (poses are two of a frame's four messages): 4 doubles, 2
  // integers and the keys, well within 512 bytes.
  const std::uint64_t ns = run_time_ns(t);
  char buffer[512];
  char* at = buffer;
  const auto text = [&at](std::string_view piece) {
    std::memcpy(at, piece.data(), piece.size());
    at += piece.size();
  };
  text(R"({"timestamp":{"sec":)");
  at = write_integer(at, static_cast<long>(ns / 1000000000U));
  text(R"(,"nsec":)");
  at = write_integer(at, static_cast<long>(ns % 1000000000U));
  static_assert(kWorldFrame == "world");
  text(R"(},"frame_id":"world","pose":{"position":{"x":)");
  at = write_number(at, x);
  text(R"(,"y":)");
  at = write_number(at, y);
  text(R"(,"z":0},"orientation":{"x":0,"y":0,"z":)");
  at = write_number(at, std::sin(theta / 2.0));
  text(R"(,"w":)");
  at = write_number(at, std::cos(theta / 2.0));
  text("}}}");
  out.append(buffer, at);
}

void append_scene_update(std::string& out, const RunConfig& config, double t) {
  std::string lines;
  std::string cylinders;
  if (config.mode == Mode::kPath) {
    std::vector<std::pair<double, double>> points;
    points.reserve(config.path.waypoints.size());
    for (const Waypoint& w : config.path.waypoints) points.emplace_back(w.x, w.y);
    put_line(lines, 0, points, kLineThickness);
    for (const Waypoint& w : config.path.waypoints) {
      if (!cylinders.empty()) cylinders += ',';
      put_disc(cylinders, w.x, w.y, config.tolerance);
    }
  } else if (config.trajectory.x.curve == Curve::kConstant &&
             config.trajectory.y.curve == Curve::kConstant) {
    put_disc(cylinders, evaluate(config.trajectory.x, 0.0), evaluate(config.trajectory.y, 0.0),
             config.tolerance);
  } else {
    // The curve in its own time tau over [0, duration]: one point a step, at most 512 segments.
    const double steps = std::max(1.0, std::round(config.duration / config.dt));
    const int segments = static_cast<int>(std::min<double>(steps, kMaxCurveSegments));
    std::vector<std::pair<double, double>> points;
    points.reserve(static_cast<std::size_t>(segments) + 1);
    for (int i = 0; i <= segments; ++i) {
      const double tau = config.duration * static_cast<double>(i) / static_cast<double>(segments);
      points.emplace_back(evaluate(config.trajectory.x, tau), evaluate(config.trajectory.y, tau));
    }
    put_line(lines, 0, points, kLineThickness);
  }
  out += R"({"deletions":[],"entities":[)";
  put_entity(out, t, config.mode == Mode::kPath ? "path" : "reference", lines, cylinders);
  out += "]}";
}

void append_log(std::string& out, double t, LogLevel level, std::string_view message) {
  out += R"({"timestamp":)";
  put_time(out, t);
  out += R"(,"level":)";
  put_integer(out, static_cast<long>(level));
  out += R"(,"message":)";
  append_json_string(out, message);
  out += R"(,"name":"ddrive","file":"","line":0})";
}

std::optional<RunEvent> RunEventFinder::on_frame(const Frame& frame) {
  std::optional<RunEvent> event;
  if (!started_) {
    started_ = true;
    seen_ = true;
    waypoint_ = frame.waypoint;
    return RunEvent{frame.t, LogLevel::kInfo, "run started"};
  }
  if (!seen_) {  // joined midway: the tracked waypoint is known from here on
    seen_ = true;
    waypoint_ = frame.waypoint;
    return event;
  }
  if (frame.waypoint > waypoint_ && waypoint_ >= 0) {
    event =
        RunEvent{frame.t, LogLevel::kInfo, "waypoint " + std::to_string(waypoint_) + " reached"};
  }
  waypoint_ = frame.waypoint;
  return event;
}

std::optional<RunEvent> RunEventFinder::on_end(const RunEnd& end, double t) {
  if (end.state.empty() || end.state == "running" || end.state == "paused" ||
      end.state == "created") {
    return std::nullopt;
  }
  if (end.state == "faulted" || end.stop_reason == StopReason::kFault) {
    return RunEvent{t, LogLevel::kError,
                    "run faulted: " + end.fault.value_or(std::string("unknown fault"))};
  }
  if (end.state == "finished") return RunEvent{t, LogLevel::kInfo, std::string(end_text(end))};
  return RunEvent{t, LogLevel::kWarning, "run " + std::string(end.state)};
}

RunMcap::RunMcap(const RunConfig& config, std::string_view config_json,
                 const mcap::KeyValues& metadata, mcap::WriterOptions options)
    : writer_(std::move(options)) {
  payload_.reserve(2048);
  // Metadata first: it cannot go in a chunk, and here it leaves the first chunk whole.
  writer_.write_metadata("ddrive.config", {{"config", std::string(config_json)}});
  mcap::KeyValues run = metadata;
  run.emplace_back("dt", std::to_string(config.dt));
  run.emplace_back("mode", config.mode == Mode::kPath ? "path" : "trajectory");
  writer_.write_metadata("ddrive.run", run);
  std::uint16_t schema_id = 0;
  std::string_view last_schema;
  for (const RunTopicInfo& info : run_topics()) {
    if (info.schema_name != last_schema) {
      ++schema_id;
      writer_.add_schema(
          {schema_id, std::string(info.schema_name), "jsonschema", std::string(info.schema)});
      last_schema = info.schema_name;
    }
    writer_.add_channel(
        {channel_id(info.topic), schema_id, "/ddrive/" + std::string(info.name), "json", {}});
  }
  payload_.clear();
  append_scene_update(payload_, config, 0.0);
  writer_.write_message(channel_id(RunTopic::kScene),
                        sequence_[static_cast<std::size_t>(RunTopic::kScene)]++, 0, 0, payload_);
}

void RunMcap::log(const RunEvent& event) {
  payload_.clear();
  append_log(payload_, event.t, event.level, event.message);
  const std::uint64_t ns = run_time_ns(event.t);
  writer_.write_message(channel_id(RunTopic::kLog),
                        sequence_[static_cast<std::size_t>(RunTopic::kLog)]++, ns, ns, payload_);
}

void RunMcap::add(const Frame& frame) {
  const std::uint64_t ns = run_time_ns(frame.t);
  const auto write = [&](RunTopic topic) {
    writer_.write_message(channel_id(topic), sequence_[static_cast<std::size_t>(topic)]++, ns, ns,
                          payload_);
  };
  payload_.clear();
  append_pose_in_frame(payload_, frame.t, frame.x, frame.y, frame.theta);
  write(RunTopic::kPose);
  if (frame.true_pose) {
    payload_.clear();
    append_pose_in_frame(payload_, frame.t, frame.true_pose->x, frame.true_pose->y,
                         frame.true_pose->theta);
    write(RunTopic::kPoseTrue);
  }
  payload_.clear();
  append_pose_in_frame(payload_, frame.t, frame.x_ref, frame.y_ref, frame.theta_ref);
  write(RunTopic::kReference);
  payload_.clear();
  append_frame_json(payload_, frame);
  write(RunTopic::kFrame);
  if (const std::optional<RunEvent> event = events_.on_frame(frame)) log(*event);
  last_t_ = frame.t;
  ++frames_;
}

void RunMcap::finish(const RunEnd& end) {
  if (const std::optional<RunEvent> event = RunEventFinder::on_end(end, last_t_)) log(*event);
  writer_.finish();
}

std::string run_to_mcap(const RunConfig& config, std::string_view config_json,
                        std::span<const Frame> frames, const RunEnd& end,
                        const mcap::KeyValues& metadata) {
  RunMcap file(config, config_json, metadata);
  for (const Frame& frame : frames) file.add(frame);
  file.finish(end);
  return file.take_bytes();
}

}  // namespace ddrive::api
