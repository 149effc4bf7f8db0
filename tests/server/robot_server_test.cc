// Robots through the real ddrive-server over loopback, against real ddrive-robot processes:
// calibration over REST, restart after kill -9, the sinusoidal waypoint path, and every
// safety case with the time until the robot applies 0 0. The server requires keys and the
// robots are enrolled, as in a lab (robot_auth_server_test.cc has the refusals).
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <thread>

#include "ddrive/robot/challenge.h"
#include "enrolled_robots_fixture.h"
#include "server_harness.h"

namespace ddrive::test {
namespace {

std::string integrity_check(const fs::path& file) {
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(file.c_str(), &db, SQLITE_OPEN_READWRITE, nullptr) != SQLITE_OK) {
    sqlite3_close(db);
    return "cannot open";
  }
  sqlite3_stmt* stmt = nullptr;
  sqlite3_prepare_v2(db, "PRAGMA integrity_check", -1, &stmt, nullptr);
  std::string out;
  while (sqlite3_step(stmt) == SQLITE_ROW)
    out += reinterpret_cast<const char*>(sqlite3_column_text(stmt, 0));
  sqlite3_finalize(stmt);
  sqlite3_close(db);
  return out;
}

json wait_session_end(Server& server, const std::string& id, std::chrono::milliseconds timeout) {
  json session;
  eventually(
      [&] {
        session = server.get_json("/api/v1/sessions/" + id);
        const std::string state = session.value("state", "");
        return state == "finished" || state == "stopped" || state == "faulted";
      },
      timeout);
  return session;
}

// Per wheel and direction, different from the report's defaults.
const std::vector<std::string> kKnownMotors = {
    "--left-forward", "12:90",           "--left-reverse", "14:110",        "--right-forward",
    "13.5:95",        "--right-reverse", "12.5:105",       "--battery-sag", "0"};

// A server on `dir` with robot cal-1 (kKnownMotors) enrolled and connected: its calibration
// over REST to done, one job at a time, its progress never going back, then the server killed
// with SIGKILL right after the 200 that acknowledged it. `robot` is the emulator, left running;
// `acknowledged` what the 200 said.
void calibrate_then_kill(const fs::path& dir, std::uint16_t robot_port,
                         std::unique_ptr<Child>& robot, json& acknowledged) {
  Server server(dir, robot_port);
  ASSERT_NE(server.port(), 0);
  EXPECT_NE(server.bridge_line().find(std::to_string(robot_port)), std::string::npos);
  const std::string key_file = write_key_file(dir, "cal-1", server.enroll("cal-1"));
  std::vector<std::string> args = robot_args(robot_port, "cal-1", kKnownMotors);
  args.insert(args.end(), {"--key-file", key_file});
  robot = std::make_unique<Child>(args);
  ASSERT_TRUE(eventually(
      [&] { return server.get_json("/api/v1/robots/cal-1").value("connected", false); }));
  EXPECT_EQ(server.get("/api/v1/robots/cal-1/calibration").status, 404);
  const auto started = server.post("/api/v1/robots/cal-1/calibration",
                                   R"({"settle_time": 0.2, "measure_time": 0.3})");
  ASSERT_EQ(started.status, 202) << started.body;
  EXPECT_NE(started.headers.find("/api/v1/robots/cal-1/calibration/job"), std::string::npos);
  EXPECT_EQ(server.post("/api/v1/robots/cal-1/calibration").status, 409);  // one at a time
  double progress = 0.0;
  json job;
  ASSERT_TRUE(eventually(
      [&] {
        job = server.get_json("/api/v1/robots/cal-1/calibration/job");
        EXPECT_GE(job.value("progress", 0.0), progress);  // never goes back
        progress = job.value("progress", 0.0);
        return job.value("state", "") == "done" || job.value("state", "") == "failed";
      },
      60s));
  ASSERT_EQ(job["state"], "done") << job.dump();
  const auto answer = server.get("/api/v1/robots/cal-1/calibration");
  ASSERT_EQ(answer.status, 200);
  server.process().kill(SIGKILL);  // right after the 200
  server.process().wait();
  acknowledged = json::parse(answer.body);
}

// Each wheel's and direction's deadband within 3 counts and slope within 3 % of kKnownMotors.
void expect_known_motors(const json& calibration) {
  struct Expected {
    const char* wheel;
    const char* direction;
    double slope;
    double deadband;
  };
  for (const Expected& e :
       {Expected{"left", "forward", 12, 90}, Expected{"left", "reverse", 14, 110},
        Expected{"right", "forward", 13.5, 95}, Expected{"right", "reverse", 12.5, 105}}) {
    const json& c = calibration[e.wheel][e.direction];
    const double l = c["deadband"];
    const double slope = c["slope"];
    std::printf(
        "REST calibration %-5s %-7s L %5.1f (error %+4.1f counts)  slope %6.3f (error %+5.2f%%)"
        "  omega_255 %.3f rad/s  residual %.4f rad/s\n",
        e.wheel, e.direction, l, l - e.deadband, slope, 100 * (slope - e.slope) / e.slope,
        c["omega_255"].get<double>(), c["residual"].get<double>());
    EXPECT_NEAR(l, e.deadband, 3.0);
    EXPECT_NEAR(slope, e.slope, 0.03 * e.slope);
  }
}

// The emulated robot reconnects with its key, which the store kept; its first command from
// the new server is 0 0.
void expect_reconnected(Server& server, Child& robot) {
  ASSERT_TRUE(robot.line_with(" connected", 5s));
  const auto first = next_command(robot, 2s);
  ASSERT_TRUE(first);
  EXPECT_TRUE(first->zero());
  ASSERT_TRUE(eventually(
      [&] { return server.get_json("/api/v1/robots/cal-1").value("connected", false); }));
  EXPECT_TRUE(server.get_json("/api/v1/robots/cal-1")["authenticated"].get<bool>());
}

// Session `id`'s run on cal-1 is recorded with its frames (as it went; its end with the next
// batch), listed by its plant, mode and robot, and summarized.
void expect_recorded(Server& server, const std::string& id, const json& config,
                     const json& metrics) {
  ASSERT_TRUE(eventually([&] {
    const json runs = server.get_json("/api/v1/runs")["runs"];
    return !runs.empty() && runs[0]["state"] != "running";
  }));
  const json run = server.get_json("/api/v1/runs")["runs"][0];
  EXPECT_EQ(run["session"], id);
  EXPECT_EQ(run["robot"], "cal-1");
  EXPECT_EQ(run["frames"], metrics["steps"]);
  // The list names the plant and the mode, and summarizes the config: the path's waypoints
  // as their count.
  EXPECT_EQ(run["plant"], "robot");
  EXPECT_EQ(run["mode"], "path");
  EXPECT_EQ(run["summary"]["path"]["waypoint_count"], config["path"]["waypoints"].size());
  EXPECT_FALSE(run["summary"]["path"].contains("waypoints"));
  EXPECT_FALSE(run["summary"].contains("trajectory"));
  EXPECT_EQ(run["summary"]["lqr"], config["lqr"]);
  EXPECT_EQ(server.get_json("/api/v1/runs?plant=robot&robot=cal-1&mode=path")["runs"].size(), 1u);
  EXPECT_TRUE(server.get_json("/api/v1/runs?plant=ideal")["runs"].empty());
  EXPECT_TRUE(server.get_json("/api/v1/runs?robot=cal-2")["runs"].empty());
  EXPECT_EQ(server.get_json("/api/v1/runs/" + std::to_string(run["id"].get<long>()))["config"],
            config);
}

TEST(RobotServer, CalibratesSurvivesKill9AndTracksTheSinePathOnTheRobot) {
  TempDir dir;
  const std::uint16_t robot_port = free_port();
  std::unique_ptr<Child> robot;
  json before;
  ASSERT_NO_FATAL_FAILURE(calibrate_then_kill(dir.path(), robot_port, robot, before));
  EXPECT_EQ(integrity_check(dir.path() / "ddrive.sqlite3"), "ok");
  expect_known_motors(before);

  // Restarted on the same data: the calibration is the one acknowledged, bit for bit.
  Server server(dir.path(), robot_port);
  const json after = server.get_json("/api/v1/robots/cal-1/calibration");
  for (const char* key : {"left", "right", "id", "created"})
    EXPECT_EQ(after[key], before[key]) << key;
  EXPECT_EQ(server.get_json("/api/v1/robots/cal-1/calibrations")["calibrations"].size(), 1u);
  ASSERT_NO_FATAL_FAILURE(expect_reconnected(server, *robot));

  // A session on the robot uses its calibration and reaches every waypoint.
  const std::string id = server.sine_session("cal-1");
  const json config = server.get_json("/api/v1/sessions/" + id)["config"];
  EXPECT_TRUE(config["constraints"]["enabled"].get<bool>());
  EXPECT_EQ(config["constraints"]["motor"]["left"]["reverse"]["slope"],
            before["left"]["reverse"]["slope"]);
  EXPECT_EQ(server.post("/api/v1/sessions/" + id + "/start", R"({"rate": 10})").status, 422);
  ASSERT_EQ(server.post("/api/v1/sessions/" + id + "/start").status, 200);
  const json robots = server.get_json("/api/v1/robots");
  EXPECT_EQ(robots["robots"][0]["session"], id);
  const json ended = wait_session_end(server, id, 90s);
  ASSERT_EQ(ended["state"], "finished") << ended.dump();
  const json metrics = server.get_json("/api/v1/sessions/" + id)["metrics"];
  std::printf(
      "sine path on the calibrated robot: %d of %d waypoints in %.2f s, mean error %.3f m\n",
      metrics["waypoints_reached"].get<int>(), metrics["waypoint_count"].get<int>(),
      metrics["time_to_finish"].is_null() ? -1.0 : metrics["time_to_finish"].get<double>(),
      metrics["mean_error"].get<double>());
  EXPECT_EQ(metrics["waypoints_reached"], metrics["waypoint_count"]);
  EXPECT_GT(metrics["waypoint_count"].get<int>(), 10);
  expect_recorded(server, id, config, metrics);
}

// The ENC lines of a robot written by hand: "ENC <t_ms> 0 0" every 20 ms (50 Hz) on a clock
// of its own from 0, from another thread, until paused.
class EncFeeder {
 public:
  explicit EncFeeder(RawRobot& robot)
      : robot_(robot), start_(std::chrono::steady_clock::now()), thread_([this] { run(); }) {}
  ~EncFeeder() {
    done_ = true;
    thread_.join();
  }
  EncFeeder(const EncFeeder&) = delete;
  EncFeeder& operator=(const EncFeeder&) = delete;

