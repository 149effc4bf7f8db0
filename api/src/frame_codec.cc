#include "ddrive/api/frame_codec.h"

#include <array>
#include <cstring>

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

template <typename Writer>
void write_fields(const Frame& f, Writer&& write) {
  write(f.step);
  write(f.t);
  write(f.x);
  write(f.y);
  write(f.theta);
  write(f.x_ref);
  write(f.y_ref);
  write(f.theta_ref);
  write(f.error);
  write(f.v);
  write(f.omega);
  write(f.omega_left);
  write(f.omega_right);
  write(static_cast<long>(f.cmd_left));
  write(static_cast<long>(f.cmd_right));
  write(f.saturated);
  write(static_cast<long>(f.waypoint));
  write(f.k);
  write(f.spectral_radius);
  write(f.measured_left);
  write(f.measured_right);
  write(f.tau);
}

// Present when the plant knows the true pose apart from the measured one (realistic plant).
constexpr std::array<std::string_view, 3> kTruePoseFields{"x_true", "y_true", "theta_true"};

// A frame's text is written into one stack buffer and appended to the output once: no
// capacity check per character. Room: 31 numbers of kMaxNumberChars, the keys and the
// punctuation, well within 2 KiB.
constexpr std::size_t kFrameTextRoom = 2048;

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
  *at++ = '}';
  out.append(buffer, at);
}

nlohmann::json frame_to_json(const Frame& frame) {
  std::string text;
  append_frame_json(text, frame);
  return nlohmann::json::parse(text);
}

std::optional<Frame> frame_from_json(std::string_view json) {
  const nlohmann::json j = nlohmann::json::parse(json, nullptr, false);
  if (!j.is_object()) return std::nullopt;
  try {
    Frame f;
    f.step = j.at("step").get<long>();
    f.t = j.at("t").get<double>();
    f.x = j.at("x").get<double>();
    f.y = j.at("y").get<double>();
    f.theta = j.at("theta").get<double>();
    f.x_ref = j.at("x_ref").get<double>();
    f.y_ref = j.at("y_ref").get<double>();
    f.theta_ref = j.at("theta_ref").get<double>();
    f.error = j.at("error").get<double>();
    f.v = j.at("v").get<double>();
    f.omega = j.at("omega").get<double>();
    f.omega_left = j.at("omega_left").get<double>();
    f.omega_right = j.at("omega_right").get<double>();
    f.cmd_left = j.at("cmd_left").get<int>();
    f.cmd_right = j.at("cmd_right").get<int>();
    f.saturated = j.at("saturated").get<bool>();
    f.waypoint = j.at("waypoint").get<int>();
    const nlohmann::json& k = j.at("k");
    for (int i = 0; i < 6; ++i) {
      f.k(i / 3, i % 3) =
          k.at(static_cast<std::size_t>(i / 3)).at(static_cast<std::size_t>(i % 3)).get<double>();
    }
    f.spectral_radius = j.at("spectral_radius").get<double>();
    f.measured_left = j.at("measured_left").get<double>();
    f.measured_right = j.at("measured_right").get<double>();
    f.tau = j.at("tau").get<double>();
    if (j.contains("x_true")) {
      f.true_pose = Pose{j.at("x_true").get<double>(), j.at("y_true").get<double>(),
                         j.at("theta_true").get<double>()};
    }
    return f;
  } catch (const nlohmann::json::exception&) {
    return std::nullopt;
  }
}

std::string csv_header(bool with_true_pose) {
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
  };
  if (metrics.time_to_finish) out["time_to_finish"] = *metrics.time_to_finish;
  out["path_deviation_rms"] =
      metrics.path_deviation_rms ? nlohmann::json(*metrics.path_deviation_rms) : nlohmann::json();
  return out;
}

}  // namespace ddrive::api
