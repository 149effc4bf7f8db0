// The real ddrive-server over loopback: lifecycle, streams, bad input, token/Host/Origin,
// static files.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <iterator>
#include <map>

#include "../api/openapi_routes.h"
#include "server_harness.h"

namespace ddrive::testing {
namespace {

std::string create_session(Client& client, const std::string& config) {
  const Reply reply = client.post("/api/v1/sessions", config);
  EXPECT_EQ(reply.status, 201) << reply.body;
  return reply.json_body()["id"];
}

TEST(Server, StartupLineGivesADashboardUrl) {
  ServerProcess server;
  EXPECT_NE(server.startup_line().find("/?token=" + std::string(kToken)), std::string::npos);
}

TEST(Server, SessionLifecycle) {
  ServerProcess server;
  Client client(server.port());
  EXPECT_EQ(client.request(http::verb::get, "/healthz", {}, {}, false).status, 200);
  const std::string id = create_session(client, R"({"duration": 1, "dt": 0.05})");
  const std::string base = "/api/v1/sessions/" + id;
  EXPECT_EQ(client.get(base).json_body()["state"], "created");
  EXPECT_EQ(client.get("/api/v1/sessions").json_body()["sessions"].size(), 1U);

  Reply reply = client.post(base + "/start", R"({"rate": "max"})");
  ASSERT_EQ(reply.status, 200) << reply.body;
  ASSERT_TRUE(eventually([&] { return client.get(base).json_body()["state"] == "finished"; }));
  json session = client.get(base).json_body();
  EXPECT_EQ(session["step"], 20);
  EXPECT_EQ(session["frame"]["step"], 19);
  EXPECT_EQ(session["metrics"]["steps"], 20);
  EXPECT_EQ(session["stop_reason"], "duration");

  const json frames = client.get(base + "/frames").json_body();
  ASSERT_EQ(frames["frames"].size(), 20U);
  for (int i = 0; i < 20; ++i) EXPECT_EQ(frames["frames"][i]["step"], i);
  reply =
      client.request(http::verb::get, base + "/frames?from=5&to=7", {}, {{"Accept", "text/csv"}});
  EXPECT_EQ(reply.header(http::field::content_type).substr(0, 8), "text/csv");
  EXPECT_EQ(std::count(reply.body.begin(), reply.body.end(), '\n'), 3);

  EXPECT_EQ(client.request(http::verb::patch, base, R"({"dt": 0.1})").status, 409);
  EXPECT_EQ(client.post(base + "/pause").status, 409);
  EXPECT_EQ(client.post(base + "/reset").json_body()["state"], "created");
  EXPECT_EQ(client.request(http::verb::patch, base, R"({"dt": 0.1})").json_body()["total_steps"],
            10);

  // Pause and resume at 1x, retune while paused, stop.
  ASSERT_EQ(client.post(base + "/start", R"({"rate": 1})").status, 200);
  EXPECT_EQ(client.post(base + "/pause").json_body()["state"], "paused");
  reply = client.request(http::verb::patch, base, R"({"lqr": {"q": [10, 10, 1]}})");
  EXPECT_EQ(reply.status, 200) << reply.body;
  EXPECT_EQ(client.request(http::verb::patch, base, R"({"duration": 5})").status, 409);
  EXPECT_EQ(client.post(base + "/start").json_body()["state"], "running");
  EXPECT_EQ(client.post(base + "/stop").json_body()["state"], "stopped");

  EXPECT_EQ(client.request(http::verb::delete_, base).status, 204);
  EXPECT_EQ(client.get(base).status, 404);
}

TEST(Server, ASessionOnTheRealisticPlantRecordsTheTruePoseApart) {
  ServerProcess server;
  Client client(server.port());
  const std::string id =
      create_session(client, R"({"duration": 2, "plant": {"motor_lag": 0.06, "latency": 0.05,
                  "encoder_ticks": 1440, "motor_gain": [1.0, 0.95], "seed": 3}})");
  const std::string base = "/api/v1/sessions/" + id;
  json session = client.get(base).json_body();
  EXPECT_EQ(session["plant"], "realistic");
  EXPECT_EQ(session["config"]["plant"]["encoder_ticks"], 1440);
  ASSERT_EQ(client.post(base + "/start", R"({"rate": "max"})").status, 200);
  ASSERT_TRUE(eventually([&] { return client.get(base).json_body()["state"] == "finished"; }));
  const json frames = client.get(base + "/frames").json_body()["frames"];
  ASSERT_EQ(frames.size(), 40U);
  for (const json& frame : frames) {
    ASSERT_TRUE(frame.contains("x_true")) << frame.dump();
    EXPECT_DOUBLE_EQ(frame["error"].get<double>(),
                     std::hypot(frame["x_true"].get<double>() - frame["x_ref"].get<double>(),
                                frame["y_true"].get<double>() - frame["y_ref"].get<double>()));
  }
  // The same config through /simulate gives the same frames: one plant in core for both.
  const json batch = client.post("/api/v1/simulate", session["config"].dump()).json_body();
  ASSERT_EQ(batch["frames"].size(), 40U);
  EXPECT_EQ(batch["frames"][39]["x_true"], frames[39]["x_true"]);
  EXPECT_EQ(batch["frames"][39]["theta"], frames[39]["theta"]);
  const Reply csv = client.request(http::verb::get, base + "/frames?format=csv");
  EXPECT_NE(csv.body.find(",measured_right,tau,x_true,y_true,theta_true\n"), std::string::npos);
  // The plant is part of the run's history: a paused session may not change it.
  EXPECT_EQ(client.post(base + "/reset").status, 200);
  ASSERT_EQ(client.post(base + "/start", R"({"rate": 1})").status, 200);
  ASSERT_EQ(client.post(base + "/pause").status, 200);
  EXPECT_EQ(client.request(http::verb::patch, base, R"({"plant": {"latency": 0}})").status, 409);
}

