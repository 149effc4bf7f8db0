// The frame's CSV row and JSON object written the straightforward way, field by field with
// std::to_chars into a growing std::string: the reference the codec's fast writers are held to
// byte for byte (frame_codec_test.cc) and measured against (tests/bench/frame_codec_bench.cc).
#pragma once

#include <charconv>
#include <cmath>
#include <string>
#include <string_view>

#include "ddrive/core/frame.h"

namespace ddrive::api::reference {

inline void append_number(std::string& out, double value) {
  if (!std::isfinite(value)) value = 0.0;  // the codec's rule for a stray non-finite value
  char buffer[32];
  const std::to_chars_result result = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, result.ptr);
}

inline void append_integer(std::string& out, long value) {
  char buffer[24];
  const std::to_chars_result result = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, result.ptr);
}

// step,t,x,y,theta,x_ref,y_ref,theta_ref,error,v,omega,omega_left,omega_right,cmd_left,
// cmd_right,saturated,waypoint,k11..k23,spectral_radius,measured_left,measured_right,tau
// [,x_true,y_true,theta_true]\n
inline void append_frame_csv(std::string& out, const Frame& f) {
  const auto number = [&](double value) {
    append_number(out, value);
    out += ',';
  };
  append_integer(out, f.step);
  out += ',';
  for (double value : {f.t, f.x, f.y, f.theta, f.x_ref, f.y_ref, f.theta_ref, f.error, f.v, f.omega,
                       f.omega_left, f.omega_right}) {
    number(value);
  }
  append_integer(out, f.cmd_left);
  out += ',';
  append_integer(out, f.cmd_right);
  out += ',';
  out += f.saturated ? "true," : "false,";
  append_integer(out, f.waypoint);
  out += ',';
  for (int i = 0; i < 6; ++i) number(f.k(i / 3, i % 3));
  number(f.spectral_radius);
  number(f.measured_left);
  number(f.measured_right);
  append_number(out, f.tau);
  if (f.true_pose) {
    for (double value : {f.true_pose->x, f.true_pose->y, f.true_pose->theta}) {
      out += ',';
      append_number(out, value);
    }
  }
  out += '\n';
}

// {"step":..,"t":..,...,"k":[[k11,k12,k13],[k21,k22,k23]],...,"tau":..[,"x_true":..,
// "y_true":..,"theta_true":..]}
inline void append_frame_json(std::string& out, const Frame& f) {
  const auto key = [&](std::string_view name) {
    out += out.back() == '{' ? "\"" : ",\"";
    out += name;
    out += "\":";
  };
  out += '{';
  key("step");
  append_integer(out, f.step);
  const std::pair<std::string_view, double> first[] = {{"t", f.t},
                                                       {"x", f.x},
                                                       {"y", f.y},
                                                       {"theta", f.theta},
                                                       {"x_ref", f.x_ref},
                                                       {"y_ref", f.y_ref},
                                                       {"theta_ref", f.theta_ref},
                                                       {"error", f.error},
                                                       {"v", f.v},
                                                       {"omega", f.omega},
                                                       {"omega_left", f.omega_left},
                                                       {"omega_right", f.omega_right}};
  for (const auto& [name, value] : first) {
    key(name);
    append_number(out, value);
  }
  key("cmd_left");
  append_integer(out, f.cmd_left);
  key("cmd_right");
  append_integer(out, f.cmd_right);
  key("saturated");
  out += f.saturated ? "true" : "false";
  key("waypoint");
  append_integer(out, f.waypoint);
  key("k");
  out += "[[";
  for (int i = 0; i < 6; ++i) {
    if (i == 3) out += "],[";
    if (i % 3 != 0) out += ',';
    append_number(out, f.k(i / 3, i % 3));
  }
  out += "]]";
  const std::pair<std::string_view, double> last[] = {{"spectral_radius", f.spectral_radius},
                                                      {"measured_left", f.measured_left},
                                                      {"measured_right", f.measured_right},
                                                      {"tau", f.tau}};
  for (const auto& [name, value] : last) {
    key(name);
    append_number(out, value);
  }
  if (f.true_pose) {
    key("x_true");
    append_number(out, f.true_pose->x);
    key("y_true");
    append_number(out, f.true_pose->y);
    key("theta_true");
    append_number(out, f.true_pose->theta);
  }
  out += '}';
}

}  // namespace ddrive::api::reference
