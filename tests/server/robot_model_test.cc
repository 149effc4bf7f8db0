// "control": {"model": "robot"} through the real ddrive-server over loopback, against a real
// ddrive-robot process with a hidden lag and dead time: after an identification, "robot"
// resolves to the identified numbers (the mean of the wheels' time constants and the dead
// time) in sessions, PATCH, simulate and the scorecard, and the config echoed holds them; a
// session bound to the identified robot takes them as its default; the robot's model tracks
// a figure-eight better than the report's kinematic law on the same robot; "robot" without a
// robot, or on one without an identification, is refused at /control/model.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "enrolled_robots_fixture.h"

namespace ddrive::test {
namespace {

// The hidden truth: a slow gearmotor behind a slow link (the issue's lag 0.25 s and latency
// 0.15 s, one wheel a little faster). Its motor maps are the report's (slope 13, deadband
// 100), which a session bound to a robot without a calibration takes: what the two laws
// below differ in is the lag and the dead time alone.
constexpr double kLagLeft = 0.25;   // [s]
constexpr double kLagRight = 0.20;  // [s]
constexpr double kLatency = 0.15;   // [s]
const std::vector<std::string> kTruth =
    hidden_truth_args("150", "0.25", "0.20", {"13:100", "13:100", "13:100", "13:100"});

std::string problem_pointer(const HttpResponse& r) {
  const json body = json::parse(r.body, nullptr, false);
  return body.is_object() ? body.value("pointer", std::string("(none)")) : "(not json)";
}

bool is_problem(const HttpResponse& r) {
  return r.headers.find("application/problem+json") != std::string::npos;
}

class RobotModel : public EnrolledRobotsTest {
 protected:
  // A session of `config` bound to robot `id`: its id and the bind's answer. The previous
  // session is deleted first: a session holds its robot until then.
  std::pair<std::string, HttpResponse> bind(const std::string& id, const json& config) {
    if (!last_.empty()) {
      EXPECT_EQ(server_->del("/api/v1/sessions/" + last_).status, 204);
    }
    const auto created = server_->post("/api/v1/sessions", config.dump());
    EXPECT_EQ(created.status, 201) << created.body;
    last_ = json::parse(created.body)["id"];
    // The deleted session lets its robot go once its run loop has stopped: until then the
    // bind answers 409.
    HttpResponse bound;
    eventually([&] {
      bound = server_->post("/api/v1/sessions/" + last_ + "/bind", json{{"robot", id}}.dump());
      return bound.status != 409;
    });
    return {last_, bound};
  }
  // Runs the bound session to its end; its metrics.
  json run(const std::string& session, Child& robot, double duration) {
    EXPECT_EQ(server_->post("/api/v1/sessions/" + session + "/start", R"({"rate": 1})").status,
              200);
    EXPECT_TRUE(eventually(
        [&] {
          drain(robot);
          const std::string state =
              server_->get_json("/api/v1/sessions/" + session).value("state", "");
          return state == "finished" || state == "faulted";
        },
        std::chrono::milliseconds(static_cast<long>(1000.0 * duration) + 10000)));
    drain(robot);
    return server_->get_json("/api/v1/sessions/" + session)["metrics"];
  }

  // `model` is the identified one (the mean time constant `lag` [s] and the identification
  // `identified`'s latency), the place it was read from named by `where`.
  static void expect_identified(const json& model, double lag, const json& identified,
                                const std::string& where) {
    ASSERT_TRUE(model.is_object()) << where << " " << model.dump();
    EXPECT_DOUBLE_EQ(model["motor_lag"].get<double>(), lag) << where;
    EXPECT_EQ(model["latency"], identified["latency"]) << where;
  }

