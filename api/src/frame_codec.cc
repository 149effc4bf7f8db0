#include "ddrive/api/frame_codec.h"

#include <array>
#include <charconv>
#include <cmath>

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

// Shortest text that reads back to the same double; frames never hold non-finite values,
// but a stray one is written as 0 rather than as invalid JSON.
void append_number(std::string& out, double value) {
  if (!std::isfinite(value)) value = 0.0;
  char buffer[32];
  const std::to_chars_result result = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, result.ptr);
}

void append_integer(std::string& out, long value) {
  char buffer[24];
  const std::to_chars_result result = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, result.ptr);
}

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

struct Appender {
  std::string& out;
  void operator()(double value) const { append_number(out, value); }
  void operator()(long value) const { append_integer(out, value); }
  void operator()(bool value) const { out += value ? "true" : "false"; }
};

}  // namespace

std::span<const std::string_view> frame_fields() { return kFields; }

void append_frame_json(std::string& out, const Frame& frame) {
  std::size_t index = 0;
  out += '{';
  write_fields(frame, [&](const auto& value) {
    if (index > 0) out += ',';
    out += '"';
    out += kFields[index++];
    out += "\":";
    using Value = std::decay_t<decltype(value)>;
    if constexpr (std::is_same_v<Value, Gain>) {
      out += "[[";
      for (int row = 0; row < 2; ++row) {
        if (row == 1) out += "],[";
        for (int col = 0; col < 3; ++col) {
          if (col > 0) out += ',';
          append_number(out, value(row, col));
        }
      }
      out += "]]";
    } else {
      Appender{out}(value);
    }
  });
  if (frame.true_pose) {
    const double values[] = {frame.true_pose->x, frame.true_pose->y, frame.true_pose->theta};
    for (std::size_t i = 0; i < kTruePoseFields.size(); ++i) {
      out += ",\"";
      out += kTruePoseFields[i];
      out += "\":";
      append_number(out, values[i]);
    }
  }
  out += '}';
}

nlohmann::json frame_to_json(const Frame& frame) {
  std::string text;
  append_frame_json(text, frame);
  return nlohmann::json::parse(text);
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
  bool first = true;
  write_fields(frame, [&](const auto& value) {
    if (!first) out += ',';
    first = false;
    using Value = std::decay_t<decltype(value)>;
    if constexpr (std::is_same_v<Value, Gain>) {
      for (int i = 0; i < 6; ++i) {
        if (i > 0) out += ',';
        append_number(out, value(i / 3, i % 3));
      }
    } else {
      Appender{out}(value);
    }
  });
  if (frame.true_pose) {
    for (double value : {frame.true_pose->x, frame.true_pose->y, frame.true_pose->theta}) {
      out += ',';
      append_number(out, value);
    }
  }
  out += '\n';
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
