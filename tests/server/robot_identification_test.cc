// Identification through the real ddrive-server over loopback, against real ddrive-robot
// processes with a hidden truth: the REST job end to end with the figures of the identification's
// goal (time constant within 10 %, dead time within 10 ms, slope within 2 %, deadband within 3
// counts), the result stored and restored across a restart, "plant": {"robot": ID} resolved in
// sessions, simulate and the scorecard, the refusals, the abort and a robot killed mid-job.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "enrolled_robots_fixture.h"

namespace ddrive::test {
namespace {

const std::string kSimExe = DDRIVE_SIM_EXE;

// A robot's hidden truth, as ddrive-robot is told it.
struct Truth {
  std::string id;
  double lag_left;   // [s]
  double lag_right;  // [s]
  double latency;    // [s], from a CMD's arrival to the motors
  // slope [counts per rad/s] and deadband [counts]: left forward, left reverse, right
  // forward, right reverse
  std::array<std::pair<double, double>, 4> motor;
  int seed;  // of the excitation

  std::vector<std::string> args() const {
    const auto map = [](const std::pair<double, double>& m) {
      char text[64];
      std::snprintf(text, sizeof text, "%g:%g", m.first, m.second);
      return std::string(text);
    };
    return hidden_truth_args(std::to_string(static_cast<int>(std::lround(latency * 1000.0))),
                             std::to_string(lag_left), std::to_string(lag_right),
                             {map(motor[0]), map(motor[1]), map(motor[2]), map(motor[3])});
  }
};

// Within the goal's ranges (lag 0.03-0.3 s, dead time 0-0.2 s, deadband 60-140, slope 9-17),
// near their edges and apart per wheel and direction.
const std::vector<Truth> kTruths = {
    {"id-a", 0.20, 0.10, 0.080, {{{12, 90}, {14, 115}, {11, 125}, {16, 70}}}, 1},
    {"id-b", 0.05, 0.28, 0.150, {{{16, 62}, {9.5, 138}, {13, 100}, {10, 85}}}, 2},
    {"id-c", 0.12, 0.03, 0.035, {{{9, 135}, {17, 60}, {15, 110}, {12, 95}}}, 3},
    {"id-d", 0.30, 0.25, 0.190, {{{10, 120}, {11, 75}, {16.5, 130}, {9, 65}}}, 4},
};

json wait_job(Server& server, const std::string& robot, std::chrono::milliseconds timeout = 40s) {
  json job;
  eventually(
      [&] {
        job = server.get_json("/api/v1/robots/" + robot + "/identification/job");
        const std::string state = job.value("state", "");
        return state == "done" || state == "failed";
      },
      timeout);
  return job;
}

std::string problem_pointer(const HttpResponse& r) {
  const json body = json::parse(r.body, nullptr, false);
  return body.is_object() ? body.value("pointer", std::string("(none)")) : "(not json)";
}

class RobotIdentification : public EnrolledRobotsTest {
 protected:
  // A 20 s identification of each truth's robot, all four at once: each job drives its own
  // robot.
  void start_identifications() {
    for (const Truth& truth : kTruths) {
      const auto started = server_->post("/api/v1/robots/" + truth.id + "/identification",
                                         json{{"duration", 20}, {"seed", truth.seed}}.dump());
      ASSERT_EQ(started.status, 202) << started.body;
      EXPECT_NE(started.headers.find("/api/v1/robots/" + truth.id + "/identification/job"),
                std::string::npos);
      EXPECT_EQ(json::parse(started.body)["state"], "running");
    }
  }

