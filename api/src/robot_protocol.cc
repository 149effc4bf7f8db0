#include "ddrive/api/robot_protocol.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <numbers>

namespace ddrive::api {
namespace {

constexpr std::size_t kMaxFields = 7;  // HELLO id ticks r b AUTH hmac

// Splits on runs of spaces and tabs; returns the field count, or kMaxFields + 1 when there
// are more fields than any verb takes.
std::size_t split_fields(std::string_view line, std::array<std::string_view, kMaxFields>& out) {
  std::size_t count = 0;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    if (i == line.size()) break;
    std::size_t end = i;
    while (end < line.size() && line[end] != ' ' && line[end] != '\t') ++end;
    if (count == kMaxFields) return kMaxFields + 1;
    out[count++] = line.substr(i, end - i);
    i = end;
  }
  return count;
}

template <class Int>
bool parse_int(std::string_view text, Int& value) {
  // from_chars takes no '+'; the protocol does not either.
  const char* first = text.data();
  const char* last = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(first, last, value);
  return ec == std::errc() && ptr == last;
}

// 0: ok, 1: not a number, 2: out of range (overflow or non-finite).
int parse_double(std::string_view text, double& value) {
  const char* first = text.data();
  const char* last = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(first, last, value, std::chars_format::general);
  if (ec == std::errc::result_out_of_range) return 2;
  if (ec != std::errc() || ptr != last) return 1;
  if (!std::isfinite(value)) return 2;  // "inf" and "nan" parse; they are never accepted
  return 0;
}

bool lower_hex(std::string_view text, std::size_t length) {
  return text.size() == length && std::all_of(text.begin(), text.end(), [](char c) {
           return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f');
         });
}

ParsedLine fail(LineError error) { return ParsedLine{std::nullopt, error}; }
ParsedLine succeed(RobotMessage message) {
  return ParsedLine{std::move(message), LineError::kEmpty};
}

ParsedLine parse_hello(const std::array<std::string_view, kMaxFields>& f, std::size_t n) {
  // "AUTH <hmac>" closes the line when present: 3 or 5 fields without it, 5 or 7 with it.
  std::optional<std::string_view> auth;
  if (n >= 5 && f[n - 2] == "AUTH") {
    auth = f[n - 1];
    n -= 2;
  }
  if (n != 3 && n != 5) return fail(LineError::kFieldCount);
  if (!valid_robot_id(f[1])) return fail(LineError::kBadRobotId);
  HelloMessage hello;
  hello.robot_id = std::string(f[1]);
  if (!parse_int(f[2], hello.ticks_per_rev)) return fail(LineError::kBadNumber);
  if (hello.ticks_per_rev <= 0 || hello.ticks_per_rev > kMaxTicksPerRev) {
    return fail(LineError::kOutOfRange);
  }
  if (n == 5) {
    double radius = 0.0;
    double half_track = 0.0;
    for (const auto& [text, value] : {std::pair{f[3], &radius}, std::pair{f[4], &half_track}}) {
      const int rc = parse_double(text, *value);
      if (rc == 1) return fail(LineError::kBadNumber);
      if (rc == 2 || *value <= 0.0 || *value > kMaxRobotDimension) {
        return fail(LineError::kOutOfRange);
      }
    }
    hello.wheel_radius = radius;
    hello.half_track = half_track;
  }
  if (auth) {
    if (!lower_hex(*auth, kAuthHexLength)) return fail(LineError::kBadAuth);
    hello.auth = std::string(*auth);
  }
  return succeed(std::move(hello));
}

ParsedLine parse_challenge(const std::array<std::string_view, kMaxFields>& f, std::size_t n) {
  if (n != 2) return fail(LineError::kFieldCount);
  if (!lower_hex(f[1], kNonceHexLength)) return fail(LineError::kBadNonce);
  return succeed(ChallengeMessage{std::string(f[1])});
}

ParsedLine parse_error(const std::array<std::string_view, kMaxFields>& f, std::size_t n) {
  if (n != 2) return fail(LineError::kFieldCount);
  const std::string_view reason = f[1];
  if (reason.size() > kMaxRobotIdLength || !std::all_of(reason.begin(), reason.end(), [](char c) {
        return (c >= 'a' && c <= 'z') || c == '_';
      })) {
    return fail(LineError::kBadReason);
  }
  return succeed(ErrorMessage{std::string(reason)});
}

ParsedLine parse_cmd(const std::array<std::string_view, kMaxFields>& f, std::size_t n) {
  if (n != 4) return fail(LineError::kFieldCount);
  CmdMessage cmd;
  if (!parse_int(f[1], cmd.seq) || !parse_int(f[2], cmd.left) || !parse_int(f[3], cmd.right)) {
    return fail(LineError::kBadNumber);
  }
  if (std::abs(cmd.left) > kMaxWheelCommand || std::abs(cmd.right) > kMaxWheelCommand) {
    return fail(LineError::kOutOfRange);
  }
  return succeed(cmd);
}

ParsedLine parse_enc(const std::array<std::string_view, kMaxFields>& f, std::size_t n) {
  if (n != 4 && n != 5) return fail(LineError::kFieldCount);
  EncMessage enc;
  if (!parse_int(f[1], enc.t_ms) || !parse_int(f[2], enc.left_ticks) ||
      !parse_int(f[3], enc.right_ticks)) {
    return fail(LineError::kBadNumber);
  }
  if (enc.t_ms < 0) return fail(LineError::kOutOfRange);
  if (n == 5) {
    std::uint32_t seq = 0;
    if (!parse_int(f[4], seq)) return fail(LineError::kBadNumber);
    enc.last_cmd_seq = seq;
  }
  return succeed(enc);
}

ParsedLine parse_pose(const std::array<std::string_view, kMaxFields>& f, std::size_t n) {
  if (n != 5) return fail(LineError::kFieldCount);
  PoseMessage pose;
  if (!parse_int(f[1], pose.t_ms)) return fail(LineError::kBadNumber);
  if (pose.t_ms < 0) return fail(LineError::kOutOfRange);
  for (const auto& [text, value] :
       {std::pair{f[2], &pose.x}, std::pair{f[3], &pose.y}, std::pair{f[4], &pose.theta}}) {
    const int rc = parse_double(text, *value);
    if (rc == 1) return fail(LineError::kBadNumber);
    if (rc == 2) return fail(LineError::kOutOfRange);
  }
  if (std::abs(pose.x) > kMaxRobotCoordinate || std::abs(pose.y) > kMaxRobotCoordinate ||
      std::abs(pose.theta) > std::numbers::pi + 1e-9) {
    return fail(LineError::kOutOfRange);
  }
  return succeed(pose);
}

void append_int(std::string& out, long long value) {
  std::array<char, 24> buffer;
  const auto [ptr, ec] = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  (void)ec;  // 24 chars hold any 64-bit integer
  out.append(buffer.data(), ptr);
}

void append_double(std::string& out, double value) {
  std::array<char, 32> buffer;
  const auto [ptr, ec] = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  if (ec != std::errc()) {
    out.push_back('0');
    return;
  }
  out.append(buffer.data(), ptr);
}

}  // namespace