  // simulate: the robot plant.robot names; its run is the run with the identified numbers
  // (the plant's noise is seeded: the same run twice is the same to the bit), and without the
  // model the run differs: the model is in use.
  void expect_simulate_takes_the_model(double lag, double latency) {
    json explicit_numbers = on_plant();
    explicit_numbers["control"]["model"] = {{"motor_lag", lag}, {"latency", latency}};
    const auto simulated = server_->post("/api/v1/simulate?frames=false", on_plant().dump());
    ASSERT_EQ(simulated.status, 200) << simulated.body.substr(0, 500);
    const auto simulated_numbers =
        server_->post("/api/v1/simulate?frames=false", explicit_numbers.dump());
    ASSERT_EQ(simulated_numbers.status, 200) << simulated_numbers.body.substr(0, 500);
    for (const char* metric : {"mean_error_after_2s", "max_error", "effort"}) {
      EXPECT_EQ(json::parse(simulated.body)["metrics"][metric],
                json::parse(simulated_numbers.body)["metrics"][metric])
          << metric;
    }
    json no_model = on_plant();
    no_model.erase("control");
    const auto simulated_unaware = server_->post("/api/v1/simulate?frames=false", no_model.dump());
    ASSERT_EQ(simulated_unaware.status, 200);
    EXPECT_NE(json::parse(simulated.body)["metrics"]["effort"],
              json::parse(simulated_unaware.body)["metrics"]["effort"]);
  }

  // The scorecard takes a variant's "robot" on a scenario's plant robot, and an unbound
  // session the plant robot's identification.
  void expect_scorecard_and_session_take_the_model(double lag, const json& identified) {
    const json suite = {
        {"scenarios",
         json::array({{{"name", "eight on slow"},
                       {"config", {{"duration", 1}, {"plant", {{"robot", "slow"}}}}}}})},
        {"variants",
         json::array({{{"name", "robot's"}, {"patch", {{"control", {{"model", "robot"}}}}}}})}};
    const auto scorecard = server_->post("/api/v1/compare", suite.dump());
    EXPECT_EQ(scorecard.status, 200) << scorecard.body.substr(0, 500);
    const auto created = server_->post("/api/v1/sessions", on_plant().dump());
    ASSERT_EQ(created.status, 201) << created.body;
    expect_identified(json::parse(created.body)["config"]["control"]["model"], lag, identified,
                      "session");
    EXPECT_EQ(server_->del("/api/v1/sessions/" + json::parse(created.body)["id"].get<std::string>())
                  .status,
              204);
  }

  // A figure-eight of 2 s on robot "slow"'s plant with control.model "robot".
  static json on_plant() {
    json config = figure_eight_config(2);
    config["plant"] = {{"robot", "slow"}};
    config["control"] = {{"model", "robot"}};
    return config;
  }