TEST(Server, StreamAt1xDeliversEveryStepInOrder) {
  ServerProcess server;
  Client client(server.port());
  const std::string id = create_session(client, R"({"duration": 1, "dt": 0.05})");
  StreamClient stream(server.port(), "/api/v1/sessions/" + id + "/stream?token=" + kToken);
  const json hello = stream.read();
  ASSERT_EQ(hello["type"], "hello");
  EXPECT_EQ(hello["session"]["state"], "created");
  EXPECT_EQ(hello["config"]["duration"], 1.0);
  EXPECT_TRUE(hello["frames"].empty());

  stream.send(R"({"type": "start", "rate": 1})");
  std::vector<long> steps;
  std::vector<std::string> states;
  while (states.empty() || states.back() != "finished") {
    const json message = stream.read();
    if (message["type"] == "frame") steps.push_back(message["frame"]["step"]);
    if (message["type"] == "state") states.push_back(message["state"]);
  }
  ASSERT_EQ(steps.size(), 20U);
  for (long i = 0; i < 20; ++i) EXPECT_EQ(steps[static_cast<std::size_t>(i)], i);
  EXPECT_EQ(states.front(), "running");

  // A refused command answers with an error message on the stream.
  stream.send(R"({"type": "pause"})");
  const json error = stream.read();
  EXPECT_EQ(error["type"], "error");
  EXPECT_EQ(error["status"], 409);
  stream.send(R"({"type": "warp"})");
  EXPECT_EQ(stream.read()["pointer"], "/type");
}

TEST(Server, LateJoinerGetsTheHistoryThenEveryNextStep) {
  ServerProcess server;
  Client client(server.port());
  const std::string id = create_session(client, R"({"duration": 1.5, "dt": 0.05})");
  ASSERT_EQ(client.post("/api/v1/sessions/" + id + "/start").status, 200);
  ASSERT_TRUE(
      eventually([&] { return client.get("/api/v1/sessions/" + id).json_body()["step"] >= 5; }));
  StreamClient stream(server.port(), "/api/v1/sessions/" + id + "/stream?token=" + kToken);
  const json hello = stream.read();
  ASSERT_EQ(hello["type"], "hello");
  std::vector<long> steps;
  for (const json& frame : hello["frames"]) steps.push_back(frame["step"]);
  EXPECT_GE(steps.size(), 5U);
  for (;;) {
    const json message = stream.read();
    if (message["type"] == "frame") steps.push_back(message["frame"]["step"]);
    if (message["type"] == "state" && message["state"] == "finished") break;
  }
  ASSERT_EQ(steps.size(), 30U);
  for (long i = 0; i < 30; ++i) EXPECT_EQ(steps[static_cast<std::size_t>(i)], i);
}