bool valid_robot_id(std::string_view id) noexcept {
  if (id.empty() || id.size() > kMaxRobotIdLength) return false;
  return std::all_of(id.begin(), id.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
           c == '.' || c == '-';
  });
}

std::string_view line_error_name(LineError error) {
  switch (error) {
    case LineError::kEmpty:
      return "empty";
    case LineError::kTooLong:
      return "too_long";
    case LineError::kBinary:
      return "binary";
    case LineError::kUnknownVerb:
      return "unknown_verb";
    case LineError::kFieldCount:
      return "field_count";
    case LineError::kBadNumber:
      return "bad_number";
    case LineError::kOutOfRange:
      return "out_of_range";
    case LineError::kBadRobotId:
      return "bad_robot_id";
    case LineError::kBadAuth:
      return "bad_auth";
    case LineError::kBadNonce:
      return "bad_nonce";
    case LineError::kBadReason:
      return "bad_reason";
  }
  return "unknown";
}

ParsedLine parse_robot_line(std::string_view line) noexcept {
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  if (line.size() > kMaxRobotLine) return fail(LineError::kTooLong);
  for (const char c : line) {
    const auto byte = static_cast<unsigned char>(c);
    if ((byte < 0x20 && c != '\t') || byte > 0x7e) return fail(LineError::kBinary);
  }
  std::array<std::string_view, kMaxFields> fields;
  const std::size_t n = split_fields(line, fields);
  if (n == 0) return fail(LineError::kEmpty);
  if (n > kMaxFields) return fail(LineError::kFieldCount);
  try {  // only std::string's allocations (HELLO, CHALLENGE, ERR) can throw
    const std::string_view verb = fields[0];
    if (verb == "ENC") return parse_enc(fields, n);
    if (verb == "CMD") return parse_cmd(fields, n);
    if (verb == "POSE") return parse_pose(fields, n);
    if (verb == "HELLO") return parse_hello(fields, n);
    if (verb == "CHALLENGE") return parse_challenge(fields, n);
    if (verb == "ERR") return parse_error(fields, n);
  } catch (...) {
    return fail(LineError::kBadRobotId);
  }
  return fail(LineError::kUnknownVerb);
}

