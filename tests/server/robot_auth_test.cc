// The challenge's answer and the admission rules without sockets: HMAC-SHA256 against RFC 4231
// and against the worked example of api/robot-protocol.md (read from the document itself), the
// rules of robot_auth.h case by case, and the failure budget on a clock of the test's own.
#include "ddrive/robot/robot_auth.h"

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <map>
#include <sstream>

#include "ddrive/api/robot_protocol.h"
#include "ddrive/robot/challenge.h"

namespace ddrive::robot {
namespace {

using namespace std::chrono_literals;

TEST(Challenge, IsHmacSha256OfNonceSpaceId) {
  // RFC 4231 test case 2: key "Jefe", data "what do ya want for nothing?"; split at its first
  // space, the data is a nonce "what" and an id "do ya want for nothing?".
  const Bytes jefe = {'J', 'e', 'f', 'e'};
  EXPECT_EQ(challenge_message("what", "do ya want for nothing?"), "what do ya want for nothing?");
  EXPECT_EQ(challenge_answer(jefe, "what", "do ya want for nothing?"),
            "5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843");
}

// The fields of the worked example's first code block: "key", "nonce", "id", "signed", "hmac";
// and the lines of its second ("server CHALLENGE ...", "robot HELLO ...").
struct WorkedExample {
  std::map<std::string, std::string> fields;
  std::vector<std::string> conversation;
};

WorkedExample read_worked_example() {
  std::ifstream in(DDRIVE_PROTOCOL_DOC);
  const std::string doc{std::istreambuf_iterator<char>(in), {}};
  WorkedExample example;
  const auto section = doc.find("### Worked example");
  if (section == std::string::npos) return example;
  std::istringstream lines(doc.substr(section));
  int block = 0;  // code blocks seen
  bool inside = false;
  for (std::string line; std::getline(lines, line) && block < 2;) {
    if (line.starts_with("```")) {
      if (inside) ++block;
      inside = !inside;
      continue;
    }
    if (!inside) continue;
    if (block == 0) {
      const auto space = line.find(' ');
      const auto value = line.find_first_not_of(' ', space);
      if (space != std::string::npos && value != std::string::npos) {
        example.fields[line.substr(0, space)] = line.substr(value);
      }
    } else {
      example.conversation.push_back(line);
    }
  }
  return example;
}

TEST(Challenge, TheProtocolDocumentsWorkedExampleHolds) {
  const WorkedExample example = read_worked_example();
  auto& f = example.fields;
  for (const char* name : {"key", "nonce", "id", "signed", "hmac"}) {
    ASSERT_TRUE(f.contains(name)) << "the worked example has no '" << name << "' line";
  }
  const auto key = decode_key(f.at("key"));
  ASSERT_TRUE(key.has_value());
  EXPECT_EQ(key->size(), kKeyBytes);  // as enrollment makes them
  EXPECT_EQ(f.at("nonce").size(), api::kNonceHexLength);
  EXPECT_EQ(challenge_message(f.at("nonce"), f.at("id")), f.at("signed"));
  EXPECT_EQ(challenge_answer(*key, f.at("nonce"), f.at("id")), f.at("hmac"));
  EXPECT_TRUE(answer_matches(*key, f.at("nonce"), f.at("id"), f.at("hmac")));

  // The conversation is what the codec writes and reads, with the same answer in the HELLO,
  // and the bridge's rules admit it.
  ASSERT_EQ(example.conversation.size(), 3u);
  EXPECT_EQ(example.conversation[0],
            "server " + api::format_challenge(f.at("nonce"))
                            .substr(0, api::format_challenge(f.at("nonce")).size() - 1));
  const std::string robot_line =
      example.conversation[1].substr(example.conversation[1].find("HELLO"));
  const api::ParsedLine parsed = api::parse_robot_line(robot_line);
  ASSERT_TRUE(parsed.ok()) << robot_line;
  const auto& hello = std::get<api::HelloMessage>(*parsed.message);
  EXPECT_EQ(hello.robot_id, f.at("id"));
  EXPECT_EQ(hello.auth, f.at("hmac"));
  RobotAuth auth;
  auth.set_policy("tcp", AuthPolicy::kRequired);
  auth.set_key(f.at("id"), *key);
  const AuthVerdict verdict = auth.check(hello, f.at("nonce"), "tcp");
  EXPECT_FALSE(verdict.refusal.has_value());
  EXPECT_TRUE(verdict.authenticated);
  EXPECT_EQ(example.conversation[2], "server CMD 0 0 0");
}

TEST(Challenge, AnyChangeMakesTheAnswerWrong) {
  const Bytes key = *decode_hex(std::string(64, '7'));
  const std::string nonce = "0123456789abcdef0123456789abcdef";
  const std::string right = challenge_answer(key, nonce, "r-1");
  EXPECT_TRUE(answer_matches(key, nonce, "r-1", right));
  for (std::size_t i = 0; i < right.size(); i += 7) {  // a digit anywhere
    std::string wrong = right;
    wrong[i] = wrong[i] == '0' ? '1' : '0';
    EXPECT_FALSE(answer_matches(key, nonce, "r-1", wrong)) << i;
  }
  EXPECT_FALSE(answer_matches(key, "1123456789abcdef0123456789abcdef", "r-1", right));  // nonce
  EXPECT_FALSE(answer_matches(key, nonce, "r-2", right));                               // id
  Bytes other = key;
  other.back() ^= 1;
  EXPECT_FALSE(answer_matches(other, nonce, "r-1", right));  // key
  EXPECT_FALSE(answer_matches(key, nonce, "r-1", right.substr(2)));
  EXPECT_FALSE(answer_matches(key, nonce, "r-1", ""));
  EXPECT_FALSE(answer_matches(key, nonce, "r-1", std::string(64, 'z')));
}

TEST(Challenge, RandomHexAndKeys) {
  const std::string a = random_hex(kNonceBytes);
  EXPECT_EQ(a.size(), 32u);
  EXPECT_EQ(a.find_first_not_of("0123456789abcdef"), std::string::npos);
  EXPECT_NE(a, random_hex(kNonceBytes));  // 2^-128 to fail
  EXPECT_EQ(encode_hex(*decode_hex("00fFa5")), "00ffa5");
  EXPECT_FALSE(decode_hex("abc").has_value());
  EXPECT_FALSE(decode_hex("zz").has_value());
  EXPECT_FALSE(decode_key(std::string(30, 'a')).has_value());  // 15 bytes: too short
  EXPECT_TRUE(decode_key(std::string(32, 'a')).has_value());   // 16 bytes, 128 bits
}

api::HelloMessage hello(const std::string& id, std::optional<std::string> answer) {
  return api::HelloMessage{id, 1000, std::nullopt, std::nullopt, std::move(answer)};
}

TEST(RobotAuth, AdmitsByPolicyKeyAndAnswer) {
  const std::string nonce = "00112233445566778899aabbccddeeff";
  const Bytes key = *decode_hex(std::string(64, 'c'));
  const std::string right = challenge_answer(key, nonce, "keyed");
  const std::string wrong = challenge_answer(key, "ffeeddccbbaa99887766554433221100", "keyed");
  struct Case {
    AuthPolicy policy;
    const char* id;
    std::optional<std::string> answer;
    std::optional<AuthRefusal> refusal;
    bool authenticated;
  };
  const std::vector<Case> cases = {
      {AuthPolicy::kRequired, "keyed", right, std::nullopt, true},
      {AuthPolicy::kRequired, "keyed", wrong, AuthRefusal::kWrongAnswer, false},
      {AuthPolicy::kRequired, "keyed", std::nullopt, AuthRefusal::kNoAnswer, false},
      {AuthPolicy::kRequired, "free", right, AuthRefusal::kNoKey, false},
      {AuthPolicy::kRequired, "free", std::nullopt, AuthRefusal::kNoAnswer, false},
      {AuthPolicy::kOff, "keyed", right, std::nullopt, true},
      {AuthPolicy::kOff, "keyed", wrong, AuthRefusal::kWrongAnswer, false},
      {AuthPolicy::kOff, "keyed", std::nullopt, AuthRefusal::kNoAnswer, false},  // enrolled
      {AuthPolicy::kOff, "free", right, AuthRefusal::kNoKey, false},
      {AuthPolicy::kOff, "free", std::nullopt, std::nullopt, false},
  };
  for (const Case& c : cases) {
    RobotAuth auth;
    auth.set_key("keyed", key);
    auth.set_policy("serial", c.policy);  // the policy is per transport
    auth.set_policy("tcp", c.policy == AuthPolicy::kOff ? AuthPolicy::kRequired : AuthPolicy::kOff);
    const AuthVerdict verdict = auth.check(hello(c.id, c.answer), nonce, "serial");
    const std::string what = std::string(policy_name(c.policy)) + " " + c.id +
                             (c.answer ? (*c.answer == right ? " right" : " wrong") : " none");
    EXPECT_EQ(verdict.refusal, c.refusal) << what;
    EXPECT_EQ(verdict.authenticated, c.authenticated) << what;
  }
  RobotAuth auth;
  auth.set_key("keyed", key);
  EXPECT_TRUE(auth.has_key("keyed"));
  EXPECT_TRUE(auth.remove_key("keyed"));
  EXPECT_FALSE(auth.remove_key("keyed"));
  EXPECT_EQ(auth.check(hello("keyed", right), nonce, "tcp").refusal, AuthRefusal::kNoKey);
}

TEST(RobotAuth, FailuresSpendABudgetThatRefillsPerMinute) {
  RobotAuth auth;
  auth.set_failure_limit(3);  // 3 wrong answers, refilling at 3 a minute: one per 20 s
  const auto t0 = RobotAuth::Clock::now();
  const std::string a = "10.0.0.7";
  EXPECT_FALSE(auth.limited(a, t0));
  EXPECT_FALSE(auth.refuse(a, AuthRefusal::kWrongAnswer, t0));
  EXPECT_FALSE(auth.refuse(a, AuthRefusal::kNoKey, t0));
  EXPECT_FALSE(auth.limited(a, t0));
  EXPECT_TRUE(auth.refuse(a, AuthRefusal::kNoAnswer, t0));  // the third spends it
  EXPECT_TRUE(auth.limited(a, t0));
  EXPECT_FALSE(auth.limited("10.0.0.8", t0));  // per address
  // Refusals of a limited address count, but do not spend what refills.
  for (int i = 0; i < 100; ++i) auth.refuse(a, AuthRefusal::kRateLimited, t0 + 10s);
  EXPECT_EQ(auth.refused(AuthRefusal::kRateLimited), 100u);
  EXPECT_TRUE(auth.limited(a, t0 + 19s));   // 19 s x 3/60 = 0.95 of a failure
  EXPECT_FALSE(auth.limited(a, t0 + 20s));  // one failure's worth
  EXPECT_TRUE(auth.refuse(a, AuthRefusal::kWrongAnswer, t0 + 20s));
  EXPECT_TRUE(auth.limited(a, t0 + 20s));
  EXPECT_FALSE(auth.limited(a, t0 + 20s + 60s));  // full again after a minute
  EXPECT_EQ(auth.refused_total(), 104u);
  EXPECT_EQ(auth.refused(AuthRefusal::kWrongAnswer), 2u);

  RobotAuth unlimited;
  unlimited.set_failure_limit(0);
  for (int i = 0; i < 1000; ++i) unlimited.refuse(a, AuthRefusal::kWrongAnswer, t0);
  EXPECT_FALSE(unlimited.limited(a, t0));
}

TEST(RobotAuth, CountsFailuresAgainstTheAddressNotThePort) {
  EXPECT_EQ(peer_address("tcp", "10.0.0.7:51234"), "10.0.0.7");
  EXPECT_EQ(peer_address("tcp", "::1:51234"), "::1");
  EXPECT_EQ(peer_address("serial", "/dev/ttyUSB0"), "/dev/ttyUSB0");
}

}  // namespace
}  // namespace ddrive::robot