TEST(Server, FleetStreamSummariesAndEvents) {
  ServerProcess server;
  Client client(server.port());
  StreamClient fleet(server.port(), std::string("/api/v1/stream?token=") + kToken);
  const json first = fleet.read();
  EXPECT_EQ(first["type"], "fleet");
  EXPECT_TRUE(first["sessions"].empty());
  const std::string id = create_session(client, "{}");
  bool created = false;
  bool summary = false;
  while (!created || !summary) {
    const json message = fleet.read();
    if (message["type"] == "created") created = message["session"]["id"] == id;
    if (message["type"] == "fleet" && message["sessions"].size() == 1) summary = true;
  }
  EXPECT_EQ(client.post("/api/v1/estop", R"({"engaged": true})").status, 200);
  for (;;) {
    const json message = fleet.read();
    if (message["type"] == "estop") {
      EXPECT_EQ(message["engaged"], true);
      break;
    }
  }
  EXPECT_EQ(client.post("/api/v1/sessions/" + id + "/start").status, 409);
}

TEST(Server, FleetStreamMapViewBesideTheFullOne) {
  ServerProcess server;
  Client client(server.port());
  const std::string token = std::string("token=") + kToken;
  StreamClient full(server.port(), "/api/v1/stream?" + token);
  StreamClient map(server.port(), "/api/v1/stream?view=map&" + token);
  EXPECT_EQ(full.read()["type"], "fleet");
  const json first = map.read();
  EXPECT_EQ(first["type"], "fleet_map");
  EXPECT_EQ(first["sessions"]["id"], json::array());
  // A run that ends at once (rate max): every summary after it shows the same last frame, so
  // the two views can be held against each other.
  const std::string id = create_session(
      client, R"({"duration": 2, "initial_pose": {"x": 1.5, "y": -2, "theta": 0.3}})");
  ASSERT_EQ(client.post("/api/v1/sessions/" + id + "/start", R"({"rate": "max"})").status, 200);
  // Each client gets the summaries in its own view and every event: reads until it has seen
  // `created`, the `state` that ends the run and a summary that shows the run finished.
  const auto until_finished = [&](StreamClient& stream, const std::string& type,
                                  const std::string& other, auto finished) {
    bool created = false;
    bool ended = false;
    json sessions;
    while (!created || !ended || sessions.is_null()) {
      const json message = stream.read();
      EXPECT_NE(message["type"], other);
      if (message["type"] == "created" && message["session"]["id"] == id) created = true;
      if (message["type"] == "state" && message["id"] == id && message["state"] == "finished") {
        ended = true;
      }
      if (message["type"] == type && finished(message["sessions"])) sessions = message["sessions"];
    }
    return sessions;
  };
  const json columns = until_finished(map, "fleet_map", "fleet", [](const json& s) {
    return s["state"].size() == 1 && s["state"][0] == "finished";
  });
  const json summaries = until_finished(full, "fleet", "fleet_map", [](const json& s) {
    return s.size() == 1 && s[0]["state"] == "finished";
  });
  const json& summary = summaries[0];
  const json& frame = summary["frame"];
  ASSERT_TRUE(frame.is_object());
  EXPECT_EQ(columns["id"][0], id);
  EXPECT_EQ(columns["step"][0], summary["step"]);
  EXPECT_EQ(columns["step"][0], 40);  // 2 s at 0.05 s a step
  EXPECT_EQ(columns["stop_reason"][0], "duration");
  EXPECT_EQ(columns["plant"][0], summary["plant"]);
  EXPECT_TRUE(columns["robot"][0].is_null());
  EXPECT_TRUE(columns["link"][0].is_null());
  // The same last frame, rounded: t to 1 ms, x, y and error to 0.1 mm, theta to 1e-4 rad.
  EXPECT_NEAR(columns["t"][0].get<double>(), frame["t"].get<double>(), 0.5e-3);
  for (const char* field : {"x", "y", "theta", "error"}) {
    EXPECT_NEAR(columns[field][0].get<double>(), frame[field].get<double>(), 0.5e-4) << field;
  }
  EXPECT_NEAR(columns["saturated_fraction"][0].get<double>(),
              summary["saturated_fraction"].get<double>(), 0.5e-4);
  // A view the server does not know is refused before the upgrade, naming the parameter.
  const std::string self = "http://127.0.0.1:" + std::to_string(server.port());
  EXPECT_EQ(upgrade_status(server.port(), "/api/v1/stream?view=table&" + token, self), 422);
  EXPECT_EQ(upgrade_status(server.port(), "/api/v1/stream?view=full&" + token, self), 101);
  EXPECT_EQ(upgrade_status(server.port(), "/api/v1/stream?view=map&" + token, self), 101);
}