void append_cmd(std::string& out, std::uint32_t seq, int left, int right) {
  out.append("CMD ");
  append_int(out, seq);
  out.push_back(' ');
  append_int(out, std::clamp(left, -kMaxWheelCommand, kMaxWheelCommand));
  out.push_back(' ');
  append_int(out, std::clamp(right, -kMaxWheelCommand, kMaxWheelCommand));
  out.push_back('\n');
}

std::string format_cmd(std::uint32_t seq, int left, int right) {
  std::string out;
  out.reserve(24);
  append_cmd(out, seq, left, right);
  return out;
}

std::string format_challenge(std::string_view nonce) {
  std::string out = "CHALLENGE ";
  out.append(nonce);
  out.push_back('\n');
  return out;
}

std::string format_error(std::string_view reason) {
  std::string out = "ERR ";
  out.append(reason);
  out.push_back('\n');
  return out;
}

std::string format_enc(std::int64_t t_ms, std::int64_t left_ticks, std::int64_t right_ticks,
                       std::optional<std::uint32_t> last_cmd_seq) {
  std::string out = "ENC ";
  append_int(out, t_ms);
  out.push_back(' ');
  append_int(out, left_ticks);
  out.push_back(' ');
  append_int(out, right_ticks);
  if (last_cmd_seq) {
    out.push_back(' ');
    append_int(out, *last_cmd_seq);
  }
  out.push_back('\n');
  return out;
}

std::string format_robot_line(const RobotMessage& message) {
  struct Visitor {
    std::string operator()(const HelloMessage& m) const {
      std::string out = "HELLO " + m.robot_id + ' ';
      append_int(out, m.ticks_per_rev);
      if (m.wheel_radius && m.half_track) {
        out.push_back(' ');
        append_double(out, *m.wheel_radius);
        out.push_back(' ');
        append_double(out, *m.half_track);
      }
      if (m.auth) {
        out.append(" AUTH ");
        out.append(*m.auth);
      }
      out.push_back('\n');
      return out;
    }
    std::string operator()(const ChallengeMessage& m) const { return format_challenge(m.nonce); }
    std::string operator()(const ErrorMessage& m) const { return format_error(m.reason); }
    std::string operator()(const CmdMessage& m) const { return format_cmd(m.seq, m.left, m.right); }
    std::string operator()(const EncMessage& m) const {
      return format_enc(m.t_ms, m.left_ticks, m.right_ticks, m.last_cmd_seq);
    }
    std::string operator()(const PoseMessage& m) const {
      std::string out = "POSE ";
      append_int(out, m.t_ms);
      for (const double v : {m.x, m.y, m.theta}) {
        out.push_back(' ');
        append_double(out, v);
      }
      out.push_back('\n');
      return out;
    }
  };
  return std::visit(Visitor{}, message);
}

}  // namespace ddrive::api
