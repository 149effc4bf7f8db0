// Only enrolled robots drive as robots: the real ddrive-server over loopback, robots written by
// hand over raw sockets (to send exactly the bytes a case needs) and real ddrive-robot
// processes. Enrollment, the challenge and its refusals, revocation, take-over, the rate limit
// on failures, the policy at startup, and the new routes' bad input.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <map>
#include <set>

#include "ddrive/robot/challenge.h"
#include "robot_server_fixture.h"

namespace ddrive::test {
namespace {

// The answer a robot holding `key_hex` gives to `nonce` (robot/challenge.h; the protocol
// document's worked example pins it to the spec in robot_auth_test.cc).
std::string answer(const std::string& key_hex, const std::string& nonce, const std::string& id) {
  const auto key = robot::decode_hex(key_hex);
  EXPECT_TRUE(key.has_value()) << key_hex;
  return robot::challenge_answer(key.value_or(robot::Bytes(32)), nonce, id);
}

// A counter of /metrics, 0 when absent.
long metric(Server& server, const std::string& name) {
  const std::string text = server.get("/metrics").body;
  const auto at = text.find("\n" + name + " ");
  if (at == std::string::npos) return 0;
  return std::stol(text.substr(at + name.size() + 2));
}
long refusals(Server& server, const std::string& reason) {
  return metric(server, "ddrive_robot_auth_refused_total{reason=\"" + reason + "\"}");
}

// What a refused connection sees after its HELLO: one "ERR auth", then the end, no CMD.
void expect_refused(RawRobot& robot, const std::string& what) {
  EXPECT_EQ(robot.line(2s).value_or("(nothing)"), "ERR auth") << what;
  EXPECT_FALSE(robot.line(1s).has_value()) << what << ": a line after ERR auth";
  EXPECT_TRUE(robot.eof()) << what << ": the link stays open";
}

class RobotAuthServer : public ::testing::Test {
 protected:
  void start(std::vector<std::string> extra = {"--robot-auth", "required"}) {
    robot_port_ = free_port();
    server_ = std::make_unique<Server>(dir_.path(), robot_port_, std::move(extra), true);
    ASSERT_NE(server_->port(), 0);
  }
  void SetUp() override { start(); }

  // A raw connection that has read its challenge.
  std::unique_ptr<RawRobot> connect(std::string& nonce) {
    auto robot = std::make_unique<RawRobot>(robot_port_);
    EXPECT_TRUE(robot->connected());
    nonce = robot->challenge();
    EXPECT_EQ(nonce.size(), 32u);
    return robot;
  }
  bool connected(const std::string& id) {
    return server_->get_json("/api/v1/robots/" + id).value("connected", false);
  }
  // The ids GET /api/v1/robots lists as connected.
  std::set<std::string> connected_ids() {
    std::set<std::string> ids;
    const json list = server_->get_json("/api/v1/robots");
    for (const auto& r : list["robots"]) {
      if (r.value("connected", false)) ids.insert(r["id"].get<std::string>());
    }
    return ids;
  }
  std::vector<std::string> enrolled_args(const std::string& id, const std::string& key) {
    return robot_args(robot_port_, id, {"--key-file", write_key_file(dir_.path(), id, key)});
  }
  // The server's log so far (its stderr, read until quiet for `quiet`).
  std::string log(std::chrono::milliseconds quiet = 200ms) {
    while (const auto line = server_->process().line(quiet)) log_ += *line + "\n";
    return log_;
  }