TEST(Server, FleetSummariesAreNumberedByTheirTick) {
  ServerProcess server;
  Client client(server.port());
  create_session(client, "{}");
  const std::string token = std::string("token=") + kToken;
  StreamClient full(server.port(), "/api/v1/stream?" + token);
  StreamClient map(server.port(), "/api/v1/stream?view=map&" + token);
  // A client that reads is sent every summary: after the first message (the latest tick, n),
  // n + 1, n + 2, ... with no gap, tick k at tick 0's time + k * 200 ms. The two views of one
  // tick carry the same number and time.
  std::map<std::uint64_t, std::int64_t> time_of;
  for (auto* stream : {&full, &map}) {
    std::uint64_t previous = 0;
    for (int i = 0; i < 6; ++i) {
      const json message = stream->read();
      ASSERT_TRUE(message.contains("tick")) << message.dump();
      const std::uint64_t tick = message["tick"];
      const std::int64_t time = message["tick_time"];
      if (i > 0) {
        EXPECT_EQ(tick, previous + 1) << "message " << i;
      }
      previous = tick;
      EXPECT_EQ(time_of.emplace(tick, time).first->second, time) << "tick " << tick << " twice";
    }
  }
  const std::int64_t epoch =
      time_of.begin()->second - static_cast<std::int64_t>(time_of.begin()->first) * 200;
  for (const auto& entry : time_of) {
    EXPECT_EQ(entry.second, epoch + static_cast<std::int64_t>(entry.first) * 200) << entry.first;
  }
}

TEST(Server, BadInputIsAProblemAndChangesNothing) {
  ServerProcess server;
  Client client(server.port());
  const std::vector<std::pair<std::string, int>> cases = {
      {R"({"unknown": 1})", 422},
      {R"({"dt": "fast"})", 422},
      {R"({"dt": NaN})", 422},
      {R"({"dt": Infinity})", 422},
      {R"({"dt": -Infinity})", 422},
      {R"({"duration": 1e309})", 422},
      {R"({"dt": 5})", 422},
      {R"({"duration": 86401})", 422},
      {R"({"initial_pose": {"theta": -3.5}})", 422},
      {R"({"tolerance": -1})", 422},
      {R"({"lqr": {"r": [1, 0]}})", 422},
      {std::string(100, '[') + std::string(100, ']'), 400},
      {"{\"a\": ", 400},
  };
  for (const auto& [body, status] : cases) {
    const Reply reply = client.post("/api/v1/sessions", body);
    EXPECT_EQ(reply.status, status) << body << " -> " << reply.body;
    EXPECT_EQ(reply.header(http::field::content_type), "application/problem+json");
    const json problem = reply.json_body();
    EXPECT_EQ(problem["status"], status);
    if (status == 422) {
      EXPECT_TRUE(problem.contains("pointer")) << reply.body;
    }
  }
  json waypoints = json::array();
  for (int i = 0; i < 10001; ++i) waypoints.push_back({i, 0});
  const Reply many = client.post(
      "/api/v1/sessions", json{{"mode", "path"}, {"path", {{"waypoints", waypoints}}}}.dump());
  EXPECT_EQ(many.status, 422);
  EXPECT_EQ(client.get("/api/v1/sessions").json_body()["sessions"].size(), 0U);
}