  // The finished job of `truth`'s robot: done, every command and line counted, the fit within
  // the goal, its plant block and the series for the plot.
  static void expect_identified_within_the_goal(const json& job, const Truth& truth) {
    ASSERT_EQ(job["state"], "done") << job.dump().substr(0, 2000);
    // 20 s of 50 ms steps and the 0.5 s settling tail at 0 0: 410 commands; 50 Hz of ENC.
    EXPECT_EQ(job["commands"], 410);
    EXPECT_GT(job["encoder_lines"].get<int>(), 1000);
    const double took = static_cast<double>(job["finished"].get<std::int64_t>() -
                                            job["started"].get<std::int64_t>()) /
                        1000.0;
    const json& result = job["result"];
    ASSERT_TRUE(result["ok"].get<bool>()) << result.dump();
    const double latency = result["latency"];
    std::printf(
        "identify %s: job %.2f s, dead time %.1f ms (truth %.0f, error %+.1f ms), r2 %.4f\n",
        truth.id.c_str(), took, 1e3 * latency, 1e3 * truth.latency, 1e3 * (latency - truth.latency),
        result["fit"]["r2"].get<double>());
    // The link on one machine adds well under a millisecond to the robot's own dead time.
    EXPECT_NEAR(latency, truth.latency, 0.010) << truth.id;
    expect_wheels_within_the_goal(result, truth);
    EXPECT_TRUE(result["geometry"].is_null());  // no POSE lines
    // The plant block has the fitted numbers, [left, right].
    EXPECT_EQ(result["plant"]["motor_lag"][0], result["wheels"]["left"]["time_constant"]);
    EXPECT_EQ(result["plant"]["motor_lag"][1], result["wheels"]["right"]["time_constant"]);
    EXPECT_EQ(result["plant"]["latency"], result["latency"]);
    // The series for the plot: at most 400 points, measured beside simulated.
    EXPECT_LE(job["series"]["t"].size(), 400u);
    EXPECT_EQ(job["series"]["t"].size(), job["series"]["simulated"]["left"].size());
  }

  // Each wheel's time constant within 10 %, each direction's slope within 2 % and deadband
  // within 3 counts of the truth.
  static void expect_wheels_within_the_goal(const json& result, const Truth& truth) {
    const char* wheels[] = {"left", "right"};
    const char* directions[] = {"forward", "reverse"};
    for (int w = 0; w < 2; ++w) {
      const json& wheel = result["wheels"][wheels[w]];
      const double lag = w == 0 ? truth.lag_left : truth.lag_right;
      const double tau = wheel["time_constant"];
      std::printf("  %-5s time constant %.4f s (truth %.3f, error %+5.1f %%)\n", wheels[w], tau,
                  lag, 100.0 * (tau - lag) / lag);
      EXPECT_NEAR(tau, lag, 0.10 * lag) << truth.id << " " << wheels[w];
      for (int d = 0; d < 2; ++d) {
        const auto& [slope, deadband] = truth.motor[static_cast<std::size_t>(2 * w + d)];
        const double s = wheel[directions[d]]["slope"];
        const double l = wheel[directions[d]]["deadband"];
        std::printf(
            "  %-5s %-7s slope %7.3f (truth %5.2f, error %+5.2f %%)  deadband %6.1f "
            "(truth %3.0f, error %+4.1f)\n",
            wheels[w], directions[d], s, slope, 100.0 * (s - slope) / slope, l, deadband,
            l - deadband);
        EXPECT_NEAR(s, slope, 0.02 * slope) << truth.id << " " << wheels[w] << " " << directions[d];
        EXPECT_NEAR(l, deadband, 3.0) << truth.id << " " << wheels[w] << " " << directions[d];
      }
    }
  }

  // What GET answers is what the job stored, the one identification of the robot.
  void expect_stored(const json& job, const Truth& truth) {
    const json in_use = server_->get_json("/api/v1/robots/" + truth.id + "/identification");
    EXPECT_EQ(in_use["id"], job["identification_id"]);
    EXPECT_EQ(in_use["wheels"], job["result"]["wheels"]);
    const json history = server_->get_json("/api/v1/robots/" + truth.id + "/identifications");
    ASSERT_EQ(history["identifications"].size(), 1u);
    EXPECT_EQ(history["identifications"][0]["meta"]["options"]["seed"], truth.seed);
  }