  // Stops sending; the t_ms of the last line sent.
  long pause() {
    paused_ = true;
    std::this_thread::sleep_for(30ms);  // a line being sent has gone
    return last_.load();
  }
  void resume() { paused_ = false; }

 private:
  void run() {
    while (!done_) {
      if (!paused_) {
        const long t = static_cast<long>(std::chrono::duration_cast<std::chrono::milliseconds>(
                                             std::chrono::steady_clock::now() - start_)
                                             .count());
        robot_.send("ENC " + std::to_string(t) + " 0 0\n");
        last_ = t;
      }
      std::this_thread::sleep_for(20ms);
    }
  }

  RawRobot& robot_;
  const std::chrono::steady_clock::time_point start_;
  std::atomic<bool> done_{false};
  std::atomic<bool> paused_{false};
  std::atomic<long> last_{0};
  std::thread thread_;
};

class RobotSafety : public EnrolledRobotsTest {
 protected:
  // A robot written by hand: enrolled, its challenge answered with its key, its greeting read.
  std::unique_ptr<RawRobot> raw_robot(const std::string& id) {
    const auto key = robot::decode_hex(server_->enroll(id));
    EXPECT_TRUE(key.has_value());
    auto raw = std::make_unique<RawRobot>(robot_port_);
    const std::string nonce = raw->challenge();
    EXPECT_EQ(nonce.size(), 32u);
    raw->send("HELLO " + id + " 1000 AUTH " +
              robot::challenge_answer(key.value_or(robot::Bytes(32)), nonce, id) + "\n");
    EXPECT_EQ(raw->line(2s).value_or(""), "CMD 0 0 0");
    return raw;
  }
  // The commands a hand-written robot has been sent and not read yet: {count, a 0 0 among them}.
  static std::pair<int, bool> drain_commands(RawRobot& raw) {
    int count = 0;
    bool zero = false;
    while (const auto line = raw.line(20ms)) {
      const auto f = fields(*line);
      if (f.size() != 4 || f[0] != "CMD") continue;
      ++count;
      zero = zero || (f[2] == "0" && f[3] == "0");
    }
    return {count, zero};
  }
  // A robot written by hand, sending its ENC lines, on a sine session of its own.
  struct FedRobot {
    std::unique_ptr<RawRobot> raw;
    std::unique_ptr<EncFeeder> enc;  // declared after `raw`: it stops before the robot goes
    std::string session;
  };
  // Robot `id` written by hand and fed, its session started and run for `running` without a
  // 0 0 sent to the robot.
  void start_fed(const std::string& id, std::chrono::milliseconds running, FedRobot& fed) {
    fed.raw = raw_robot(id);
    fed.enc = std::make_unique<EncFeeder>(*fed.raw);
    fed.session = server_->sine_session(id);
    drain_commands(*fed.raw);  // the binding's 0 0
    ASSERT_EQ(server_->post("/api/v1/sessions/" + fed.session + "/start").status, 200);
    std::this_thread::sleep_for(running);
    ASSERT_FALSE(drain_commands(*fed.raw).second) << "faulted while the robot was sending";
  }
  // A running session on `id`, once the robot has moved.
  std::string running(const std::string& id, Child& robot) {
    const std::string session = server_->sine_session(id);
    EXPECT_EQ(server_->post("/api/v1/sessions/" + session + "/start").status, 200);
    EXPECT_TRUE(next_moving(robot).has_value());
    return session;
  }
  // Calls `action`, then measures until the robot applies 0 0 [ms].
  double time_to_zero(Child& robot, const std::function<void()>& action, const char* name) {
    const double before = monotonic_ms();
    action();
    const auto zero = next_zero(robot);
    EXPECT_TRUE(zero.has_value()) << name;
    const double took = zero ? zero->at - before : 1e9;
    std::printf("safety: %-34s 0 0 applied %6.2f ms after the request\n", name, took);
    return took;
  }
};

TEST_F(RobotSafety, StopPauseAndDeleteSendZeroWithinAStep) {
  auto r = robot("safe-1");
  const std::string a = running("safe-1", *r);
  EXPECT_LT(time_to_zero(
                *r, [&] { server_->post("/api/v1/sessions/" + a + "/pause"); }, "pause"),
            kStep);
  EXPECT_FALSE(next_moving(*r, 300ms).has_value());  // paused: nothing moves
  server_->post("/api/v1/sessions/" + a + "/start");
  ASSERT_TRUE(next_moving(*r));
  EXPECT_LT(time_to_zero(
                *r, [&] { server_->post("/api/v1/sessions/" + a + "/stop"); }, "stop"),
            kStep);
  server_->del("/api/v1/sessions/" + a);  // frees the robot
  const std::string b = running("safe-1", *r);
  EXPECT_LT(time_to_zero(
                *r, [&] { server_->del("/api/v1/sessions/" + b); }, "delete"),
            kStep);
  EXPECT_FALSE(next_moving(*r, 300ms).has_value());
  EXPECT_TRUE(server_->get_json("/api/v1/robots/safe-1")["driver"].is_null());
}

TEST_F(RobotSafety, OneDriverAtATime) {
  auto r = robot("solo");
  const std::string a = running("solo", *r);
  const json config = server_->get_json("/api/v1/sessions/" + a)["config"];
  const auto other = server_->post("/api/v1/sessions", config.dump());
  const std::string b = json::parse(other.body)["id"];
  const auto refused = server_->post("/api/v1/sessions/" + b + "/bind", R"({"robot": "solo"})");
  EXPECT_EQ(refused.status, 409) << refused.body;
  EXPECT_EQ(server_->post("/api/v1/robots/solo/calibration").status, 409);
  EXPECT_EQ(server_->post("/api/v1/sessions/" + b + "/bind", R"({"robot": "nobody"})").status, 422);
  EXPECT_EQ(server_->get_json("/api/v1/robots/solo")["session"], a);
  server_->del("/api/v1/sessions/" + a);
  EXPECT_EQ(server_->post("/api/v1/sessions/" + b + "/bind", R"({"robot": "solo"})").status, 200);
}

TEST_F(RobotSafety, SoftwareStopLatchesAndReleasingStartsNothing) {
  auto r = robot("latch-1");
  const std::string a = running("latch-1", *r);
  EXPECT_LT(
      time_to_zero(
          *r, [&] { server_->post("/api/v1/estop", R"({"engaged": true})"); }, "software stop"),
      kStep);
  EXPECT_EQ(server_->get_json("/api/v1/sessions/" + a)["state"], "stopped");
  EXPECT_TRUE(server_->get_json("/api/v1/robots")["estop"].get<bool>());
  server_->post("/api/v1/sessions/" + a + "/reset");
  EXPECT_EQ(server_->post("/api/v1/sessions/" + a + "/start").status, 409);
  EXPECT_EQ(server_->post("/api/v1/robots/latch-1/calibration").status, 409);
  server_->post("/api/v1/estop", R"({"engaged": false})");
  EXPECT_FALSE(next_moving(*r, 500ms).has_value());  // nothing restarted
  EXPECT_EQ(server_->get_json("/api/v1/sessions/" + a)["state"], "created");
}

TEST_F(RobotSafety, ALinkDropFaultsTheSessionAndTheRobotComesBackStopped) {
  auto r = robot("drop-1");
  const std::string a = running("drop-1", *r);
  // The summary carries the link's figures while the robot drives the session: the line rate
  // once a one-second window has passed, the command latency once an ENC acknowledged a CMD.
  json link;
  ASSERT_TRUE(eventually([&] {
    link = server_->get_json("/api/v1/sessions/" + a)["link"];
    return link.is_object() && link["line_rate"].get<double>() > 0.0 &&
           link["command_latency_ms"].is_number();
  })) << link.dump();
  EXPECT_EQ(link["connected"], true);
  const double dropped = monotonic_ms();
  r->kill(SIGKILL);
  r->wait();
  json session;
  ASSERT_TRUE(eventually([&] {
    session = server_->get_json("/api/v1/sessions/" + a);
    return session.value("state", "") == "faulted";
  }));
  std::printf("safety: %-34s session faulted within %6.2f ms\n", "link drop",
              monotonic_ms() - dropped);
  // The session, its metrics and the run's record say why it ended.
  EXPECT_EQ(session["stop_reason"], "fault") << session.dump();
  const std::string fault = session.value("fault", "");
  EXPECT_TRUE(fault == "the robot is not connected" || fault == "the robot link dropped") << fault;
  EXPECT_EQ(session["metrics"]["stop_reason"], "fault");
  EXPECT_EQ(session["metrics"]["fault"], fault);
  json run;
  ASSERT_TRUE(eventually([&] {
    const json runs = server_->get_json("/api/v1/runs");
    for (const json& record : runs["runs"]) {
      if (record["session"] == a && record["state"] != "running") run = record;
    }
    return run.is_object();
  }));
  EXPECT_EQ(run["state"], "faulted");
  EXPECT_EQ(run["stop_reason"], "fault");
  EXPECT_EQ(run["fault"], fault);
  EXPECT_EQ(run["metrics"]["fault"], fault);
  EXPECT_EQ(session["link"]["connected"], false);
  EXPECT_EQ(session["link"]["line_rate"], 0.0);
  // The robot is back: 0 0 first, then nothing.
  auto back = std::make_unique<Child>(enrolled_args("drop-1"));
  const auto first = next_command(*back, 5s);
  ASSERT_TRUE(first);
  EXPECT_TRUE(first->zero());
  EXPECT_FALSE(next_moving(*back, 500ms).has_value());
  EXPECT_EQ(server_->get_json("/api/v1/sessions/" + a)["state"], "faulted");
}

TEST_F(RobotSafety, AnEncoderFaultStopsTheRobotWithinAStepOfDetection) {
  auto r = robot("mute-1", {"--mute-after", "1.5"});
  const std::string a = running("mute-1", *r);
  // The last moving command, then the 0 0 that the fault sends in its place.
  std::optional<TracedCommand> last_moving;
  std::optional<TracedCommand> zero;
  const auto end = std::chrono::steady_clock::now() + 5s;
  while (!zero && std::chrono::steady_clock::now() < end) {
    const auto c = next_command(*r, 1s);
    if (!c) continue;
    if (c->zero()) {
      zero = c;
    } else {
      last_moving = c;
    }
  }
  ASSERT_TRUE(zero && last_moving);
  const double gap = zero->at - last_moving->at;
  std::printf("safety: %-34s 0 0 applied %6.2f ms after the last step's command\n", "encoder fault",
              gap);
  EXPECT_LT(gap, kStep + 20.0);  // the fault's step sends 0 0 instead of a command
  const json session = wait_session_end(*server_, a, 2s);
  EXPECT_EQ(session["state"], "faulted");
  EXPECT_EQ(session["stop_reason"], "fault");
  EXPECT_EQ(session.value("fault", "").rfind("no encoder data from the robot", 0), 0u)
      << session.dump();
  EXPECT_EQ(session["metrics"]["fault"], session["fault"]);
}

// A robot whose encoders go silent gets 0 0 within half a second of its last ENC line, with a
// control step to spare: the run faults after 0.35 s without encoder data.
TEST_F(RobotSafety, AnEncoderFaultStopsTheRobotWithinHalfASecond) {
  Child r(enrolled_args("mute-2", {"--mute-after", "1.5"}));
  // The greeting comes just after the connection; the last ENC line goes at most 1.5 s after
  // the connection, so at most 1.5 s after the greeting.
  const auto greeting = next_command(r, 5s);
  ASSERT_TRUE(greeting && greeting->zero());
  const std::string a = server_->sine_session("mute-2");
  ASSERT_EQ(server_->post("/api/v1/sessions/" + a + "/start").status, 200);
  ASSERT_TRUE(next_moving(r).has_value());
  const auto zero = next_zero(r, 3s);
  ASSERT_TRUE(zero);
  const double after_mute = zero->at - (greeting->at + 1500.0);
  std::printf("safety: %-34s 0 0 applied %6.2f ms after the last ENC line at the latest\n",
              "encoder silent", after_mute);
  EXPECT_LT(after_mute, 500.0 - kStep);
  EXPECT_EQ(wait_session_end(*server_, a, 2s)["state"], "faulted");
}

// The encoder timeout counts from when the robot sent its last line (its t_ms, through the
// least delay the link has shown), not from when the server read it: a line that waited
// 280 ms (in a queue, a socket, for a thread) is 280 ms old when it is read. Counted in control
// steps: the 0 0 comes with the step 0.35 s after the line was sent, 70 ms after it arrived,
// one or two steps; counted from its reading it would come 0.35 s after, six or seven steps.
TEST_F(RobotSafety, AnEncoderLineReadLateIsAsOldAsItsStamp) {
  FedRobot fed;
  // A second of steps: the link's least delay is known.
  ASSERT_NO_FATAL_FAILURE(start_fed("late-1", 1s, fed));
  RawRobot& raw = *fed.raw;
  const std::string& a = fed.session;
  const long last = fed.enc->pause();
  // The robot's next line, stamped 20 ms after its last, reaches the server 280 ms after that.
  std::this_thread::sleep_for(250ms);
  const auto [before, zero_before] = drain_commands(raw);
  if (zero_before) GTEST_SKIP() << "the run faulted before the late line: too slow a machine";
  ASSERT_GT(before, 0);
  raw.send("ENC " + std::to_string(last + 20) + " 0 0\n");
  int after = 0;  // commands after the late line, before its 0 0
  std::optional<std::string> zero;
  const auto end = std::chrono::steady_clock::now() + 3s;
  while (!zero && std::chrono::steady_clock::now() < end) {
    const auto line = raw.line(1s);
    if (!line) continue;
    const auto f = fields(*line);
    if (f.size() != 4 || f[0] != "CMD") continue;
    if (f[2] == "0" && f[3] == "0") {
      zero = line;
    } else {
      ++after;
    }
  }
  ASSERT_TRUE(zero.has_value());
  std::printf("safety: %-34s 0 0 after %d more commands\n", "encoder line read late", after);
  EXPECT_LE(after, 4);
  const json session = wait_session_end(*server_, a, 2s);
  EXPECT_EQ(session["state"], "faulted");
  EXPECT_EQ(session.value("fault", "").rfind("no encoder data from the robot", 0), 0u)
      << session.dump();
}

// A server that was not running (stopped, or starved on a loaded machine, its robots with it)
// does not blame its robots for the silence it was not there to hear: stopped for 0.6 s, over
// the 0.35 s encoder timeout, while the robot sent nothing either, it finds the robot's lines
// coming again once it runs, and the run goes on.
TEST_F(RobotSafety, AServerThatDidNotRunDoesNotFaultTheRobotForItsSilence) {
  FedRobot fed;
  ASSERT_NO_FATAL_FAILURE(start_fed("stall-1", 500ms, fed));
  RawRobot& raw = *fed.raw;
  const std::string& a = fed.session;
  fed.enc->pause();
  server_->process().kill(SIGSTOP);
  std::this_thread::sleep_for(600ms);
  server_->process().kill(SIGCONT);
  // The robot runs again a little after the server: its first step after the stop comes first.
  std::this_thread::sleep_for(20ms);
  fed.enc->resume();
  std::this_thread::sleep_for(1s);
  const auto [count, zero] = drain_commands(raw);
  EXPECT_GT(count, 10);  // the missed steps and a second's more
  EXPECT_FALSE(zero) << "the robot was stopped";
  const json session = server_->get_json("/api/v1/sessions/" + a);
  EXPECT_EQ(session["state"], "running") << session.dump();
}

TEST_F(RobotSafety, SigtermSendsZeroBeforeTheServerExits) {
  auto r = robot("term-1");
  running("term-1", *r);
  const double before = monotonic_ms();
  server_->process().kill(SIGTERM);
  const auto zero = next_zero(*r);
  ASSERT_TRUE(zero);
  std::printf("safety: %-34s 0 0 applied %6.2f ms after the signal\n", "SIGTERM",
              zero->at - before);
  EXPECT_LT(zero->at - before, kStep);
  const auto status = server_->process().wait(20s);
  ASSERT_TRUE(status);
  EXPECT_TRUE(WIFEXITED(*status) && WEXITSTATUS(*status) == 0);
}

TEST_F(RobotSafety, Kill9StopsTheRobotWithin250Ms) {
  auto r = robot("nine-1");
  running("nine-1", *r);
  const double before = monotonic_ms();
  server_->process().kill(SIGKILL);
  const auto stopped = r->line_with(" stopped ", 2s);
  ASSERT_TRUE(stopped);
  const double took = std::stod(fields(*stopped)[0]) - before;
  std::printf("safety: %-34s motors stopped %6.2f ms after the kill (%s)\n",
              "kill -9 of the server", took, fields(*stopped)[3].c_str());
  EXPECT_LT(took, 250.0);
}

TEST_F(RobotSafety, TheFleetStreamCarriesRobotEvents) {
  testing::StreamClient stream(server_->port(), "/api/v1/stream?token=" + kToken);
  boost::beast::get_lowest_layer(stream.ws()).expires_after(20s);
  auto r = robot("event-1");
  auto wait_event = [&](const std::string& name, const std::function<bool(const json&)>& also) {
    for (int i = 0; i < 200; ++i) {  // the fleet summaries come at 5 Hz: at most 40 s
      const json message = stream.read();
      if (message.value("type", "") == "event" &&
          (name.empty() || message.value("event", "") == name) &&
          message.value("robot", "") == "event-1" && also(message)) {
        return true;
      }
    }
    return false;
  };
  EXPECT_TRUE(wait_event("robot_connected", [](const json& m) { return m["transport"] == "tcp"; }));
  ASSERT_EQ(server_
                ->post("/api/v1/robots/event-1/calibration",
                       R"({"settle_time": 0.1, "measure_time": 0.2, "fit_points": 2})")
                .status,
            202);
  double progress = -1.0;
  EXPECT_TRUE(wait_event("calibration", [&](const json& m) {
    progress = m["job"]["progress"].get<double>();
    return progress > 0.0;  // pushed while it runs
  }));
  r->kill(SIGKILL);
  // Both, in either order: the link's end and the job it ended.
  bool failed = false;
  bool disconnected = false;
  EXPECT_TRUE(wait_event("", [&](const json& m) {
    failed |= m["event"] == "calibration" && m["job"]["state"] == "failed";
    disconnected |= m["event"] == "robot_disconnected";
    return failed && disconnected;
  }));
}

TEST(RobotServer, RobotsCalibrationsAndConfigsAreRestoredOnRestart) {
  TempDir dir;
  const std::uint16_t robot_port = free_port();
  const json manual = {{"left",
                        {{"forward", {{"slope", 12.5}, {"deadband", 95}}},
                         {"reverse", {{"slope", 13}, {"deadband", 99}}}}},
                       {"right",
                        {{"forward", {{"slope", 13.5}, {"deadband", 101}}},
                         {"reverse", {{"slope", 14}, {"deadband", 104}}}}}};
  json config;
  {
    Server server(dir.path(), robot_port);
    std::vector<std::string> args = robot_args(robot_port, "keep-1");
    args.insert(args.end(),
                {"--key-file", write_key_file(dir.path(), "keep-1", server.enroll("keep-1"))});
    Child robot(args);
    ASSERT_TRUE(eventually(
        [&] { return server.get_json("/api/v1/robots/keep-1").value("connected", false); }));
    const auto put = server.put("/api/v1/robots/keep-1/calibration", manual.dump());
    ASSERT_EQ(put.status, 200) << put.body;
    EXPECT_EQ(server.put("/api/v1/robots/keep-1/calibration", R"({"left": {}})").status, 422);
    const json presets = server.get_json("/api/v1/presets");
    config = presets["presets"][0]["config"];
    EXPECT_EQ(server.put("/api/v1/configs/mine", config.dump()).status, 201);
    EXPECT_EQ(server.put("/api/v1/configs/mine", config.dump()).status, 200);
    EXPECT_EQ(server.put("/api/v1/configs/bad", R"({"dt": -1})").status, 422);
    EXPECT_EQ(server.del("/api/v1/robots/keep-1").status, 409);  // connected
    server.process().kill(SIGKILL);
    server.process().wait();
  }
  {
    Server server(dir.path(), robot_port);  // no robot this time
    const json robot = server.get_json("/api/v1/robots/keep-1");
    EXPECT_FALSE(robot["connected"].get<bool>());
    EXPECT_FALSE(robot["authenticated"].get<bool>());
    EXPECT_TRUE(robot["has_key"].get<bool>());
    EXPECT_EQ(robot["ticks_per_rev"], 1440);
    EXPECT_EQ(robot["calibration"]["right"]["reverse"]["deadband"], 104.0);
    EXPECT_EQ(server.get_json("/api/v1/configs/mine")["config"], config);
    EXPECT_EQ(server.get_json("/api/v1/configs")["configs"].size(), 1u);
    EXPECT_EQ(server.del("/api/v1/robots/keep-1").status, 204);
    EXPECT_EQ(server.del("/api/v1/configs/mine").status, 204);
    EXPECT_EQ(server.get("/api/v1/robots/keep-1").status, 404);
  }
  Server server(dir.path(), robot_port);
  EXPECT_TRUE(server.get_json("/api/v1/robots")["robots"].empty());  // its key went with it
  EXPECT_EQ(server.get("/api/v1/configs/mine").status, 404);
  EXPECT_EQ(integrity_check(dir.path() / "ddrive.sqlite3"), "ok");
}

// The README's run command: a fleet of emulated robots comes with the server, and goes with it.
TEST(RobotServer, EmulateStartsAFleetThatEndsWithTheServer) {
  TempDir dir;
  Child server({kServerExe, "--port", "0", "--robot-port", "0", "--token", kToken, "--data-dir",
                dir.path().string(), "--log-level", "warn", "--emulate", "3"});
  std::uint16_t port = 0;
  if (const auto line = server.line(10s); line && line->find("127.0.0.1:") != std::string::npos) {
    port = static_cast<std::uint16_t>(std::stoi(line->substr(line->find("127.0.0.1:") + 10)));
  }
  ASSERT_NE(port, 0);
  const auto bridge = server.line(5s);
  ASSERT_TRUE(bridge);
  const std::string robot_port = bridge->substr(bridge->rfind(':') + 1);
  json robots;
  ASSERT_TRUE(eventually([&] {
    robots = json::parse(http(port, "GET", "/api/v1/robots", kToken).body, nullptr, false);
    int connected = 0;
    for (const auto& r : robots["robots"]) connected += r.value("connected", false) ? 1 : 0;
    return connected == 3;
  }));
  EXPECT_EQ(robots["robots"][0]["id"], "emu-1");
  EXPECT_EQ(robots["robots"][2]["id"], "emu-3");
  for (const auto& r : robots["robots"]) {  // enrolled by the server, proving their keys
    EXPECT_TRUE(r["has_key"].get<bool>()) << r["id"];
    EXPECT_TRUE(r["authenticated"].get<bool>()) << r["id"];
  }
  server.kill(SIGTERM);
  const auto status = server.wait(20s);
  ASSERT_TRUE(status);
  EXPECT_TRUE(WIFEXITED(*status) && WEXITSTATUS(*status) == 0);
  // The bracket keeps pgrep from matching its own shell.
  const std::string pgrep = "pgrep -f 'ddrive-robo[t] --port " + robot_port + " ' > /dev/null";
  EXPECT_TRUE(eventually([&] { return ::system(pgrep.c_str()) != 0; }, 3s));  // none left
}

}  // namespace
}  // namespace ddrive::test