TEST(Server, TokenHostAndOriginChecks) {
  ServerProcess server;
  Client client(server.port());
  EXPECT_EQ(client.request(http::verb::get, "/api/v1/sessions", {}, {}, false).status, 401);
  EXPECT_EQ(client
                .request(http::verb::get, "/api/v1/sessions", {},
                         {{"Authorization", "Bearer nope"}}, false)
                .status,
            401);
  EXPECT_EQ(
      client.request(http::verb::get, "/api/v1/sessions", {}, {{"Host", "evil.example:80"}}).status,
      421);
  EXPECT_EQ(client
                .request(http::verb::get, "/api/v1/sessions", {},
                         {{"Host", "localhost:" + std::to_string(server.port())}})
                .status,
            200);
  // Static files need no token but the right Host.
  EXPECT_EQ(client.request(http::verb::get, "/", {}, {}, false).status, 200);
  EXPECT_EQ(client.request(http::verb::get, "/", {}, {{"Host", "rebind.example"}}, false).status,
            421);

  const std::string fleet = "/api/v1/stream?token=" + std::string(kToken);
  const std::string self = "http://127.0.0.1:" + std::to_string(server.port());
  EXPECT_EQ(upgrade_status(server.port(), fleet, "http://evil.example"), 403);
  EXPECT_EQ(upgrade_status(server.port(), fleet, self), 101);
  EXPECT_EQ(upgrade_status(server.port(), fleet, ""), 101);
  EXPECT_EQ(upgrade_status(server.port(), "/api/v1/stream", self), 401);
  EXPECT_EQ(upgrade_status(server.port(), "/api/v1/stream?token=wrong", self), 401);
  EXPECT_EQ(upgrade_status(server.port(),
                           "/api/v1/sessions/none/stream?token=" + std::string(kToken), self),
            404);
  // No CORS headers unless configured.
  const Reply reply =
      client.request(http::verb::get, "/api/v1/sessions", {}, {{"Origin", "http://evil.example"}});
  EXPECT_EQ(reply.header(http::field::access_control_allow_origin), "");
}

TEST(Server, StaticFilesOpenApiAndMetrics) {
  ServerProcess server;
  Client client(server.port());
  Reply reply = client.request(http::verb::get, "/", {}, {}, false);
  EXPECT_EQ(reply.status, 200);
  EXPECT_EQ(reply.header(http::field::content_type), "text/html; charset=utf-8");
  EXPECT_EQ(reply.header(http::field::cache_control), "no-cache");
  const std::string etag = reply.header(http::field::etag);
  EXPECT_FALSE(etag.empty());
  EXPECT_EQ(
      client.request(http::verb::get, "/index.html", {}, {{"If-None-Match", etag}}, false).status,
      304);
  reply = client.request(http::verb::get, "/app.js", {}, {}, false);
  EXPECT_EQ(reply.header(http::field::content_type), "text/javascript; charset=utf-8");
  EXPECT_EQ(client.request(http::verb::get, "/../../etc/passwd", {}, {}, false).status, 404);
  EXPECT_EQ(client.request(http::verb::get, "/%2e%2e/x", {}, {}, false).status, 404);
  EXPECT_EQ(client.request(http::verb::get, "/missing.css", {}, {}, false).status, 404);

  reply = client.get("/api/v1/openapi.yaml");
  EXPECT_EQ(reply.status, 200);
  std::ifstream spec(DDRIVE_OPENAPI_FILE);
  EXPECT_EQ(reply.body, std::string(std::istreambuf_iterator<char>(spec), {}));

  client.get("/api/v1/curves");
  reply = client.get("/metrics");
  EXPECT_NE(reply.body.find("ddrive_sessions{state=\"running\"}"), std::string::npos);
  EXPECT_NE(reply.body.find("ddrive_http_requests_total{route=\"curves\",code=\"2xx\"} 1"),
            std::string::npos);
  EXPECT_NE(reply.body.find("ddrive_frames_dropped_total"), std::string::npos);
  // The report's five scenarios and the lab robot as it really is.
  EXPECT_EQ(client.get("/api/v1/presets").json_body()["presets"].size(), 6U);
}

// Every route the OpenAPI description names is in the server's route table (the standard
// routes and those the server adds, e.g. the robots'): none gets the router's own 404/405.
TEST(Server, EveryRouteOfTheSpecIsServed) {
  ServerProcess server;
  Client client(server.port());
  std::ifstream in(DDRIVE_OPENAPI_FILE);
  const std::string yaml{std::istreambuf_iterator<char>(in), {}};
  static const std::map<std::string, http::verb> kVerbs = {{"GET", http::verb::get},
                                                           {"POST", http::verb::post},
                                                           {"PUT", http::verb::put},
                                                           {"PATCH", http::verb::patch},
                                                           {"DELETE", http::verb::delete_}};
  int checked = 0;
  for (const std::string& route : test::openapi_routes(yaml)) {
    const std::size_t space = route.find(' ');
    std::string path = route.substr(space + 1);
    // Path parameters as an id nobody has.
    for (std::size_t open = path.find('{'); open != std::string::npos; open = path.find('{')) {
      path.replace(open, path.find('}', open) - open + 1, "none");
    }
    const Reply reply = client.request(kVerbs.at(route.substr(0, space)), path);
    ++checked;
    if (reply.status == 404 || reply.status == 405) {
      const std::string detail = reply.json_body().value("detail", "");
      EXPECT_NE(detail, "no such resource") << route;
      EXPECT_NE(detail, "method not allowed") << route;
    }
  }
  EXPECT_GE(checked, 20);
}

