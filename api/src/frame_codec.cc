#include "ddrive/api/frame_codec.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstring>
#include <type_traits>

#include "ddrive/api/number_text.h"

namespace ddrive::api {
namespace {

constexpr std::array<std::string_view, 22> kFields{"step",
                                                   "t",
                                                   "x",
                                                   "y",
                                                   "theta",
                                                   "x_ref",
                                                   "y_ref",
                                                   "theta_ref",
                                                   "error",
                                                   "v",
                                                   "omega",
                                                   "omega_left",
                                                   "omega_right",
                                                   "cmd_left",
                                                   "cmd_right",
                                                   "saturated",
                                                   "waypoint",
                                                   "k",
                                                   "spectral_radius",
                                                   "measured_left",
                                                   "measured_right",
                                                   "tau"};

// The frame's members in kFields order, each handed to `visit` by reference (const for a const
// frame): the one list the encoders and the decoder walk.
template <typename FrameRef, typename Visit>
void visit_fields(FrameRef& f, Visit&& visit) {
  visit(f.step);
  visit(f.t);
  visit(f.x);
  visit(f.y);
  visit(f.theta);
  visit(f.x_ref);
  visit(f.y_ref);
  visit(f.theta_ref);
  visit(f.error);
  visit(f.v);
  visit(f.omega);
  visit(f.omega_left);
  visit(f.omega_right);
  visit(f.cmd_left);
  visit(f.cmd_right);
  visit(f.saturated);
  visit(f.waypoint);
  visit(f.k);
  visit(f.spectral_radius);
  visit(f.measured_left);
  visit(f.measured_right);
  visit(f.tau);
}

// The fields' values in kFields order; the int members (the counts, the waypoint) as long,
// the one integer type the writers take.
template <typename Writer>
void write_fields(const Frame& f, Writer&& write) {
  visit_fields(f, [&](const auto& member) {
    if constexpr (std::is_same_v<std::remove_cvref_t<decltype(member)>, int>) {
      write(static_cast<long>(member));
    } else {
      write(member);
    }
  });
}

// Present when the plant knows the true pose apart from the measured one (realistic plant).
constexpr std::array<std::string_view, 3> kTruePoseFields{"x_true", "y_true", "theta_true"};

// A frame's text is written into one stack buffer and appended to the output once: no
// capacity check per character. Room: 35 numbers of kMaxNumberChars (the twin's 4 among
// them), MPC's path of 8 points (16 more), the keys and the punctuation: under 2 KiB, in 4.
constexpr std::size_t kFrameTextRoom = 4096;

char* put(char* at, std::string_view text) {
  std::memcpy(at, text.data(), text.size());
  return at + text.size();
}

// Writes one value; a Gain as its six numbers separated by `gain_comma` inside `gain_open`
// and `gain_close`, the rows apart by `gain_row`.
struct ValueWriter {
  std::string_view gain_open;
  std::string_view gain_row;
  std::string_view gain_close;
  char* operator()(char* at, double value) const { return write_number(at, value); }
  char* operator()(char* at, long value) const { return write_integer(at, value); }
  char* operator()(char* at, bool value) const { return put(at, value ? "true" : "false"); }
  char* operator()(char* at, const Gain& k) const {
    at = put(at, gain_open);
    for (int i = 0; i < 6; ++i) {
      if (i == 3) {
        at = put(at, gain_row);
      } else if (i > 0) {
        *at++ = ',';
      }
      at = write_number(at, k(i / 3, i % 3));
    }
    return put(at, gain_close);
  }
};

// The frame's keys with their punctuation: {"step": then ,"t": ...
constexpr std::array<std::string_view, 22> kJsonKeys{R"({"step":)",
                                                     R"(,"t":)",
                                                     R"(,"x":)",
                                                     R"(,"y":)",
                                                     R"(,"theta":)",
                                                     R"(,"x_ref":)",
                                                     R"(,"y_ref":)",
                                                     R"(,"theta_ref":)",
                                                     R"(,"error":)",
                                                     R"(,"v":)",
                                                     R"(,"omega":)",
                                                     R"(,"omega_left":)",
                                                     R"(,"omega_right":)",
                                                     R"(,"cmd_left":)",
                                                     R"(,"cmd_right":)",
                                                     R"(,"saturated":)",
                                                     R"(,"waypoint":)",
                                                     R"(,"k":)",
                                                     R"(,"spectral_radius":)",
                                                     R"(,"measured_left":)",
                                                     R"(,"measured_right":)",
                                                     R"(,"tau":)"};
constexpr bool keys_name_the_fields() {
  for (std::size_t i = 0; i < kFields.size(); ++i) {
    const std::string_view key = kJsonKeys[i];
    if (key.substr(2, key.size() - 4) != kFields[i]) return false;
  }
  return true;
}
static_assert(keys_name_the_fields());
constexpr std::array<std::string_view, 3> kJsonTrueKeys{R"(,"x_true":)", R"(,"y_true":)",
                                                        R"(,"theta_true":)"};
// Present under the MPC law, after the true pose.
constexpr std::array<std::string_view, 2> kMpcFields{"mpc_iterations", "mpc_fallback"};
constexpr std::array<std::string_view, 2> kJsonMpcKeys{R"(,"mpc_iterations":)",
                                                       R"(,"mpc_fallback":)"};
// The plan's path under MPC (JSON only): [[x, y], ...] [m] to 0.1 mm, at most
// Frame::Mpc::kMaxPathPoints of them (room: 8 x 2 numbers of 12 characters and punctuation).
constexpr std::string_view kMpcPathField = "mpc_path";

double path_coordinate(float value) { return std::round(static_cast<double>(value) * 1e4) / 1e4; }
// Present when the session runs the robot's twin, after the MPC's.
constexpr std::array<std::string_view, 4> kTwinFields{"x_twin", "y_twin", "theta_twin",
                                                      "twin_error"};
constexpr std::array<std::string_view, 4> kJsonTwinKeys{R"(,"x_twin":)", R"(,"y_twin":)",
                                                        R"(,"theta_twin":)", R"(,"twin_error":)"};

std::array<double, 4> twin_values(const Frame::Twin& twin) {
  return {twin.pose.x, twin.pose.y, twin.pose.theta, twin.error};
}

}  // namespace

std::span<const std::string_view> frame_fields() { return kFields; }

void append_frame_json(std::string& out, const Frame& frame) {
  char buffer[kFrameTextRoom];
  char* at = buffer;
  std::size_t index = 0;
  const ValueWriter value{"[[", "],[", "]]"};
  write_fields(frame, [&](const auto& field) {
    at = put(at, kJsonKeys[index++]);
    at = value(at, field);
  });
  if (frame.true_pose) {
    const double values[] = {frame.true_pose->x, frame.true_pose->y, frame.true_pose->theta};
    for (std::size_t i = 0; i < kJsonTrueKeys.size(); ++i) {
      at = put(at, kJsonTrueKeys[i]);
      at = write_number(at, values[i]);
    }
  }
  if (frame.mpc) {
    at = put(at, kJsonMpcKeys[0]);
    at = write_integer(at, frame.mpc->iterations);
    at = put(at, kJsonMpcKeys[1]);
    at = put(at, frame.mpc->fallback ? "true" : "false");
    const int points = std::min(frame.mpc->path_points, Frame::Mpc::kMaxPathPoints);
    if (points > 0) {
      at = put(at, R"(,"mpc_path":[)");
      for (int i = 0; i < points; ++i) {
        const auto& point = frame.mpc->path[static_cast<std::size_t>(i)];
        at = put(at, i > 0 ? ",[" : "[");
        at = write_number(at, path_coordinate(point[0]));
        *at++ = ',';
        at = write_number(at, path_coordinate(point[1]));
        *at++ = ']';
      }
      *at++ = ']';
    }
  }
  if (frame.twin) {
    const std::array<double, 4> values = twin_values(*frame.twin);
    for (std::size_t i = 0; i < kJsonTwinKeys.size(); ++i) {
      at = put(at, kJsonTwinKeys[i]);
      at = write_number(at, values[i]);
    }
  }
  *at++ = '}';
  out.append(buffer, at);
}

nlohmann::json frame_to_json(const Frame& frame) {
  std::string text;
  append_frame_json(text, frame);
  return nlohmann::json::parse(text);
}

namespace {

// A cursor over JSON text for decode_frame_json: whitespace skipped before every token.
struct Scanner {
  const char* at;
  const char* end;