  // "plant": {"robot": ID} is the identified plant, echoed with its numbers; fields beside
  // "robot" take the place of the identification's. Sessions, PATCH, simulate and the
  // scorecard resolve it.
  void expect_plant_robot_resolved() {
    const json identified = server_->get_json("/api/v1/robots/id-a/identification")["plant"];
    const auto created = server_->post(
        "/api/v1/sessions",
        json{{"duration", 2}, {"plant", {{"robot", "id-a"}, {"wheel_speed_noise", 0.02}}}}.dump());
    ASSERT_EQ(created.status, 201) << created.body;
    const json echoed = json::parse(created.body)["config"]["plant"];
    EXPECT_EQ(echoed["motor_lag"], identified["motor_lag"]);
    EXPECT_EQ(echoed["latency"], identified["latency"]);
    EXPECT_EQ(echoed["wheel_speed_noise"], 0.02);
    EXPECT_FALSE(echoed.contains("robot"));
    // A patch naming a robot replaces the plant block, rather than merging into it.
    const std::string session = json::parse(created.body)["id"];
    const auto patched = http(server_->port(), "PATCH", "/api/v1/sessions/" + session, kToken,
                              json{{"plant", {{"robot", "id-b"}}}}.dump());
    ASSERT_EQ(patched.status, 200) << patched.body;
    const json patched_plant = json::parse(patched.body)["config"]["plant"];
    EXPECT_EQ(patched_plant["motor_lag"],
              server_->get_json("/api/v1/robots/id-b/identification")["plant"]["motor_lag"]);
    EXPECT_EQ(patched_plant["wheel_speed_noise"], 0.0);
    const auto simulated =
        server_->post("/api/v1/simulate?frames=false",
                      json{{"duration", 2}, {"plant", {{"robot", "id-c"}}}}.dump());
    EXPECT_EQ(simulated.status, 200) << simulated.body.substr(0, 500);
    const json suite = {
        {"scenarios",
         json::array(
             {{{"name", "lab"}, {"config", {{"duration", 1}, {"plant", {{"robot", "id-d"}}}}}}})},
        {"variants", json::array({{{"name", "report"}}})}};
    const auto scorecard = server_->post("/api/v1/compare", suite.dump());
    EXPECT_EQ(scorecard.status, 200) << scorecard.body.substr(0, 500);
  }