TEST(Server, SummariesCarryTheSaturationSharesAndRunsAreListedWithTheirPlant) {
  ServerProcess server;
  Client client(server.port());
  // The default figure-8 asks up to about 1.4 m/s of a plant that caps at 0.388 m/s: the
  // constrained run saturates often.
  const std::string id =
      create_session(client, R"({"duration": 6, "constraints": {"enabled": true}})");
  const std::string base = "/api/v1/sessions/" + id;
  ASSERT_EQ(client.post(base + "/start", R"({"rate": "max"})").status, 200);
  ASSERT_TRUE(eventually([&] { return client.get(base).json_body()["state"] == "finished"; }));
  const json session = client.get(base).json_body();
  const json frames = client.get(base + "/frames").json_body()["frames"];
  ASSERT_EQ(frames.size(), 120U);
  // Worked out from the frames: the share over the run, and over the last 20 steps.
  long saturated = 0;
  long recent = 0;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    if (!frames[i]["saturated"].get<bool>()) continue;
    ++saturated;
    if (i + 20 >= frames.size()) ++recent;
  }
  EXPECT_GT(saturated, 0);
  EXPECT_DOUBLE_EQ(session["saturated_fraction"].get<double>(),
                   static_cast<double>(saturated) / 120.0);
  EXPECT_DOUBLE_EQ(session["saturated_fraction"].get<double>(),
                   session["metrics"]["saturated_fraction"].get<double>());
  EXPECT_DOUBLE_EQ(session["saturated_recent"].get<double>(), static_cast<double>(recent) / 20.0);
  EXPECT_TRUE(session["link"].is_null());
  EXPECT_EQ(client.get("/api/v1/sessions").json_body()["sessions"][0]["saturated_fraction"],
            session["saturated_fraction"]);

  // The run is recorded; the list names its plant and mode and summarizes its config.
  json runs;
  ASSERT_TRUE(eventually([&] {
    runs = client.get("/api/v1/runs").json_body()["runs"];
    return runs.size() == 1 && runs[0]["state"] != "running";
  }));
  EXPECT_EQ(runs[0]["session"], id);
  EXPECT_EQ(runs[0]["plant"], "constrained");
  EXPECT_EQ(runs[0]["mode"], "trajectory");
  EXPECT_FALSE(runs[0].contains("config"));
  EXPECT_EQ(runs[0]["summary"]["trajectory"], session["config"]["trajectory"]);
  EXPECT_FALSE(runs[0]["summary"].contains("path"));
  EXPECT_EQ(runs[0]["metrics"]["saturated_fraction"], session["metrics"]["saturated_fraction"]);
  EXPECT_EQ(client.get("/api/v1/runs?mode=trajectory&plant=constrained").json_body()["runs"].size(),
            1U);
  EXPECT_TRUE(client.get("/api/v1/runs?mode=path").json_body()["runs"].empty());
  EXPECT_TRUE(client.get("/api/v1/runs?plant=ideal").json_body()["runs"].empty());
  EXPECT_EQ(client.get("/api/v1/runs?mode=circle").status, 422);
  EXPECT_EQ(client.get("/api/v1/runs?limit=0").status, 422);
  EXPECT_EQ(client.get("/api/v1/runs?limit=1").json_body()["runs"].size(), 1U);
}

