// The robot line protocol (api/robot-protocol.md): parsing and formatting, transport-neutral.
//
// Newline-terminated ASCII lines, the same over TCP and serial:
//   server -> robot  CHALLENGE <nonce>
//   robot -> server  HELLO <robot-id> <ticks-per-rev> [<wheel-radius-m> <half-track-m>]
//                          [AUTH <hmac>]
//   server -> robot  ERR <reason>
//   server -> robot  CMD <seq> <left> <right>
//   robot -> server  ENC <t-ms> <left-ticks> <right-ticks> [<last-cmd-seq>]
//   robot -> server  POSE <t-ms> <x-m> <y-m> <theta-rad>
// A malformed or overlong line is reported and dropped by the caller, never fatal.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>

namespace ddrive::api {

// [bytes], without the line terminator: the longest HELLO (a 32-character id, seven-digit
// ticks, two 22-character reals, a 64-digit AUTH) is 162.
inline constexpr std::size_t kMaxRobotLine = 192;
inline constexpr std::size_t kMaxRobotIdLength = 32;  // [chars], [A-Za-z0-9_.-]
inline constexpr std::size_t kNonceHexLength = 32;    // [hex digits], 128 bits
inline constexpr std::size_t kAuthHexLength = 64;     // [hex digits], an HMAC-SHA256
inline constexpr int kMaxWheelCommand = 255;          // [counts]
inline constexpr std::int64_t kMaxTicksPerRev = 1000000;
inline constexpr double kMaxRobotDimension = 10.0;  // [m], wheel radius and half-track
inline constexpr double kMaxRobotCoordinate = 1e6;  // [m], POSE x and y

struct HelloMessage {
  std::string robot_id;
  std::int64_t ticks_per_rev = 0;      // [ticks per wheel revolution], > 0
  std::optional<double> wheel_radius;  // [m], > 0, given together with half_track
  std::optional<double> half_track;    // [m], > 0
  // The answer to the connection's CHALLENGE: 64 lower-case hex digits (see robot_auth.h).
  std::optional<std::string> auth;
};

// Sent first on every connection: 32 lower-case hex digits, fresh per connection.
struct ChallengeMessage {
  std::string nonce;
};

// The server refuses the connection and closes it; `reason` is a lower-case word ("auth").
struct ErrorMessage {
  std::string reason;
};

struct CmdMessage {
  std::uint32_t seq = 0;
  int left = 0;   // [counts], in [-255, 255]
  int right = 0;  // [counts]
};

struct EncMessage {
  std::int64_t t_ms = 0;                      // [ms], the robot's clock, non-decreasing
  std::int64_t left_ticks = 0;                // [ticks], cumulative, signed
  std::int64_t right_ticks = 0;               // [ticks]
  std::optional<std::uint32_t> last_cmd_seq;  // the seq of the last CMD the robot applied
};

struct PoseMessage {
  std::int64_t t_ms = 0;  // [ms]
  double x = 0.0;         // [m]
  double y = 0.0;         // [m]
  double theta = 0.0;     // [rad], in [-pi, pi]
};

using RobotMessage =
    std::variant<HelloMessage, CmdMessage, EncMessage, PoseMessage, ChallengeMessage, ErrorMessage>;

enum class LineError {
  kEmpty,        // nothing but blanks
  kTooLong,      // longer than kMaxRobotLine
  kBinary,       // a byte outside printable ASCII and tab
  kUnknownVerb,  // not HELLO, CMD, ENC, POSE, CHALLENGE or ERR
  kFieldCount,   // too few or too many fields for the verb
  kBadNumber,    // a field that is not a number of the expected kind
  kOutOfRange,   // a number outside its range, or a non-finite one
  kBadRobotId,   // an empty, overlong or non-[A-Za-z0-9_.-] robot id
  kBadAuth,      // a HELLO's AUTH answer that is not 64 lower-case hex digits
  kBadNonce,     // a CHALLENGE nonce that is not 32 lower-case hex digits
  kBadReason,    // an ERR reason that is not a lower-case word
};
std::string_view line_error_name(LineError error);

struct ParsedLine {
  std::optional<RobotMessage> message;  // set when the line is well-formed
  LineError error = LineError::kEmpty;  // meaningful when message is empty
  bool ok() const { return message.has_value(); }
};

// Whether `id` can name a robot: 1 to 32 characters of [A-Za-z0-9_.-].
bool valid_robot_id(std::string_view id) noexcept;

// Parses one line without its terminator (a trailing '\r' is accepted and ignored).
// Never throws.
ParsedLine parse_robot_line(std::string_view line) noexcept;

// The line for a message, terminated by '\n'. Commands are clamped to [-255, 255].
std::string format_robot_line(const RobotMessage& message);
std::string format_cmd(std::uint32_t seq, int left, int right);
void append_cmd(std::string& out, std::uint32_t seq, int left, int right);
std::string format_challenge(std::string_view nonce);
std::string format_error(std::string_view reason);
std::string format_enc(std::int64_t t_ms, std::int64_t left_ticks, std::int64_t right_ticks,
                       std::optional<std::uint32_t> last_cmd_seq = std::nullopt);

// Splits a byte stream into lines. An overlong line is reported once, as kTooLong, and its
// remainder up to the next newline is skipped, so a stream of garbage costs bounded memory.
class LineSplitter {
 public:
  // Feeds bytes; calls on_line(std::string_view line) for each complete line (without its
  // terminator) and on_overflow() once for each overlong line.
  template <class OnLine, class OnOverflow>
  void feed(std::string_view bytes, OnLine&& on_line, OnOverflow&& on_overflow) {
    for (const char c : bytes) {
      if (c == '\n') {
        if (!skipping_) on_line(std::string_view(buffer_));
        buffer_.clear();
        skipping_ = false;
      } else if (skipping_) {
        continue;
      } else if (buffer_.size() >= kMaxRobotLine + 1) {  // +1 for a possible '\r'
        buffer_.clear();
        skipping_ = true;
        on_overflow();
      } else {
        buffer_.push_back(c);
      }
    }
  }
  std::size_t pending() const { return buffer_.size(); }

 private:
  std::string buffer_;
  bool skipping_ = false;
};

}  // namespace ddrive::api