  std::string last_;
};

TEST_F(RobotModel, RobotWithoutARobotOrAnIdentificationIsRefusedAtControlModel) {
  auto r = robot("plain", kTruth);  // connected, never identified
  const json robot_model = {{"model", "robot"}};
  // Unbound and no plant robot: no robot to take the model from.
  for (const char* route : {"/api/v1/sessions", "/api/v1/simulate"}) {
    json config = figure_eight_config(2);
    config["control"] = robot_model;
    const auto refused = server_->post(route, config.dump());
    EXPECT_EQ(refused.status, 422) << route << " " << refused.body;
    EXPECT_TRUE(is_problem(refused)) << refused.headers;
    EXPECT_EQ(problem_pointer(refused), "/control/model") << route;
  }
  // Not a model: another string, a number.
  for (const json& model : {json("lab"), json(3)}) {
    json config = figure_eight_config(2);
    config["control"] = {{"model", model}};
    const auto refused = server_->post("/api/v1/simulate", config.dump());
    EXPECT_EQ(refused.status, 422) << model.dump() << " " << refused.body;
    EXPECT_EQ(problem_pointer(refused), "/control/model") << model.dump();
  }
  // A scorecard variant asking for it on a scenario without a robot.
  const json suite = {
      {"scenarios", json::array({{{"name", "eight"}, {"config", figure_eight_config(2)}}})},
      {"variants", json::array({{{"name", "robot's"}, {"patch", {{"control", robot_model}}}}})}};
  const auto refused_suite = server_->post("/api/v1/compare", suite.dump());
  EXPECT_EQ(refused_suite.status, 422) << refused_suite.body;
  EXPECT_EQ(problem_pointer(refused_suite), "/variants/0/patch/control/model");

  // Bound to a robot without an identification: no default model (the report's law) ...
  const auto [session, bound] = bind("plain", figure_eight_config(2));
  ASSERT_EQ(bound.status, 200) << bound.body;
  const json config = server_->get_json("/api/v1/sessions/" + session)["config"];
  EXPECT_FALSE(config["control"].contains("model")) << config["control"].dump();
  // ... and "robot" is refused, the config left as it was.
  const auto patched = http(server_->port(), "PATCH", "/api/v1/sessions/" + session, kToken,
                            json{{"control", robot_model}}.dump());
  EXPECT_EQ(patched.status, 422) << patched.body;
  EXPECT_TRUE(is_problem(patched));
  EXPECT_EQ(problem_pointer(patched), "/control/model");
  EXPECT_EQ(server_->get_json("/api/v1/sessions/" + session)["config"], config);
}

TEST_F(RobotModel, AfterIdentificationRobotIsTheIdentifiedModelAndTracksBetter) {
  auto r = robot("slow", kTruth);
  identify("slow", *r);
  const json identified = server_->get_json("/api/v1/robots/slow/identification");
  const double lag = 0.5 * (identified["wheels"]["left"]["time_constant"].get<double>() +
                            identified["wheels"]["right"]["time_constant"].get<double>());
  const double latency = identified["latency"];
  std::printf("identified: lag %.4f s (truth mean %.3f), dead time %.1f ms (truth %.0f)\n", lag,
              0.5 * (kLagLeft + kLagRight), 1e3 * latency, 1e3 * kLatency);
  // The identification's own goal (10 %, 10 ms): the numbers are the robot's.
  EXPECT_NEAR(lag, 0.5 * (kLagLeft + kLagRight), 0.1 * 0.5 * (kLagLeft + kLagRight));
  EXPECT_NEAR(latency, kLatency, 0.010);
  ASSERT_NO_FATAL_FAILURE(expect_simulate_takes_the_model(lag, latency));
  ASSERT_NO_FATAL_FAILURE(expect_scorecard_and_session_take_the_model(lag, identified));

  constexpr double kDuration = 20.0;  // [s]
  // Bound with no model: the identified one is the default, echoed with its numbers.
  const auto [aware, bound] = bind("slow", figure_eight_config(kDuration));
  ASSERT_EQ(bound.status, 200) << bound.body;
  expect_identified(server_->get_json("/api/v1/sessions/" + aware)["config"]["control"]["model"],
                    lag, identified, "bound default");
  // A PATCH to "robot" on the bound session resolves to the same.
  const auto patched = http(server_->port(), "PATCH", "/api/v1/sessions/" + aware, kToken,
                            json{{"control", {{"model", "robot"}}}}.dump());
  ASSERT_EQ(patched.status, 200) << patched.body;
  expect_identified(json::parse(patched.body)["config"]["control"]["model"], lag, identified,
                    "PATCH");
  const json m_aware = run(aware, *r, kDuration);
  ASSERT_EQ(m_aware["stop_reason"], "duration") << m_aware.dump();

  // The report's kinematic law on the same robot: a model of zeros is kept at the bind.
  json unaware_config = figure_eight_config(kDuration);
  unaware_config["control"] = {{"model", {{"motor_lag", 0}, {"latency", 0}}}};
  const auto [unaware, unaware_bound] = bind("slow", unaware_config);
  ASSERT_EQ(unaware_bound.status, 200) << unaware_bound.body;
  const json kept = server_->get_json("/api/v1/sessions/" + unaware)["config"]["control"]["model"];
  EXPECT_EQ(kept, (json{{"motor_lag", 0.0}, {"latency", 0.0}}));
  const json m_unaware = run(unaware, *r, kDuration);
  ASSERT_EQ(m_unaware["stop_reason"], "duration") << m_unaware.dump();

  const double e_aware = m_aware["mean_error_after_2s"];
  const double e_unaware = m_unaware["mean_error_after_2s"];
  std::printf(
      "figure-eight %.0f s on the slow robot: robot's model %.1f mm (%.0f %% saturated), "
      "report's law %.1f mm (%.0f %% saturated), %.1fx\n",
      kDuration, 1e3 * e_aware, 100.0 * m_aware["saturated_fraction"].get<double>(),
      1e3 * e_unaware, 100.0 * m_unaware["saturated_fraction"].get<double>(), e_unaware / e_aware);
  // Measured at load 11-14 on the 2-core shared machine: the identified model (lag 0.225 s,
  // dead time 149.5 ms) 7.4 mm, the report's law 34.2 mm (4.6x), neither saturating; the
  // simulated figure-8 on the slow lab robot reads 5.7 against 39.8 mm with all options.
  EXPECT_LT(e_aware, 0.5 * e_unaware);
}

}  // namespace
}  // namespace ddrive::test