// A run is recorded as it ended, even when its session is deleted or reset before the
// recorder gets to it. The recorder takes one run at a time: a long run's record (12,000
// frames) holds it while two short runs end, one deleted and one reset at once.
TEST(Server, ARunDeletedOrResetAsItEndsIsRecordedAsItEnded) {
  ServerProcess server;
  Client client(server.port());
  const std::string long_run = create_session(client, R"({"duration": 600})");
  const std::string deleted = create_session(client, R"({"duration": 1})");
  const std::string reset = create_session(client, R"({"duration": 1})");
  const auto state = [&](const std::string& id) {
    return client.get("/api/v1/sessions/" + id).json_body()["state"];
  };
  for (const std::string& id : {long_run, deleted, reset}) {
    ASSERT_EQ(client.post("/api/v1/sessions/" + id + "/start", R"({"rate": "max"})").status, 200);
    ASSERT_TRUE(eventually([&] { return state(id) == "finished"; }));
  }
  EXPECT_EQ(client.request(http::verb::delete_, "/api/v1/sessions/" + deleted).status, 204);
  EXPECT_EQ(client.post("/api/v1/sessions/" + reset + "/reset").status, 200);

  json runs;
  ASSERT_TRUE(eventually([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));  // each list reads the store
    runs = client.get("/api/v1/runs").json_body()["runs"];
    // Listed from their first batch on: each record's end comes with a later one.
    return runs.size() == 3 && std::all_of(runs.begin(), runs.end(), [](const json& run) {
             return run["state"] != "running";
           });
  })) << runs.dump();
  for (const json& run : runs) {
    // 1 s at dt 0.05 is 20 frames; 600 s is 12,000.
    const bool short_run = run["session"] != long_run;
    EXPECT_EQ(run["state"], "finished") << run.dump();
    EXPECT_EQ(run["frames"], short_run ? 20 : 12000) << run.dump();
  }
}

TEST(Server, SimulateFigureEight) {
  ServerProcess server;
  Client client(server.port());
  const Reply reply = client.post("/api/v1/simulate", R"({"duration": 60})");
  ASSERT_EQ(reply.status, 200);
  const json result = reply.json_body();
  EXPECT_EQ(result["frames"].size(), 1200U);
  EXPECT_LT(result["metrics"]["mean_error_after_2s"].get<double>(), 0.01);
}

TEST(Server, ACompareRunsOffTheIoThreadAndItsJobMatchesIt) {
  // One I/O thread: a compare on it would hold every other request until it is done.
  ServerProcess server({"--threads", "1"});
  json suite = {
      {"scenarios", json::array()},
      {"variants", json::array({{{"name", "report LQR"}},
                                {{"name", "Q x10"}, {"patch", {{"lqr", {{"q", {10, 10, 1}}}}}}}})},
      {"seeds", json::array({1, 2})}};
  for (int i = 0; i < 16; ++i) {
    suite["scenarios"].push_back(
        {{"name", "figure-8 " + std::to_string(i)},
         {"config", {{"duration", 600}, {"plant", {{"motor_lag", 0.06}}}}}});
  }
  // 16 scenarios x 2 variants x 2 seeds x 12000 steps = 768000 steps: most of a second or more.
  std::atomic<bool> compared{false};
  Reply big;
  std::thread comparing([&] {
    Client client(server.port());
    big = client.post("/api/v1/compare", suite.dump());
    compared = true;
  });
  Client client(server.port());
  std::this_thread::sleep_for(std::chrono::milliseconds(50));  // the compare is under way
  for (int i = 0; i < 5; ++i) EXPECT_EQ(client.get("/healthz").status, 200);
  EXPECT_FALSE(compared.load()) << "the health checks waited for the compare";
  comparing.join();
  ASSERT_EQ(big.status, 200) << big.body;
  EXPECT_EQ(big.json_body()["rows"].size(), 64U);

  // The same suite, shorter, as a background job: the same rows but for the timings.
  for (json& scenario : suite["scenarios"]) scenario["config"]["duration"] = 5;
  const Reply sync = client.post("/api/v1/compare", suite.dump());
  ASSERT_EQ(sync.status, 200);
  const Reply started = client.post("/api/v1/compare/jobs", suite.dump());
  ASSERT_EQ(started.status, 202) << started.body;
  const std::string id = started.json_body()["id"];
  json job;
  for (int i = 0; i < 500; ++i) {
    job = client.get("/api/v1/compare/jobs/" + id).json_body();
    if (job["state"] != "running") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_EQ(job["state"], "done");
  const json& rows = job["result"]["rows"];
  const json expected = sync.json_body()["rows"];
  ASSERT_EQ(rows.size(), expected.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i]["rms_error"], expected[i]["rms_error"]);
    EXPECT_EQ(rows[i]["seed"], expected[i]["seed"]);
  }
}

}  // namespace
}  // namespace ddrive::testing