  // A robot that is not known, or not a string, is refused at /plant/robot.
  void expect_plant_robot_refused() {
    for (const std::string& body :
         {json{{"plant", {{"robot", "nobody"}}}}.dump(), json{{"plant", {{"robot", 3}}}}.dump()}) {
      const auto refused = server_->post("/api/v1/sessions", body);
      EXPECT_EQ(refused.status, 422) << refused.body;
      EXPECT_EQ(problem_pointer(refused), "/plant/robot");
      const auto refused_simulate = server_->post("/api/v1/simulate", body);
      EXPECT_EQ(refused_simulate.status, 422);
      EXPECT_EQ(problem_pointer(refused_simulate), "/plant/robot");
    }
    const json bad_suite = {
        {"scenarios",
         json::array({{{"name", "lab"}, {"config", {{"plant", {{"robot", "nobody"}}}}}}})}};
    const auto refused_suite = server_->post("/api/v1/compare", bad_suite.dump());
    EXPECT_EQ(refused_suite.status, 422);
    EXPECT_EQ(problem_pointer(refused_suite), "/scenarios/0/config/plant/robot");
  }
};

TEST_F(RobotIdentification, IdentifiesEmulatedRobotsWithAHiddenTruthWithinTheGoal) {
  std::vector<std::unique_ptr<Child>> robots;
  for (const Truth& truth : kTruths) robots.push_back(robot(truth.id, truth.args()));
  ASSERT_NO_FATAL_FAILURE(start_identifications());
  EXPECT_EQ(server_->get_json("/api/v1/robots/id-a")["driver"], "identification");
  EXPECT_TRUE(server_->get_json("/api/v1/robots/id-a")["session"].is_null());
  for (const Truth& truth : kTruths) {
    const json job = wait_job(*server_, truth.id);
    ASSERT_NO_FATAL_FAILURE(expect_identified_within_the_goal(job, truth));
    ASSERT_NO_FATAL_FAILURE(expect_stored(job, truth));
  }
  // The robots were kept near their start: each motion is followed by its mirror.
  for (const Truth& truth : kTruths) {
    const json pose = server_->get_json("/api/v1/robots/" + truth.id)["pose"];
    const double distance = std::hypot(pose["x"].get<double>(), pose["y"].get<double>());
    std::printf("identify %s: ended %.3f m from its start\n", truth.id.c_str(), distance);
    EXPECT_TRUE(server_->get_json("/api/v1/robots/" + truth.id)["driver"].is_null());
  }
  ASSERT_NO_FATAL_FAILURE(expect_plant_robot_resolved());
  expect_plant_robot_refused();

  // Restarted on the same data: the identification in use is the one acknowledged.
  const json before = server_->get_json("/api/v1/robots/id-a/identification");
  robots.clear();
  restart_server();
  const json after = server_->get_json("/api/v1/robots/id-a/identification");
  EXPECT_EQ(after, before);
}

TEST_F(RobotIdentification, PoseLinesFitEachWheelsRadiusScaleAndTheHalfTrack) {
  // Wheels that slip by a uniform share in [0, 0.1] of each step's motion: the ground moves
  // 0.95 of what the encoders count, on both wheels; the half-track is the announced one.
  auto r = robot("pose-1", {"--pose", "--slip", "0.1", "--wheel-radius", "0.04", "--half-track",
                            "0.09", "--battery-sag", "0"});
  ASSERT_EQ(server_->post("/api/v1/robots/pose-1/identification", R"({"duration": 12})").status,
            202);
  const json job = wait_job(*server_, "pose-1");
  ASSERT_EQ(job["state"], "done") << job.dump().substr(0, 2000);
  EXPECT_GT(job["pose_lines"].get<int>(), 500);  // 50 Hz for 12.5 s
  const json& geometry = job["result"]["geometry"];
  ASSERT_TRUE(geometry.is_object()) << job["result"].dump();
  const double left = geometry["wheel_radius_scale"][0];
  const double right = geometry["wheel_radius_scale"][1];
  const double half_track = geometry["half_track"];
  std::printf("pose fit: radius scales %.4f %.4f (truth 0.95), half-track %.4f m (truth 0.09)\n",
              left, right, half_track);
  EXPECT_NEAR(left, 0.95, 0.01);
  EXPECT_NEAR(right, 0.95, 0.01);
  EXPECT_NEAR(half_track, 0.09, 0.02 * 0.09);
  EXPECT_EQ(geometry["announced_half_track"], 0.09);
  EXPECT_EQ(job["result"]["plant"]["wheel_radius_scale"], geometry["wheel_radius_scale"]);
  // Without POSE lines there is no geometry (the other robots of these tests).
}

TEST_F(RobotIdentification, BadOptionsAreRefusedWithAPointer) {
  auto r = robot("opt-1");
  const std::vector<std::pair<json, std::string>> bad = {
      {{{"duration", 0}}, "/duration"},
      {{{"duration", -1}}, "/duration"},
      {{{"duration", 120.5}}, "/duration"},
      {{{"amplitude", 0}}, "/amplitude"},
      {{{"amplitude", 1.01}}, "/amplitude"},
      {{{"signal", "noise"}}, "/signal"},
      {{{"signal", 1}}, "/signal"},
      {{{"speed", 1}}, "/speed"},
      {{{"seed", -1}}, "/seed"},
      {{{"duration", "20"}}, "/duration"},
  };
  for (const auto& [body, pointer] : bad) {
    const auto refused = server_->post("/api/v1/robots/opt-1/identification", body.dump());
    EXPECT_EQ(refused.status, 422) << body.dump() << " " << refused.body;
    EXPECT_EQ(problem_pointer(refused), pointer) << body.dump();
    EXPECT_NE(refused.headers.find("application/problem+json"), std::string::npos);
  }
  EXPECT_EQ(server_->post("/api/v1/robots/opt-1/identification", "{").status, 400);
  EXPECT_EQ(server_->post("/api/v1/robots/nobody/identification").status, 404);
  EXPECT_EQ(server_->get("/api/v1/robots/opt-1/identification").status, 404);
  EXPECT_EQ(server_->get("/api/v1/robots/opt-1/identification/job").status, 404);
  EXPECT_EQ(server_->del("/api/v1/robots/opt-1/identification/job").status, 404);
  EXPECT_EQ(server_->get_json("/api/v1/robots/opt-1/identifications")["identifications"].size(),
            0u);
  // Nothing was started by any of them.
  EXPECT_FALSE(next_moving(*r, 300ms).has_value());
}

TEST_F(RobotIdentification, ABusyRobotOrTheSoftwareStopGives409) {
  auto r = robot("busy-1");
  // Driven by a session.
  const std::string session = server_->sine_session("busy-1");
  const auto driven = server_->post("/api/v1/robots/busy-1/identification");
  EXPECT_EQ(driven.status, 409) << driven.body;
  server_->del("/api/v1/sessions/" + session);
  // A calibration running.
  ASSERT_EQ(server_->post("/api/v1/robots/busy-1/calibration").status, 202);
  const auto calibrating = server_->post("/api/v1/robots/busy-1/identification");
  EXPECT_EQ(calibrating.status, 409) << calibrating.body;
  EXPECT_NE(calibrating.body.find("calibration"), std::string::npos);
  server_->del("/api/v1/robots/busy-1/calibration/job");
  ASSERT_TRUE(
      eventually([&] { return server_->get_json("/api/v1/robots/busy-1")["driver"].is_null(); }));
  // An identification running: a second one, a calibration and a session's binding wait.
  ASSERT_EQ(server_->post("/api/v1/robots/busy-1/identification", R"({"duration": 5})").status,
            202);
  EXPECT_EQ(server_->post("/api/v1/robots/busy-1/identification").status, 409);
  EXPECT_EQ(server_->post("/api/v1/robots/busy-1/calibration").status, 409);
  const auto config = server_->get_json("/api/v1/presets")["presets"][0]["config"];
  const std::string other =
      json::parse(server_->post("/api/v1/sessions", config.dump()).body)["id"];
  EXPECT_EQ(server_->post("/api/v1/sessions/" + other + "/bind", R"({"robot": "busy-1"})").status,
            409);
  // The software stop ends it and, while engaged, refuses a new one.
  ASSERT_TRUE(next_moving(*r, 2s).has_value());
  server_->post("/api/v1/estop", R"({"engaged": true})");
  const json job = wait_job(*server_, "busy-1", 5s);
  EXPECT_EQ(job["state"], "failed");
  EXPECT_EQ(job["reason"], "stopped by the software stop");
  const auto latched = server_->post("/api/v1/robots/busy-1/identification");
  EXPECT_EQ(latched.status, 409) << latched.body;
  server_->post("/api/v1/estop", R"({"engaged": false})");
  EXPECT_EQ(server_->get("/api/v1/robots/busy-1/identification").status, 404);
}

TEST_F(RobotIdentification, AbortAndAKilledRobotFailTheJobAndKeepThePreviousIdentification) {
  const Truth& truth = kTruths[0];
  auto r = robot("keep-1", truth.args());
  ASSERT_EQ(server_->post("/api/v1/robots/keep-1/identification", R"({"duration": 12})").status,
            202);
  const json first = wait_job(*server_, "keep-1");
  ASSERT_EQ(first["state"], "done") << first.dump().substr(0, 2000);
  const json kept = server_->get_json("/api/v1/robots/keep-1/identification");

  // DELETE while it drives: the robot applies 0 0 and nothing moves after it.
  ASSERT_EQ(server_->post("/api/v1/robots/keep-1/identification").status, 202);
  ASSERT_TRUE(next_moving(*r, 2s).has_value());
  const auto aborted = server_->del("/api/v1/robots/keep-1/identification/job");
  EXPECT_EQ(aborted.status, 200);
  // The trace still holds what the excitation sent before the abort (its own stops too):
  // read until the robot is quiet; the last command it applied is 0 0.
  std::optional<TracedCommand> last;
  while (const auto c = next_command(*r, 400ms)) last = c;
  ASSERT_TRUE(last.has_value());
  EXPECT_TRUE(last->zero());
  const json abort_job = wait_job(*server_, "keep-1", 5s);
  EXPECT_EQ(abort_job["state"], "failed");
  EXPECT_EQ(abort_job["reason"], "aborted by request");
  EXPECT_EQ(server_->get_json("/api/v1/robots/keep-1/identification"), kept);

  // kill -9 of the robot mid-job: the job fails, the previous identification stays, and the
  // robot that comes back gets 0 0 first.
  ASSERT_EQ(server_->post("/api/v1/robots/keep-1/identification").status, 202);
  ASSERT_TRUE(next_moving(*r, 2s).has_value());
  r->kill(SIGKILL);
  r->wait();
  const json killed = wait_job(*server_, "keep-1", 5s);
  EXPECT_EQ(killed["state"], "failed");
  EXPECT_EQ(killed["reason"], "the robot disconnected during identification");
  EXPECT_EQ(server_->get_json("/api/v1/robots/keep-1/identification"), kept);
  EXPECT_EQ(server_->get_json("/api/v1/robots/keep-1/identifications")["identifications"].size(),
            1u);
  EXPECT_TRUE(server_->get_json("/api/v1/robots/keep-1")["driver"].is_null());
  auto back = robot("keep-1", truth.args());  // its greeting, read there, is 0 0
  EXPECT_FALSE(next_moving(*back, 300ms).has_value());
}

TEST_F(RobotIdentification, DataThatDoNotSufficeFailTheJobWithTheirMessagesAndStoreNothing) {
  // Deadbands of 200 counts: an amplitude of 0.1 over the report's L = 100 never reaches them,
  // so the wheels never turn.
  auto r = robot("weak-1", {"--deadband", "200", "--battery-sag", "0"});
  ASSERT_EQ(
      server_->post("/api/v1/robots/weak-1/identification", R"({"duration": 6, "amplitude": 0.1})")
          .status,
      202);
  const json job = wait_job(*server_, "weak-1");
  EXPECT_EQ(job["state"], "failed");
  ASSERT_FALSE(job["messages"].empty()) << job.dump().substr(0, 1000);
  EXPECT_NE(job["reason"].get<std::string>().find("do not suffice"), std::string::npos);
  for (const auto& message : job["messages"])
    std::printf("  message: %s\n", message.get<std::string>().c_str());
  EXPECT_FALSE(job["result"]["ok"].get<bool>());
  EXPECT_EQ(server_->get("/api/v1/robots/weak-1/identification").status, 404);
  EXPECT_EQ(server_->get_json("/api/v1/robots/weak-1/identifications")["identifications"].size(),
            0u);
}

TEST_F(RobotIdentification, ARecordedRunIsFittedAsDdriveSimIdentifyFitsItsCsv) {
  // A simulated run on a plant with a lag and a dead time, recorded when it ends.
  const json config = {{"duration", 10},
                       {"constraints", {{"enabled", true}}},
                       {"plant", {{"motor_lag", 0.1}, {"latency", 0.05}}}};
  const auto created = server_->post("/api/v1/sessions", config.dump());
  ASSERT_EQ(created.status, 201) << created.body;
  const std::string session = json::parse(created.body)["id"];
  ASSERT_EQ(server_->post("/api/v1/sessions/" + session + "/start", R"({"rate": "max"})").status,
            200);
  std::int64_t run = 0;
  ASSERT_TRUE(eventually(
      [&] {
        const json runs = server_->get_json("/api/v1/runs?limit=1");
        if (runs["runs"].empty() || runs["runs"][0]["session"] != session) return false;
        // Listed from its first frame on (recorded as it goes): fitted once it has ended.
        if (runs["runs"][0]["ended"].is_null()) return false;
        run = runs["runs"][0]["id"];
        return true;
      },
      20s));
  const auto fitted = server_->post("/api/v1/runs/" + std::to_string(run) + "/identification");
  ASSERT_EQ(fitted.status, 200) << fitted.body;
  const json answer = json::parse(fitted.body);
  EXPECT_EQ(answer["run"], run);
  EXPECT_TRUE(answer["robot"].is_null());

  // The same frames as CSV through ddrive-sim identify.
  const auto csv =
      http(server_->port(), "GET", "/api/v1/sessions/" + session + "/frames?format=csv", kToken);
  ASSERT_EQ(csv.status, 200);
  const fs::path csv_file = dir_.path() / "run.csv";
  const fs::path out_file = dir_.path() / "fit.json";
  std::ofstream(csv_file) << csv.body;
  const std::string command =
      kSimExe + " identify " + csv_file.string() + " > " + out_file.string() + " 2>/dev/null";
  const int status = std::system(command.c_str());
  (void)status;  // 1 when the fit is not ok: the JSON is printed all the same
  std::ifstream in(out_file);
  const json offline = json::parse(in, nullptr, false);
  ASSERT_TRUE(offline.is_object());
  for (const char* key : {"ok", "wheels", "latency", "fit", "messages", "plant", "motor"}) {
    EXPECT_EQ(answer[key], offline[key]) << key;
  }
  EXPECT_EQ(server_->post("/api/v1/runs/999999/identification").status, 404);
  EXPECT_EQ(server_->post("/api/v1/runs/" + std::to_string(run) + "/identification", R"({"x": 1})")
                .status,
            422);
}

}  // namespace
}  // namespace ddrive::test