  void skip_space() {
    while (at < end && (*at == ' ' || *at == '\n' || *at == '\r' || *at == '\t')) ++at;
  }
  bool eat(char c) {
    skip_space();
    if (at == end || *at != c) return false;
    ++at;
    return true;
  }
  // A key without escapes (every frame key is plain ASCII).
  bool key(std::string_view& out) {
    if (!eat('"')) return false;
    const char* start = at;
    while (at < end && *at != '"') {
      if (*at == '\\') return false;
      ++at;
    }
    if (at == end) return false;
    out = std::string_view(start, static_cast<std::size_t>(at - start));
    ++at;
    return eat(':');
  }
  bool number(double& out) {
    skip_space();
    const auto [ptr, error] = std::from_chars(at, end, out);
    if (error != std::errc{} || !std::isfinite(out)) return false;
    at = ptr;
    return true;
  }
  bool integer(long& out) {
    double value = 0.0;
    if (!number(value) || value != std::floor(value) || std::fabs(value) > 9.0e15) return false;
    out = static_cast<long>(value);
    return true;
  }
  bool boolean(bool& out) {
    skip_space();
    const auto rest = static_cast<std::size_t>(end - at);
    if (rest >= 4 && std::memcmp(at, "true", 4) == 0) {
      out = true;
      at += 4;
      return true;
    }
    if (rest >= 5 && std::memcmp(at, "false", 5) == 0) {
      out = false;
      at += 5;
      return true;
    }
    return false;
  }
  bool gain(Gain& k) {
    if (!eat('[')) return false;
    for (int row = 0; row < 2; ++row) {
      if (row > 0 && !eat(',')) return false;
      if (!eat('[')) return false;
      for (int col = 0; col < 3; ++col) {
        if (col > 0 && !eat(',')) return false;
        if (!number(k(row, col))) return false;
      }
      if (!eat(']')) return false;
    }
    return eat(']');
  }
  // [[x, y], ...] of at most Frame::Mpc::kMaxPathPoints finite points.
  bool path(Frame::Mpc& mpc) {
    if (!eat('[')) return false;
    mpc.path_points = 0;
    if (eat(']')) return true;
    do {
      if (mpc.path_points >= Frame::Mpc::kMaxPathPoints) return false;
      double x = 0.0;
      double y = 0.0;
      if (!eat('[') || !number(x) || !eat(',') || !number(y) || !eat(']')) return false;
      if (!(std::abs(x) <= 1e9 && std::abs(y) <= 1e9)) return false;
      mpc.path[static_cast<std::size_t>(mpc.path_points++)] = {static_cast<float>(x),
                                                               static_cast<float>(y)};
    } while (eat(','));
    return eat(']');
  }
  // Skips any one JSON value (an unknown key's), strings and nesting included.
  bool skip_value() {
    skip_space();
    int depth = 0;
    while (at < end) {
      const char c = *at;
      if (c == '"') {
        ++at;
        while (at < end && *at != '"') at += (*at == '\\') ? 2 : 1;
        if (at >= end) return false;
        ++at;
      } else if (c == '[' || c == '{') {
        ++depth;
        ++at;
      } else if (c == ']' || c == '}') {
        if (depth == 0) return true;
        --depth;
        ++at;
      } else if (c == ',' && depth == 0) {
        return true;
      } else {
        ++at;
      }
      if (depth == 0 && (c == '"' || c == ']' || c == '}')) return true;
    }
    return depth == 0;
  }
};

// One member's value: a whole number, a number, a boolean or the gain's rows. The int members
// (the counts, the waypoint) take whole numbers in [-1e6, 1e9].
bool read_value(Scanner& in, long& out) { return in.integer(out); }
bool read_value(Scanner& in, double& out) { return in.number(out); }
bool read_value(Scanner& in, bool& out) { return in.boolean(out); }
bool read_value(Scanner& in, Gain& out) { return in.gain(out); }
bool read_value(Scanner& in, int& out) {
  long integer = 0;
  if (!in.integer(integer) || integer < -1000000 || integer > 1000000000) return false;
  out = static_cast<int>(integer);
  return true;
}

// The value of kFields[field] into its member of `frame`.
bool read_field(Scanner& in, Frame& frame, std::size_t field) {
  std::size_t index = 0;
  bool ok = false;
  visit_fields(frame, [&](auto& member) {
    if (index++ == field) ok = read_value(in, member);
  });
  return ok;
}

// The index of `key` in `names`, or names.size() when it is not there.
template <std::size_t N>
std::size_t index_of(const std::array<std::string_view, N>& names, std::string_view key) {
  return static_cast<std::size_t>(std::find(names.begin(), names.end(), key) - names.begin());
}

// The parts a frame has only sometimes (the true pose, the MPC's, the twin's), gathered key by
// key: a part is kept only when all of its keys came (the MPC's path may be missing), and one
// given in part refuses the frame.
struct OptionalParts {
  double true_pose[3] = {0.0, 0.0, 0.0};
  std::uint32_t true_seen = 0;  // bit i: kTruePoseFields[i]
  Frame::Mpc mpc;
  std::uint32_t mpc_seen = 0;  // bits: mpc_iterations, mpc_fallback, mpc_path
  double twin[4] = {0.0, 0.0, 0.0, 0.0};
  std::uint32_t twin_seen = 0;  // bit i: kTwinFields[i]