  TempDir dir_;
  std::uint16_t robot_port_ = 0;
  std::unique_ptr<Server> server_;
  std::string log_;
};

TEST_F(RobotAuthServer, AnEnrolledRobotWithTheRightKeyIsAcceptedAndDriven) {
  const auto enrolled = server_->post("/api/v1/robots/lab-1/key", "");
  ASSERT_EQ(enrolled.status, 201) << enrolled.body;
  EXPECT_NE(enrolled.headers.find("Cache-Control: no-store"), std::string::npos);
  const json body = json::parse(enrolled.body);
  const std::string key = body["key"];
  EXPECT_EQ(key.size(), 64u);  // 256 bits, hex
  EXPECT_EQ(key.find_first_not_of("0123456789abcdef"), std::string::npos);
  EXPECT_FALSE(body["replaced"].get<bool>());
  // Known before it ever connected, with a key, not connected.
  json robot = server_->get_json("/api/v1/robots/lab-1");
  EXPECT_TRUE(robot["has_key"].get<bool>());
  EXPECT_FALSE(robot["connected"].get<bool>());
  EXPECT_FALSE(robot["authenticated"].get<bool>());

  std::string nonce;
  auto raw = connect(nonce);
  raw->send("HELLO lab-1 1000 AUTH " + answer(key, nonce, "lab-1") + "\n");
  EXPECT_EQ(raw->line(2s).value_or(""), "CMD 0 0 0");
  raw->send("ENC 0 0 0\n");
  ASSERT_TRUE(eventually([&] { return connected("lab-1"); }));
  robot = server_->get_json("/api/v1/robots/lab-1");
  EXPECT_TRUE(robot["authenticated"].get<bool>());
  EXPECT_EQ(server_->get_json("/api/v1/robots")["auth"]["tcp"], "required");
  raw->close();
  ASSERT_TRUE(eventually([&] { return !connected("lab-1"); }));

  // An emulated robot with its key file, driven by a session.
  const std::string key2 = server_->enroll("lab-2");
  Child emulator(enrolled_args("lab-2", key2));
  ASSERT_TRUE(eventually([&] { return connected("lab-2"); }));
  EXPECT_TRUE(server_->get_json("/api/v1/robots/lab-2")["authenticated"].get<bool>());
  const std::string session = server_->sine_session("lab-2");
  ASSERT_EQ(server_->post("/api/v1/sessions/" + session + "/start").status, 200);
  EXPECT_TRUE(next_moving(emulator).has_value());
  EXPECT_EQ(server_->get_json("/api/v1/sessions/" + session)["state"], "running");
  EXPECT_EQ(refusals(*server_, "wrong_answer") + refusals(*server_, "no_answer") +
                refusals(*server_, "no_key"),
            0);
}

TEST_F(RobotAuthServer, WrongKeyNoAnswerReplayAndUnenrolledIdsAreRefused) {
  const std::string key = server_->enroll("lab-3");
  const std::string other_key = robot::random_hex(32);

  // A HELLO captured from a connection that was admitted...
  std::string captured;
  {
    std::string nonce;
    auto first = connect(nonce);
    captured = "HELLO lab-3 1000 AUTH " + answer(key, nonce, "lab-3") + "\n";
    first->send(captured);
    ASSERT_EQ(first->line(2s).value_or(""), "CMD 0 0 0");
    first->close();
    ASSERT_TRUE(eventually([&] { return !connected("lab-3"); }));
  }
  struct Case {
    const char* what;
    std::function<std::string(const std::string& nonce)> hello;
  };
  const std::vector<Case> cases = {
      {"a wrong key",
       [&](const std::string& n) {
         return "HELLO lab-3 1000 AUTH " + answer(other_key, n, "lab-3") + "\n";
       }},
      {"no AUTH for an enrolled id", [](const std::string&) { return "HELLO lab-3 1000\n"; }},
      {"a replay of a captured HELLO (another connection's nonce)",
       [&](const std::string&) { return captured; }},
      {"the right key for another id",
       [&](const std::string& n) {
         return "HELLO lab-4 1000 AUTH " + answer(key, n, "lab-3") + "\n";
       }},
      {"an id without a key, with AUTH",
       [&](const std::string& n) {
         return "HELLO ghost-1 1000 AUTH " + answer(key, n, "ghost-1") + "\n";
       }},
      {"an id without a key, without AUTH",
       [](const std::string&) { return "HELLO ghost-2 1000 0.0325 0.063\n"; }},
      {"an answer that is not 64 hex digits",
       [](const std::string&) { return "HELLO lab-3 1000 AUTH " + std::string(63, 'a') + "\n"; }},
  };
  for (const Case& c : cases) {
    std::string nonce;
    auto robot = connect(nonce);
    ASSERT_TRUE(robot->send(c.hello(nonce)));
    expect_refused(*robot, c.what);
  }
  // None of them is connected, and the ids without keys left nothing behind.
  EXPECT_TRUE(connected_ids().empty());
  for (const char* id : {"ghost-1", "ghost-2", "lab-4"}) {
    EXPECT_EQ(server_->get("/api/v1/robots/" + std::string(id)).status, 404) << id;
  }
  // Counted by reason: the wrong key, the replay and the malformed answer are wrong answers;
  // no AUTH twice (an enrolled id; an id without a key under `required`); AUTH for an id
  // without a key twice (lab-4, ghost-1).
  EXPECT_EQ(refusals(*server_, "wrong_answer"), 3);
  EXPECT_EQ(refusals(*server_, "no_answer"), 2);
  EXPECT_EQ(refusals(*server_, "no_key"), 2);
  EXPECT_EQ(server_->get_json("/api/v1/robots")["auth"]["refused"], 7);
  // Logged with the peer's address and the id it claimed; never the key nor an answer.
  const std::string text = log();
  EXPECT_NE(text.find("refused 127.0.0.1:"), std::string::npos) << text;
  EXPECT_NE(text.find("claiming 'lab-3': wrong_answer"), std::string::npos) << text;
  EXPECT_NE(text.find("claiming 'ghost-1': no_key"), std::string::npos) << text;
  EXPECT_EQ(text.find(key), std::string::npos);
  EXPECT_EQ(text.find(captured.substr(22, 64)), std::string::npos);

  // The right answer on a fresh connection still works.
  std::string nonce;
  auto good = connect(nonce);
  good->send("HELLO lab-3 1000 AUTH " + answer(key, nonce, "lab-3") + "\n");
  EXPECT_EQ(good->line(2s).value_or(""), "CMD 1 0 0");
}

TEST_F(RobotAuthServer, ARevokedKeyDropsTheRobotFaultsItsSessionAndStopsWorking) {
  const std::string key = server_->enroll("rev-1");
  Child emulator(enrolled_args("rev-1", key));
  ASSERT_TRUE(eventually([&] { return connected("rev-1"); }));
  const std::string session = server_->sine_session("rev-1");
  ASSERT_EQ(server_->post("/api/v1/sessions/" + session + "/start").status, 200);
  ASSERT_TRUE(next_moving(emulator).has_value());

  ASSERT_EQ(server_->del("/api/v1/robots/rev-1/key").status, 204);
  // 0 0 is the last command, then the link closes.
  const auto zero = next_zero(emulator);
  ASSERT_TRUE(zero.has_value());
  std::optional<TracedCommand> after;
  bool dropped = false;
  while (const auto line = emulator.line(2s)) {
    if (line->find(" disconnected ") != std::string::npos) {
      dropped = true;
      break;
    }
    const auto f = fields(*line);
    if (f.size() == 6 && f[2] == "cmd") after = TracedCommand{0, std::stol(f[3]), 0, 0};
  }
  EXPECT_TRUE(dropped);
  EXPECT_FALSE(after.has_value()) << "a command after the 0 0, seq " << after->seq;
  json state;
  ASSERT_TRUE(eventually([&] {
    state = server_->get_json("/api/v1/sessions/" + session);
    return state.value("state", "") == "faulted";
  }));
  const json robot = server_->get_json("/api/v1/robots/rev-1");
  EXPECT_FALSE(robot["has_key"].get<bool>());
  EXPECT_FALSE(robot["connected"].get<bool>());
  // It dials in again with the revoked key (every 100 ms): refused each time, never connected.
  ASSERT_TRUE(emulator.line_with(" refused auth", 3s).has_value());
  EXPECT_FALSE(connected("rev-1"));
  EXPECT_GE(refusals(*server_, "no_key"), 1);
  EXPECT_EQ(server_->del("/api/v1/robots/rev-1/key").status, 404);  // nothing left to revoke
}

TEST_F(RobotAuthServer, ANewKeyReplacesTheOldOneAndDropsTheRobotUsingIt) {
  const std::string old_key = server_->enroll("rot-1");
  std::string nonce;
  auto robot = connect(nonce);
  robot->send("HELLO rot-1 1000 AUTH " + answer(old_key, nonce, "rot-1") + "\n");
  ASSERT_EQ(robot->line(2s).value_or(""), "CMD 0 0 0");
  const auto replaced = server_->post("/api/v1/robots/rot-1/key", "");
  ASSERT_EQ(replaced.status, 200) << replaced.body;
  const json body = json::parse(replaced.body);
  EXPECT_TRUE(body["replaced"].get<bool>());
  const std::string new_key = body["key"];
  EXPECT_NE(new_key, old_key);
  EXPECT_EQ(robot->line(2s).value_or(""), "CMD 1 0 0");  // stopped, then dropped
  EXPECT_FALSE(robot->line(2s).has_value());
  EXPECT_TRUE(robot->eof());
  auto stale = connect(nonce);
  stale->send("HELLO rot-1 1000 AUTH " + answer(old_key, nonce, "rot-1") + "\n");
  expect_refused(*stale, "the replaced key");
  auto fresh = connect(nonce);
  fresh->send("HELLO rot-1 1000 AUTH " + answer(new_key, nonce, "rot-1") + "\n");
  EXPECT_EQ(fresh->line(2s).value_or(""), "CMD 2 0 0");
}

TEST_F(RobotAuthServer, TheIdOfAConnectedAuthenticatedRobotCannotBeTakenOver) {
  const std::string key = server_->enroll("real-1");
  std::string nonce;
  auto real = connect(nonce);
  real->send("HELLO real-1 1000 AUTH " + answer(key, nonce, "real-1") + "\n");
  ASSERT_EQ(real->line(2s).value_or(""), "CMD 0 0 0");
  ASSERT_TRUE(eventually([&] { return connected("real-1"); }));

  auto bare = connect(nonce);
  bare->send("HELLO real-1 1000\n");
  expect_refused(*bare, "no AUTH");
  auto guess = connect(nonce);
  guess->send("HELLO real-1 1000 AUTH " + answer(robot::random_hex(32), nonce, "real-1") + "\n");
  expect_refused(*guess, "a guessed key");
  // Even the right key does not take a connected robot's link: closed without a command.
  const long duplicates = metric(*server_, "ddrive_robot_connections_refused_total");
  auto twin = connect(nonce);
  twin->send("HELLO real-1 1000 AUTH " + answer(key, nonce, "real-1") + "\n");
  EXPECT_FALSE(twin->line(2s).has_value());
  EXPECT_TRUE(twin->eof());
  EXPECT_EQ(metric(*server_, "ddrive_robot_connections_refused_total"), duplicates + 1);
  // The real robot keeps its link: the software stop reaches it, and only it.
  ASSERT_EQ(server_->post("/api/v1/estop", R"({"engaged": true})").status, 200);
  EXPECT_EQ(real->line(2s).value_or(""), "CMD 1 0 0");
  EXPECT_EQ(connected_ids(), std::set<std::string>{"real-1"});
  EXPECT_TRUE(server_->get_json("/api/v1/robots/real-1")["authenticated"].get<bool>());
}

TEST_F(RobotAuthServer, RepeatedFailuresFromOneAddressAreRateLimited) {
  server_.reset();
  start({"--robot-auth", "required", "--robot-auth-failures", "3"});
  const std::string key = server_->enroll("lim-1");
  for (int i = 0; i < 3; ++i) {
    std::string nonce;
    auto robot = connect(nonce);
    robot->send("HELLO lim-1 1000 AUTH " + std::string(64, '0') + "\n");
    expect_refused(*robot, "a wrong answer");
  }
  // The budget is spent: refused at once, without a challenge, even with the right key (an
  // attacker's guesses are what is limited; the address is all the bridge knows).
  RawRobot limited(robot_port_);
  EXPECT_EQ(limited.line(2s).value_or(""), "ERR auth");
  EXPECT_FALSE(limited.line(1s).has_value());
  EXPECT_TRUE(limited.eof());
  EXPECT_EQ(refusals(*server_, "wrong_answer"), 3);
  EXPECT_EQ(refusals(*server_, "rate_limited"), 1);
  const std::string text = log();
  EXPECT_NE(text.find("too many wrong answers from the address of 127.0.0.1:"), std::string::npos)
      << text;
  // The limit is per address (and refills at 3 a minute: robot_auth_test.cc measures it).
  EXPECT_FALSE(connected("lim-1"));
}

TEST_F(RobotAuthServer, OffIsForLoopbackOnlyAndSaysSo) {
  server_.reset();
  // Off on the network: refused at startup.
  {
    Child refused(
        {kServerExe, "--port", "0", "--robot-bind", "0.0.0.0", "--robot-port", "0", "--robot-auth",
         "off", "--token", kToken, "--data-dir", (dir_.path() / "a").string()},
        true);
    EXPECT_TRUE(refused.line_with("off is allowed on loopback only", 10s).has_value());
    const auto status = refused.wait(10s);
    ASSERT_TRUE(status);
    EXPECT_TRUE(WIFEXITED(*status) && WEXITSTATUS(*status) == 1);
  }
  // On the network by default: required.
  {
    Child lan({kServerExe, "--port", "0", "--robot-bind", "0.0.0.0", "--robot-port", "0", "--token",
               kToken, "--data-dir", (dir_.path() / "b").string()});
    const auto line = lan.line(10s);
    ASSERT_TRUE(line && line->find("127.0.0.1:") != std::string::npos);
    const auto port =
        static_cast<std::uint16_t>(std::stoi(line->substr(line->find("127.0.0.1:") + 10)));
    const json robots = json::parse(http(port, "GET", "/api/v1/robots", kToken).body);
    EXPECT_EQ(robots["auth"]["tcp"], "required");
    EXPECT_EQ(robots["auth"]["serial"], "off");
  }
  // On loopback, off by default, and the log says so.
  start({});
  EXPECT_NE(log().find("authentication is off"), std::string::npos) << log_;
  EXPECT_EQ(server_->get_json("/api/v1/robots")["auth"]["tcp"], "off");
  // A robot without a key may connect then, unauthenticated...
  std::string nonce;
  auto keyless = connect(nonce);
  keyless->send("HELLO free-1 1000\n");
  EXPECT_EQ(keyless->line(2s).value_or(""), "CMD 0 0 0");
  ASSERT_TRUE(eventually([&] { return connected("free-1"); }));
  EXPECT_FALSE(server_->get_json("/api/v1/robots/free-1")["authenticated"].get<bool>());
  // ...but an enrolled id always needs its key, and enrolling drops the keyless link.
  const std::string key = server_->enroll("free-1");
  EXPECT_EQ(keyless->line(2s).value_or(""), "CMD 1 0 0");
  EXPECT_FALSE(keyless->line(1s).has_value());
  auto again = connect(nonce);
  again->send("HELLO free-1 1000\n");
  expect_refused(*again, "no AUTH for an enrolled id under off");
  auto keyed = connect(nonce);
  keyed->send("HELLO free-1 1000 AUTH " + answer(key, nonce, "free-1") + "\n");
  EXPECT_EQ(keyed->line(2s).value_or(""), "CMD 2 0 0");
  ASSERT_TRUE(eventually([&] { return connected("free-1"); }));
  EXPECT_TRUE(server_->get_json("/api/v1/robots/free-1")["authenticated"].get<bool>());
}

TEST_F(RobotAuthServer, AKeyIsReturnedOnceAndKeptOwnerOnly) {
  server_.reset();
  start({"--robot-auth", "required", "--log-level", "trace"});
  const std::string key = server_->enroll("sec-1");
  ASSERT_EQ(key.size(), 64u);
  std::string nonce;
  auto robot = connect(nonce);
  robot->send("HELLO sec-1 1000 AUTH " + answer(key, nonce, "sec-1") + "\n");
  ASSERT_EQ(robot->line(2s).value_or(""), "CMD 0 0 0");
  for (const char* target : {"/api/v1/robots", "/api/v1/robots/sec-1", "/metrics",
                             "/api/v1/robots/sec-1/calibrations"}) {
    EXPECT_EQ(server_->get(target).body.find(key), std::string::npos) << target;
  }
  // The database holds it, readable by the owner only (its WAL too), and survives a restart.
  for (const char* file : {"ddrive.sqlite3", "ddrive.sqlite3-wal"}) {
    struct stat st {};
    ASSERT_EQ(::stat((dir_.path() / file).c_str(), &st), 0) << file;
    EXPECT_EQ(st.st_mode & 0777, 0600u) << file;
  }
  robot->close();
  server_->process().kill(SIGTERM);
  server_->process().wait(20s);
  EXPECT_EQ(log().find(key), std::string::npos);  // not in a log line, at trace level
  start({"--robot-auth", "required"});
  auto back = connect(nonce);
  back->send("HELLO sec-1 1000 AUTH " + answer(key, nonce, "sec-1") + "\n");
  EXPECT_EQ(back->line(2s).value_or(""), "CMD 0 0 0");
}

TEST_F(RobotAuthServer, TheEmulatedRobotTakesItsKeyFromTheCommandLineOrAFile) {
  const std::string key = server_->enroll("cli-1");
  const auto exit_code = [](const std::vector<std::string>& args) {
    Child child(args);
    const auto status = child.wait(5s);
    return status && WIFEXITED(*status) ? WEXITSTATUS(*status) : -1;
  };
  const std::string port = std::to_string(robot_port_);
  EXPECT_EQ(exit_code({kRobotExe, "--port", port, "--id", "cli-1", "--key", "xyz"}), 2);
  EXPECT_EQ(exit_code({kRobotExe, "--port", port, "--id", "cli-1", "--key", key.substr(0, 30)}),
            2);  // 15 bytes: shorter than 128 bits
  EXPECT_EQ(exit_code({kRobotExe, "--port", port, "--count", "2", "--key", key}), 2);
  EXPECT_EQ(exit_code({kRobotExe, "--port", port, "--key", key, "--key-file", "/dev/null"}), 2);
  const fs::path fleet = dir_.path() / "fleet.keys";
  {
    std::ofstream out(fleet);
    out << "# the fleet's keys\n\nfleet-1 " << server_->enroll("fleet-1") << "\n";
  }
  EXPECT_EQ(exit_code({kRobotExe, "--port", port, "--id", "fleet", "--count", "2", "--key-file",
                       fleet.string()}),
            2);  // no key for fleet-2
  {
    std::ofstream out(fleet, std::ios::app);
    out << "fleet-2 " << server_->enroll("fleet-2") << "\n";
  }
  Child one(robot_args(robot_port_, "cli-1", {"--key", key}));
  Child two(robot_args(robot_port_, "fleet", {"--count", "2", "--key-file", fleet.string()}));
  ASSERT_TRUE(eventually([&] { return connected_ids().size() == 3; }));
  for (const char* id : {"cli-1", "fleet-1", "fleet-2"}) {
    EXPECT_TRUE(server_->get_json("/api/v1/robots/" + std::string(id))["authenticated"].get<bool>())
        << id;
  }
}

TEST_F(RobotAuthServer, TheKeyRoutesRefuseBadInputWithProblems) {
  const auto is_problem = [](const HttpResponse& r) {
    return r.headers.find("application/problem+json") != std::string::npos &&
           json::parse(r.body, nullptr, false).contains("detail");
  };
  for (const std::string& id :
       std::vector<std::string>{"bad!id", std::string(33, 'a'), "sp%20ace"}) {
    for (const char* method : {"POST", "DELETE"}) {
      const auto r = http(server_->port(), method, "/api/v1/robots/" + id + "/key", kToken, "");
      EXPECT_EQ(r.status, 422) << method << " " << id << " " << r.body;
      EXPECT_TRUE(is_problem(r)) << r.headers << r.body;
      EXPECT_NE(r.body.find("robot id"), std::string::npos) << r.body;
    }
  }
  for (const char* method : {"GET", "PUT", "PATCH"}) {
    const auto r = http(server_->port(), method, "/api/v1/robots/lab-1/key", kToken, "");
    EXPECT_EQ(r.status, 405) << method;
    EXPECT_TRUE(is_problem(r)) << method;
    EXPECT_NE(r.headers.find("Allow: POST, DELETE"), std::string::npos) << r.headers;
  }
  const auto missing = server_->del("/api/v1/robots/lab-1/key");
  EXPECT_EQ(missing.status, 404);
  EXPECT_TRUE(is_problem(missing));
  const auto anonymous = http(server_->port(), "POST", "/api/v1/robots/lab-1/key", "", "");
  EXPECT_EQ(anonymous.status, 401);
  EXPECT_TRUE(is_problem(anonymous));
  // None of them enrolled anything.
  EXPECT_TRUE(server_->get_json("/api/v1/robots")["robots"].empty());
}

}  // namespace
}  // namespace ddrive::test
