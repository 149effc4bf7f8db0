#include "ddrive/api/robot_protocol.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace ddrive::api {
namespace {

template <class T>
T message_as(std::string_view line) {
  const ParsedLine parsed = parse_robot_line(line);
  EXPECT_TRUE(parsed.ok()) << line << ": " << line_error_name(parsed.error);
  if (!parsed.ok() || !std::holds_alternative<T>(*parsed.message)) {
    ADD_FAILURE() << "wrong message kind for " << line;
    return T{};
  }
  return std::get<T>(*parsed.message);
}

LineError error_of(std::string_view line) {
  const ParsedLine parsed = parse_robot_line(line);
  EXPECT_FALSE(parsed.ok()) << line;
  return parsed.error;
}

TEST(RobotProtocol, ParsesHelloWithAndWithoutGeometry) {
  const auto short_hello = message_as<HelloMessage>("HELLO bot-1 1440");
  EXPECT_EQ(short_hello.robot_id, "bot-1");
  EXPECT_EQ(short_hello.ticks_per_rev, 1440);
  EXPECT_FALSE(short_hello.wheel_radius.has_value());

  const auto hello = message_as<HelloMessage>("HELLO r.2_a 360 0.0325 0.063\r");
  EXPECT_EQ(hello.robot_id, "r.2_a");
  ASSERT_TRUE(hello.wheel_radius && hello.half_track);
  EXPECT_DOUBLE_EQ(*hello.wheel_radius, 0.0325);
  EXPECT_DOUBLE_EQ(*hello.half_track, 0.063);
}

TEST(RobotProtocol, ParsesHelloWithAnAnswer) {
  const std::string answer(64, 'f');
  const auto bare = message_as<HelloMessage>("HELLO bot-1 1440 AUTH " + answer);
  EXPECT_EQ(bare.robot_id, "bot-1");
  EXPECT_FALSE(bare.wheel_radius.has_value());
  EXPECT_EQ(bare.auth, answer);
  const auto full = message_as<HelloMessage>("HELLO bot-1 1440 0.0325 0.063 AUTH " + answer + "\r");
  EXPECT_DOUBLE_EQ(*full.half_track, 0.063);
  EXPECT_EQ(full.auth, answer);
  EXPECT_FALSE(message_as<HelloMessage>("HELLO bot-1 1440").auth.has_value());

  // The answer is exactly 64 lower-case hex digits.
  EXPECT_EQ(error_of("HELLO bot-1 1440 AUTH " + std::string(63, 'a')), LineError::kBadAuth);
  EXPECT_EQ(error_of("HELLO bot-1 1440 AUTH " + std::string(65, 'a')), LineError::kBadAuth);
  EXPECT_EQ(error_of("HELLO bot-1 1440 AUTH " + std::string(64, 'A')), LineError::kBadAuth);
  EXPECT_EQ(error_of("HELLO bot-1 1440 AUTH " + std::string(64, 'g')), LineError::kBadAuth);
  EXPECT_EQ(error_of("HELLO bot-1 1440 AUTH"), LineError::kFieldCount);
  EXPECT_EQ(error_of("HELLO bot-1 1440 0.03 AUTH " + answer), LineError::kFieldCount);
  EXPECT_EQ(error_of("HELLO bot-1 1440 auth " + answer), LineError::kBadNumber);  // verbs are exact
  EXPECT_EQ(error_of("HELLO bot-1 1440 " + answer + " AUTH"), LineError::kBadNumber);
}

TEST(RobotProtocol, TheLongestHelloFitsTheLineLimit) {
  // A 32-character id, the largest ticks, reals as long as to_chars writes them, an answer.
  const HelloMessage longest{std::string(kMaxRobotIdLength, 'i'), kMaxTicksPerRev,
                             1.2345678901234567e-05, 9.8765432109876543e-05,
                             std::string(kAuthHexLength, 'e')};
  const std::string line = format_robot_line(longest);
  EXPECT_LE(line.size() - 1, kMaxRobotLine) << line;
  const auto parsed = message_as<HelloMessage>(std::string_view(line).substr(0, line.size() - 1));
  EXPECT_EQ(parsed.auth, longest.auth);
}

TEST(RobotProtocol, ParsesChallengeAndError) {
  const std::string nonce = "0123456789abcdef0123456789abcdef";
  EXPECT_EQ(message_as<ChallengeMessage>("CHALLENGE " + nonce).nonce, nonce);
  EXPECT_EQ(format_challenge(nonce), "CHALLENGE " + nonce + "\n");
  EXPECT_EQ(error_of("CHALLENGE " + nonce.substr(1)), LineError::kBadNonce);
  EXPECT_EQ(error_of("CHALLENGE " + nonce + "0"), LineError::kBadNonce);
  EXPECT_EQ(error_of("CHALLENGE"), LineError::kFieldCount);
  EXPECT_EQ(message_as<ErrorMessage>("ERR auth").reason, "auth");
  EXPECT_EQ(format_error("auth"), "ERR auth\n");
  EXPECT_EQ(error_of("ERR Auth"), LineError::kBadReason);
  EXPECT_EQ(error_of("ERR auth now"), LineError::kFieldCount);
}

TEST(RobotProtocol, ParsesCmdEncPose) {
  const auto cmd = message_as<CmdMessage>("CMD 17 -255 120");
  EXPECT_EQ(cmd.seq, 17u);
  EXPECT_EQ(cmd.left, -255);
  EXPECT_EQ(cmd.right, 120);

  const auto enc = message_as<EncMessage>("ENC 1234 -99999999999 42");
  EXPECT_EQ(enc.t_ms, 1234);
  EXPECT_EQ(enc.left_ticks, -99999999999LL);
  EXPECT_EQ(enc.right_ticks, 42);
  EXPECT_FALSE(enc.last_cmd_seq.has_value());
  EXPECT_EQ(message_as<EncMessage>("ENC 1 2 3 9").last_cmd_seq, 9u);

  const auto pose = message_as<PoseMessage>("POSE 20 1.5 -2e-1 3.14");
  EXPECT_DOUBLE_EQ(pose.x, 1.5);
  EXPECT_DOUBLE_EQ(pose.y, -0.2);
  EXPECT_DOUBLE_EQ(pose.theta, 3.14);
}

TEST(RobotProtocol, ToleratesExtraBlanks) {
  const auto cmd = message_as<CmdMessage>("  CMD\t1   2 3  ");
  EXPECT_EQ(cmd.right, 3);
}

TEST(RobotProtocol, RejectsMalformedLines) {
  EXPECT_EQ(error_of(""), LineError::kEmpty);
  EXPECT_EQ(error_of("   \r"), LineError::kEmpty);
  EXPECT_EQ(error_of("BYE now"), LineError::kUnknownVerb);
  EXPECT_EQ(error_of("enc 1 2 3"), LineError::kUnknownVerb);  // verbs are upper case
  EXPECT_EQ(error_of("ENC 1 2"), LineError::kFieldCount);
  EXPECT_EQ(error_of("ENC 1 2 3 4 5"), LineError::kFieldCount);
  EXPECT_EQ(error_of("CMD 1 2 3 4 5 6 7 8"), LineError::kFieldCount);
  EXPECT_EQ(error_of("HELLO bot"), LineError::kFieldCount);
  EXPECT_EQ(error_of("HELLO bot 360 0.03"), LineError::kFieldCount);
  EXPECT_EQ(error_of("ENC 1 2x 3"), LineError::kBadNumber);
  EXPECT_EQ(error_of("ENC 1 +2 3"), LineError::kBadNumber);
  EXPECT_EQ(error_of("ENC 1.5 2 3"), LineError::kBadNumber);
  EXPECT_EQ(error_of("CMD -1 0 0"), LineError::kBadNumber);  // seq is unsigned
  EXPECT_EQ(error_of("ENC 1 99999999999999999999 3"), LineError::kBadNumber);
  EXPECT_EQ(error_of("ENC -1 2 3"), LineError::kOutOfRange);
  EXPECT_EQ(error_of("CMD 1 256 0"), LineError::kOutOfRange);
  EXPECT_EQ(error_of("CMD 1 0 -256"), LineError::kOutOfRange);
  EXPECT_EQ(error_of("HELLO bot 0"), LineError::kOutOfRange);
  EXPECT_EQ(error_of("HELLO bot 360 -0.03 0.06"), LineError::kOutOfRange);
  EXPECT_EQ(error_of("HELLO bot 360 0.03 nan"), LineError::kOutOfRange);
  EXPECT_EQ(error_of("HELLO b/t 360"), LineError::kBadRobotId);
  EXPECT_EQ(error_of("HELLO " + std::string(33, 'a') + " 360"), LineError::kBadRobotId);
}

TEST(RobotProtocol, NeverAcceptsNonFiniteNumbers) {
  for (const char* line : {"POSE 1 nan 0 0", "POSE 1 0 inf 0", "POSE 1 0 0 -inf",
                           "POSE 1 1e309 0 0", "POSE 1 0 0 NAN", "POSE 1 0 0 infinity"}) {
    EXPECT_EQ(error_of(line), LineError::kOutOfRange) << line;
  }
  EXPECT_EQ(error_of("POSE 1 0 0 3.5"), LineError::kOutOfRange);  // theta outside [-pi, pi]
  EXPECT_EQ(error_of("POSE 1 2e6 0 0"), LineError::kOutOfRange);
}

TEST(RobotProtocol, RejectsBinaryAndOverlongLines) {
  EXPECT_EQ(error_of(std::string("ENC 1 2 3\0", 10)), LineError::kBinary);
  EXPECT_EQ(error_of("ENC 1 2 \x01"), LineError::kBinary);
  EXPECT_EQ(error_of("ENC 1 2 \xc3\xa9"), LineError::kBinary);
  EXPECT_EQ(error_of("ENC 1 2 3\r\r"), LineError::kBinary);
  EXPECT_EQ(error_of("ENC 1 2 " + std::string(kMaxRobotLine, '3')), LineError::kTooLong);
  // Exactly the limit is fine (a valid line padded with blanks).
  std::string padded = "ENC 1 2 3";
  padded.resize(kMaxRobotLine, ' ');
  EXPECT_TRUE(parse_robot_line(padded).ok());
}

TEST(RobotProtocol, FormatsWhatItParses) {
  const std::vector<RobotMessage> messages = {
      HelloMessage{"bot-7", 1440, 0.0325, 0.063, std::nullopt},
      HelloMessage{"x", 12, std::nullopt, std::nullopt, std::nullopt},
      HelloMessage{"x", 12, std::nullopt, std::nullopt, std::string(64, 'a')},
      HelloMessage{"bot-7", 1440, 0.0325, 0.063, std::string(64, '0')},
      ChallengeMessage{"00112233445566778899aabbccddeeff"},
      ErrorMessage{"auth"},
      CmdMessage{4294967295u, -255, 255},
      EncMessage{123456, -5, 7, std::nullopt},
      EncMessage{1, 2, 3, 4u},
      PoseMessage{99, 1.25, -0.5, -3.0},
  };
  for (const RobotMessage& message : messages) {
    const std::string line = format_robot_line(message);
    ASSERT_EQ(line.back(), '\n');
    const ParsedLine parsed = parse_robot_line(std::string_view(line).substr(0, line.size() - 1));
    ASSERT_TRUE(parsed.ok()) << line;
    EXPECT_EQ(format_robot_line(*parsed.message), line);
  }
}

TEST(RobotProtocol, FormatClampsCommands) {
  EXPECT_EQ(format_cmd(3, 999, -999), "CMD 3 255 -255\n");
  EXPECT_EQ(format_cmd(0, 0, 0), "CMD 0 0 0\n");
}

TEST(LineSplitter, SplitsAcrossChunksAndSkipsOverlongLines) {
  LineSplitter splitter;
  std::vector<std::string> lines;
  int overflows = 0;
  auto on_line = [&](std::string_view line) { lines.emplace_back(line); };
  auto on_overflow = [&] { ++overflows; };
  splitter.feed("ENC 1 2", on_line, on_overflow);
  splitter.feed(" 3\nENC 4 5 6\r\n", on_line, on_overflow);
  splitter.feed(std::string(10000, 'z'), on_line, on_overflow);
  EXPECT_LE(splitter.pending(), kMaxRobotLine + 1);  // bounded memory under garbage
  splitter.feed(std::string(500, 'z') + "\nENC 7 8 9\n", on_line, on_overflow);
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0], "ENC 1 2 3");
  EXPECT_EQ(lines[1], "ENC 4 5 6\r");
  EXPECT_EQ(lines[2], "ENC 7 8 9");
  EXPECT_EQ(overflows, 1);
}

}  // namespace
}  // namespace ddrive::api