  // The value of `key`, which is none of kFields; an unknown key's value is skipped.
  bool read(Scanner& in, std::string_view key) {
    if (const std::size_t i = index_of(kTwinFields, key); i < kTwinFields.size()) {
      twin_seen |= 1U << i;
      return in.number(twin[i]);
    }
    if (const std::size_t i = index_of(kTruePoseFields, key); i < kTruePoseFields.size()) {
      true_seen |= 1U << i;
      return in.number(true_pose[i]);
    }
    if (key == kMpcFields[0]) {
      mpc_seen |= 1U;
      long integer = 0;
      if (!in.integer(integer) || integer < 0 || integer > 1000000000) return false;
      mpc.iterations = static_cast<int>(integer);
      return true;
    }
    if (key == kMpcFields[1]) {
      mpc_seen |= 2U;
      return in.boolean(mpc.fallback);
    }
    if (key == kMpcPathField) {
      mpc_seen |= 4U;
      return in.path(mpc);
    }
    return in.skip_value();
  }

  // Puts the whole parts into `frame`; false when one came in part.
  bool complete(Frame& frame) const {
    if (true_seen == 7U) {
      frame.true_pose = Pose{true_pose[0], true_pose[1], true_pose[2]};
    } else if (true_seen != 0U) {
      return false;
    }
    if (mpc_seen == 3U || mpc_seen == 7U) {
      frame.mpc = mpc;
    } else if (mpc_seen != 0U) {
      return false;
    }
    if (twin_seen == 15U) {
      frame.twin = Frame::Twin{Pose{twin[0], twin[1], twin[2]}, twin[3]};
    } else if (twin_seen != 0U) {
      return false;
    }
    return true;
  }
};

}  // namespace

std::optional<Frame> decode_frame_json(std::string_view text) noexcept {
  Scanner in{text.data(), text.data() + text.size()};
  Frame frame;
  std::uint32_t seen = 0;  // bit i: kFields[i]
  OptionalParts parts;
  if (!in.eat('{')) return std::nullopt;
  if (!in.eat('}')) {
    do {
      std::string_view key;
      if (!in.key(key)) return std::nullopt;
      const std::size_t field = index_of(kFields, key);
      if (field < kFields.size()) {
        if (!read_field(in, frame, field)) return std::nullopt;
        seen |= 1U << field;
      } else if (!parts.read(in, key)) {
        return std::nullopt;
      }
    } while (in.eat(','));
    if (!in.eat('}')) return std::nullopt;
  }
  in.skip_space();
  if (in.at != in.end) return std::nullopt;
  if (seen != (1U << kFields.size()) - 1) return std::nullopt;
  if (!parts.complete(frame)) return std::nullopt;
  return frame;
}

std::string csv_header(bool with_true_pose, bool with_mpc, bool with_twin) {
  std::string out;
  for (std::string_view field : kFields) {
    if (!out.empty()) out += ',';
    if (field == "k") {
      out += "k11,k12,k13,k21,k22,k23";
    } else {
      out += field;
    }
  }
  if (with_true_pose) {
    for (std::string_view field : kTruePoseFields) {
      out += ',';
      out += field;
    }
  }
  if (with_mpc) {
    for (std::string_view field : kMpcFields) {
      out += ',';
      out += field;
    }
  }
  if (with_twin) {
    for (std::string_view field : kTwinFields) {
      out += ',';
      out += field;
    }
  }
  out += '\n';
  return out;
}

void append_frame_csv(std::string& out, const Frame& frame) {
  char buffer[kFrameTextRoom];
  char* at = buffer;
  bool first = true;
  const ValueWriter value{"", ",", ""};
  write_fields(frame, [&](const auto& field) {
    if (!first) *at++ = ',';
    first = false;
    at = value(at, field);
  });
  if (frame.true_pose) {
    for (double pose : {frame.true_pose->x, frame.true_pose->y, frame.true_pose->theta}) {
      *at++ = ',';
      at = write_number(at, pose);
    }
  }
  if (frame.mpc) {
    *at++ = ',';
    at = write_integer(at, frame.mpc->iterations);
    at = put(at, frame.mpc->fallback ? ",true" : ",false");
  }
  if (frame.twin) {
    for (double number : twin_values(*frame.twin)) {
      *at++ = ',';
      at = write_number(at, number);
    }
  }
  *at++ = '\n';
  out.append(buffer, at);
}

nlohmann::json feasibility_to_json(const Feasibility& feasibility) {
  return nlohmann::json{{"feasible", feasibility.feasible},
                        {"peak_ratio", feasibility.peak_ratio},
                        {"worst_t", feasibility.worst_t},
                        {"worst_wheel", feasibility.worst_wheel == 0 ? "left" : "right"},
                        {"worst_demand", feasibility.worst_demand},
                        {"worst_limit", feasibility.worst_limit},
                        {"infeasible_fraction", feasibility.infeasible_fraction},
                        {"uniform_time_scale", feasibility.uniform_time_scale},
                        {"scaled_peak_ratio", feasibility.scaled_peak_ratio}};
}

nlohmann::json metrics_to_json(const RunMetrics& metrics) {
  nlohmann::json out{
      {"steps", metrics.steps},
      {"mean_error", metrics.mean_error},
      {"rms_error", metrics.rms_error},
      {"max_error", metrics.max_error},
      {"mean_error_after_2s", metrics.mean_error_after_2s},
      {"final_error", metrics.final_error},
      {"saturated_fraction", metrics.saturated_fraction},
      {"effort", metrics.effort},
      {"smoothness", metrics.smoothness},
      {"waypoints_reached", metrics.waypoints_reached},
      {"waypoint_count", metrics.waypoint_count},
      {"time_to_finish", nullptr},
      {"stop_reason", std::string(stop_reason_name(metrics.stop_reason))},
      {"mpc_fallbacks", metrics.mpc_fallbacks},
  };
  if (metrics.time_to_finish) out["time_to_finish"] = *metrics.time_to_finish;
  out["path_deviation_rms"] =
      metrics.path_deviation_rms ? nlohmann::json(*metrics.path_deviation_rms) : nlohmann::json();
  if (metrics.twin_error_mean) out["twin_error_mean"] = *metrics.twin_error_mean;
  if (metrics.twin_error_max) out["twin_error_max"] = *metrics.twin_error_max;
  return out;
}

void append_metrics_json(std::string& out, const RunMetrics& metrics) {
  // Room: 14 numbers of kMaxNumberChars, the keys (under 300 characters) and the stop reason.
  std::array<char, 1024> buffer;
  char* at = buffer.data();
  bool first = true;
  const auto key = [&at, &first](std::string_view name) {
    at = put(at, first ? "{\"" : ",\"");
    first = false;
    at = put(at, name);
    at = put(at, "\":");
  };
  const auto number = [&at, &key](std::string_view name, double value) {
    key(name);
    at = std::isfinite(value) ? write_number(at, value) : put(at, "null");
  };
  const auto integer = [&at, &key](std::string_view name, long value) {
    key(name);
    at = write_integer(at, value);
  };
  const auto optional = [&at, &key, &number](std::string_view name, std::optional<double> value,
                                             bool null_when_empty) {
    if (value) {
      number(name, *value);
    } else if (null_when_empty) {
      key(name);
      at = put(at, "null");
    }
  };
  // Sorted as nlohmann's object (a std::map) sorts its keys.
  number("effort", metrics.effort);
  number("final_error", metrics.final_error);
  number("max_error", metrics.max_error);
  number("mean_error", metrics.mean_error);
  number("mean_error_after_2s", metrics.mean_error_after_2s);
  integer("mpc_fallbacks", metrics.mpc_fallbacks);
  optional("path_deviation_rms", metrics.path_deviation_rms, true);
  number("rms_error", metrics.rms_error);
  number("saturated_fraction", metrics.saturated_fraction);
  number("smoothness", metrics.smoothness);
  integer("steps", metrics.steps);
  key("stop_reason");
  at = put(at, "\"");
  at = put(at, stop_reason_name(metrics.stop_reason));  // [a-z_]: nothing to escape
  at = put(at, "\"");
  optional("time_to_finish", metrics.time_to_finish, true);
  optional("twin_error_max", metrics.twin_error_max, false);
  optional("twin_error_mean", metrics.twin_error_mean, false);
  integer("waypoint_count", metrics.waypoint_count);
  integer("waypoints_reached", metrics.waypoints_reached);
  at = put(at, "}");
  out.append(buffer.data(), static_cast<std::size_t>(at - buffer.data()));
}

}  // namespace ddrive::api
