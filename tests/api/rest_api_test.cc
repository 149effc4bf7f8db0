// The REST layer without sockets: requests are built by hand and dispatched through the
// route table, as the server does.
#include <gtest/gtest.h>

#include <chrono>
#include <set>
#include <thread>

#include "ddrive/api/compare_jobs.h"
#include "ddrive/api/config_json.h"
#include "ddrive/api/handlers.h"
#include "ddrive/api/json_input.h"
#include "ddrive/api/problem.h"
#include "ddrive/api/router.h"
#include "ddrive/api/scorecard.h"
#include "fake_registry.h"
#include "openapi_routes.h"

namespace ddrive::api {
namespace {

using nlohmann::json;

constexpr const char* kToken = "0123456789abcdef0123456789abcdef";

class RestApi : public ::testing::Test {
 protected:
  Response call(Method method, std::string_view target, std::string_view body = {},
                std::string authorization = std::string("Bearer ") + kToken,
                std::string_view accept = {}) {
    Request request;
    request.method = method;
    set_target(request, target);
    request.body = body;
    request.accept = accept;
    request.authorization = authorization;
    Response response = routes_.dispatch(request, context_).response;
    response.body = drain_body(response);  // a streamed body, whole
    return response;
  }
  json call_json(Method method, std::string_view target, std::string_view body = {}) {
    last_ = call(method, target, body);
    return json::parse(last_.body);
  }
  // A 4xx problem: its status and pointer.
  void expect_problem(const Response& response, int status, const std::string& pointer = {}) {
    EXPECT_EQ(response.status, status) << response.body;
    EXPECT_EQ(response.content_type, "application/problem+json");
    const json body = json::parse(response.body);
    EXPECT_EQ(body["status"], status);
    EXPECT_TRUE(body.contains("title"));
    EXPECT_TRUE(body.contains("detail"));
    if (!pointer.empty()) {
      EXPECT_EQ(body.value("pointer", ""), pointer) << response.body;
    }
  }
  std::string create() {
    const json session = call_json(Method::kPost, "/api/v1/sessions", R"({"duration": 2})");
    EXPECT_EQ(last_.status, 201);
    return session["id"];
  }

  testing::FakeRegistry registry_;
  Context context_{registry_, kToken, {}, [] { return std::string("ddrive_up 1\n"); }};
  RouteTable routes_ = RouteTable::standard();
  Response last_;
};

TEST(JsonInput, ParsesOrdinaryDocuments) {
  const json value = parse_json(R"({"a": [1, 2.5, "x", null, true], "b": {"c": -3}})");
  EXPECT_EQ(value["a"][1], 2.5);
  EXPECT_EQ(value["b"]["c"], -3);
}

TEST(JsonInput, RejectsNestingDeeperThan64WithoutBuildingIt) {
  std::string ok(64, '[');
  ok += std::string(64, ']');
  EXPECT_NO_THROW(parse_json(ok));
  std::string deep(100000, '[');
  deep += std::string(100000, ']');
  try {
    parse_json(deep);
    FAIL();
  } catch (const ApiError& e) {
    EXPECT_EQ(e.status(), 400);
  }
}

TEST(JsonInput, NonFiniteNumbersNameTheField) {
  for (const char* text :
       {R"({"lqr": {"q": [1, NaN, 1]}})", R"({"lqr": {"q": [1, Infinity, 1]}})",
        R"({"lqr": {"q": [1, -Infinity, 1]}})", R"({"lqr": {"q": [1, 1e309, 1]}})",
        R"({"lqr": {"q": [1, -1e309, 1]}})", R"({"lqr": {"q": [1, nan, 1]}})"}) {
    try {
      parse_json(text);
      FAIL() << text;
    } catch (const ApiError& e) {
      EXPECT_EQ(e.status(), 422) << text;
      EXPECT_EQ(e.pointer(), "/lqr/q/1") << text;
    }
  }
}

TEST(JsonInput, DuplicateKeysAndSyntaxErrors) {
  try {
    parse_json(R"({"dt": 0.1, "dt": 0.2})");
    FAIL();
  } catch (const ApiError& e) {
    EXPECT_EQ(e.status(), 422);
    EXPECT_EQ(e.pointer(), "/dt");
  }
  for (const char* text : {"", "{", "{\"a\":}", "[1,]", "nul", "\"\xff\""}) {
    try {
      parse_json(text);
      FAIL() << text;
    } catch (const ApiError& e) {
      EXPECT_EQ(e.status(), 400) << text;
    }
  }
}

TEST(JsonInput, AnOptionalTextIsAStringOrNull) {
  std::string out;
  append_json_string_or_null(out, std::nullopt);
  out += ',';
  append_json_string_or_null(out, std::string("lab \"2\""));
  EXPECT_EQ(out, R"(null,"lab \"2\"")");
}

TEST(Http, QueryAndTokenHelpers) {
  EXPECT_EQ(query_param("a=1&token=x%2By&b", "token"), "x+y");
  EXPECT_EQ(query_param("a=1", "token"), std::nullopt);
  EXPECT_EQ(query_param("token=%zz", "token"), std::nullopt);
  EXPECT_TRUE(constant_time_equal("secret", "secret"));
  EXPECT_FALSE(constant_time_equal("secreT", "secret"));
  EXPECT_FALSE(constant_time_equal("secretlonger", "secret"));
  EXPECT_FALSE(constant_time_equal("", ""));
}

TEST_F(RestApi, HealthNeedsNoTokenEverythingElseDoes) {
  EXPECT_EQ(call(Method::kGet, "/healthz", {}, "").status, 200);
  expect_problem(call(Method::kGet, "/api/v1/sessions", {}, ""), 401);
  expect_problem(call(Method::kGet, "/api/v1/sessions", {}, "Bearer wrong"), 401);
  expect_problem(call(Method::kGet, "/metrics", {}, ""), 401);
  EXPECT_EQ(call(Method::kGet, "/metrics").body, "ddrive_up 1\n");
  const Response unauthorized = call(Method::kGet, "/api/v1/curves", {}, "Basic abc");
  ASSERT_NE(unauthorized.header("WWW-Authenticate"), nullptr);
  // The query token is for WebSocket upgrades only.
  expect_problem(call(Method::kGet, std::string("/api/v1/sessions?token=") + kToken, {}, ""), 401);
}

TEST_F(RestApi, UnknownPathsAndMethods) {
  expect_problem(call(Method::kGet, "/api/v1/nothing"), 404);
  const Response response = call(Method::kPut, "/api/v1/sessions");
  expect_problem(response, 405);
  ASSERT_NE(response.header("Allow"), nullptr);
  EXPECT_EQ(*response.header("Allow"), "GET, POST");
  expect_problem(call(Method::kGet, "/api/v1/sessions/nope"), 404);
  expect_problem(call(Method::kGet, "/api/v1/sessions/x/stream"), 426);
}

TEST_F(RestApi, SessionLifecycle) {
  const std::string id = create();
  EXPECT_EQ(*last_.header("Location"), "/api/v1/sessions/" + id);
  json session = call_json(Method::kGet, "/api/v1/sessions/" + id);
  EXPECT_EQ(session["state"], "created");
  EXPECT_EQ(session["config"]["duration"], 2.0);
  EXPECT_TRUE(session["frame"].is_null());
  EXPECT_EQ(call_json(Method::kGet, "/api/v1/sessions")["sessions"].size(), 1U);

  session = call_json(Method::kPatch, "/api/v1/sessions/" + id, R"({"lqr": {"q": [2, 2, 1]}})");
  EXPECT_EQ(last_.status, 200);
  EXPECT_EQ(session["config"]["lqr"]["q"][0], 2.0);

  session = call_json(Method::kPost, "/api/v1/sessions/" + id + "/start", R"({"rate": "max"})");
  EXPECT_EQ(session["state"], "finished");
  session = call_json(Method::kGet, "/api/v1/sessions/" + id);
  EXPECT_EQ(session["frame"]["step"], 39);
  EXPECT_EQ(session["metrics"]["steps"], 40);

  const json frames = call_json(Method::kGet, "/api/v1/sessions/" + id + "/frames?from=10&to=20");
  ASSERT_EQ(frames["frames"].size(), 10U);
  EXPECT_EQ(frames["frames"][0]["step"], 10);
  const Response csv = call(Method::kGet, "/api/v1/sessions/" + id + "/frames", {},
                            std::string("Bearer ") + kToken, "text/csv");
  EXPECT_EQ(csv.content_type.substr(0, 8), "text/csv");
  EXPECT_EQ(std::count(csv.body.begin(), csv.body.end(), '\n'), 41);
  expect_problem(call(Method::kGet, "/api/v1/sessions/" + id + "/frames?from=-1"), 422);

  // The run as MCAP: the magic first and last, a file name, 404 for an unknown id.
  const Response mcap = call(Method::kGet, "/api/v1/sessions/" + id + "/mcap");
  EXPECT_EQ(mcap.status, 200);
  EXPECT_EQ(mcap.content_type, "application/octet-stream");
  ASSERT_GT(mcap.body.size(), 16U);
  EXPECT_EQ(mcap.body.substr(0, 8), std::string("\x89MCAP0\r\n", 8));
  EXPECT_EQ(mcap.body.substr(mcap.body.size() - 8), std::string("\x89MCAP0\r\n", 8));
  EXPECT_EQ(*mcap.header("Content-Disposition"),
            "attachment; filename=\"session-" + id + ".mcap\"");
  expect_problem(call(Method::kGet, "/api/v1/sessions/nobody/mcap"), 404);

  call_json(Method::kPost, "/api/v1/sessions/" + id + "/reset");
  EXPECT_EQ(call(Method::kDelete, "/api/v1/sessions/" + id).status, 204);
  expect_problem(call(Method::kGet, "/api/v1/sessions/" + id), 404);
}

TEST_F(RestApi, StartRejectsBadRates) {
  const std::string id = create();
  expect_problem(call(Method::kPost, "/api/v1/sessions/" + id + "/start", R"({"rate": 3})"), 422,
                 "/rate");
  expect_problem(call(Method::kPost, "/api/v1/sessions/" + id + "/start", R"({"rate": "fast"})"),
                 422, "/rate");
  expect_problem(call(Method::kPost, "/api/v1/sessions/" + id + "/start", R"({"speed": 1})"), 422,
                 "/speed");
  EXPECT_EQ(call_json(Method::kGet, "/api/v1/sessions/" + id)["state"], "created");
}

TEST_F(RestApi, BadConfigsAre422NamingTheFieldAndChangeNothing) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {R"({"unknown": 1})", "/unknown"},
      {R"({"robot": {"wheel_radius": 0.03, "colour": "red"}})", "/robot/colour"},
      {R"({"dt": "0.05"})", "/dt"},
      {R"({"dt": NaN})", "/dt"},
      {R"({"dt": Infinity})", "/dt"},
      {R"({"dt": -Infinity})", "/dt"},
      {R"({"duration": 1e309})", "/duration"},
      {R"({"dt": 0.0001})", "/dt"},
      {R"({"dt": 2})", "/dt"},
      {R"({"duration": 86401})", "/duration"},
      {R"({"initial_pose": {"theta": 4}})", "/initial_pose/theta"},
      {R"({"tolerance": -0.1})", "/tolerance"},
      {R"({"lqr": {"q": [1, -1, 1]}})", "/lqr/q"},
      {R"({"lqr": {"r": [[1, 2], [2, 1]]}})", "/lqr/r"},
      {R"({"mode": "teleport"})", "/mode"},
      {R"({"trajectory": {"x": {"curve": "zigzag"}}})", "/trajectory/x/curve"},
      {R"({"constraints": {"enabled": 1}})", "/constraints/enabled"},
  };
  for (const auto& [body, pointer] : cases) {
    const Response response = call(Method::kPost, "/api/v1/sessions", body);
    EXPECT_EQ(response.status, 422) << body << " -> " << response.body;
    const json problem = json::parse(response.body);
    EXPECT_TRUE(problem.value("pointer", "").starts_with(pointer))
        << body << " -> " << response.body;
  }
  json many = json::object();
  many["mode"] = "path";
  many["path"]["waypoints"] = json::array();
  for (int i = 0; i < 10001; ++i) many["path"]["waypoints"].push_back({i * 0.01, 0});
  const Response response = call(Method::kPost, "/api/v1/sessions", dump(many));
  EXPECT_EQ(response.status, 422) << response.body;
  EXPECT_TRUE(json::parse(response.body).value("pointer", "").starts_with("/path/waypoints"));
  EXPECT_EQ(registry_.size(), 0U);
}

TEST_F(RestApi, DeepNestingIs400AndMalformedJsonToo) {
  std::string deep = R"({"robot": )";
  deep += std::string(5000, '[');
  deep += std::string(5000, ']');
  deep += '}';
  expect_problem(call(Method::kPost, "/api/v1/sessions", deep), 400);
  expect_problem(call(Method::kPost, "/api/v1/sessions", "{"), 400);
  expect_problem(call(Method::kPost, "/api/v1/sessions", ""), 400);
  expect_problem(call(Method::kPost, "/api/v1/sessions", "[1, 2]"), 422);
}

TEST_F(RestApi, PatchIsAllOrNothing) {
  const std::string id = create();
  const json before = call_json(Method::kGet, "/api/v1/sessions/" + id)["config"];
  expect_problem(
      call(Method::kPatch, "/api/v1/sessions/" + id, R"({"lqr": {"q": [5, 5, 5]}, "dt": 7})"), 422,
      "/dt");
  EXPECT_EQ(call_json(Method::kGet, "/api/v1/sessions/" + id)["config"], before);
}

TEST_F(RestApi, Simulate) {
  const json result = call_json(Method::kPost, "/api/v1/simulate", R"({"duration": 60})");
  ASSERT_EQ(last_.status, 200) << last_.body;
  EXPECT_EQ(result["frames"].size(), 1200U);
  EXPECT_EQ(result["frames"][1199]["step"], 1199);
  EXPECT_EQ(result["metrics"]["steps"], 1200);
  EXPECT_LT(result["metrics"]["mean_error_after_2s"].get<double>(), 0.05);
  const json metrics_only = call_json(Method::kPost, "/api/v1/simulate?frames=false", "{}");
  EXPECT_TRUE(metrics_only["frames"].empty());
  EXPECT_EQ(metrics_only["metrics"]["steps"], 400);
  context_.limits.max_batch_steps = 100;
  expect_problem(call(Method::kPost, "/api/v1/simulate", "{}"), 422, "/duration");
}

TEST_F(RestApi, Gain) {
  const json gain =
      call_json(Method::kPost, "/api/v1/gain",
                R"({"v": 0.5, "theta": 0.3, "dt": 0.05, "q": [1, 1, 1], "r": [1, 1]})");
  ASSERT_EQ(last_.status, 200) << last_.body;
  EXPECT_EQ(gain["K"].size(), 2U);
  EXPECT_EQ(gain["K"][0].size(), 3U);
  EXPECT_EQ(gain["P"].size(), 3U);
  EXPECT_EQ(gain["eigenvalues"].size(), 3U);
  EXPECT_TRUE(gain["converged"].get<bool>());
  EXPECT_LT(gain["spectral_radius"].get<double>(), 1.0);
  EXPECT_EQ(call_json(Method::kPost, "/api/v1/gain", R"({"v": -1e-5})")["converged"], true);
  expect_problem(call(Method::kPost, "/api/v1/gain", R"({"theta": 0})"), 422, "/v");
  expect_problem(call(Method::kPost, "/api/v1/gain", R"({"v": 1, "theta": 4})"), 422, "/theta");
  expect_problem(call(Method::kPost, "/api/v1/gain", R"({"v": 1, "dt": 0})"), 422, "/dt");
  expect_problem(call(Method::kPost, "/api/v1/gain", R"({"v": 1, "q": [1, 1, -1]})"), 422);
  EXPECT_TRUE(json::parse(call(Method::kPost, "/api/v1/gain", R"({"v": 1, "q": [1, 1, -1]})").body)
                  .value("pointer", "")
                  .starts_with("/q"));
  expect_problem(call(Method::kPost, "/api/v1/gain", R"({"v": 1, "w": 1})"), 422, "/w");
}

TEST_F(RestApi, CurvesPresetsAndEstop) {
  const json curves = call_json(Method::kGet, "/api/v1/curves");
  EXPECT_GE(curves["curves"].size(), 4U);
  const json presets = call_json(Method::kGet, "/api/v1/presets");
  ASSERT_GE(presets["presets"].size(), 5U);
  for (const json& preset : presets["presets"]) {
    // Every preset loads as a session config.
    EXPECT_EQ(call(Method::kPost, "/api/v1/sessions", dump(preset["config"])).status, 201)
        << preset["name"];
  }
  EXPECT_EQ(call_json(Method::kPost, "/api/v1/estop", R"({"engaged": true})")["engaged"], true);
  EXPECT_EQ(call_json(Method::kGet, "/api/v1/estop")["engaged"], true);
  expect_problem(call(Method::kPost, "/api/v1/estop", R"({"engaged": "yes"})"), 422, "/engaged");
}

// Two short figure-8s (ideal and constrained) and two variants.
constexpr const char* kSuite = R"({
  "scenarios": [{"name": "ideal", "config": {"duration": 2}},
                {"name": "constrained", "config": {"duration": 2, "constraints": {"enabled": true}}}],
  "variants": [{"name": "report LQR", "patch": {}},
               {"name": "R x100", "patch": {"lqr": {"r": [100, 1]}}}],
  "seeds": [1]})";

// A row's config as the scorecard runs it. The scenario's motor has per-wheel slopes; the
// variant's general slope 11 replaces them rather than hiding behind them (patch_config's
// motor rule), the realistic plant gets the row's seed, every other field is the scenario's.
TEST_F(RestApi, ScorecardRunConfigIsTheRowsConfigAsRun) {
  const json suite = json::parse(R"({
    "scenarios": [{"name": "lab", "config": {"duration": 2, "plant": {"motor_lag": 0.05},
                   "constraints": {"enabled": true, "motor": {"left": {"slope": 14},
                                                              "right": {"slope": 12}}}}},
                  {"name": "ideal", "config": {"duration": 3}}],
    "variants": [{"name": "report"},
                 {"name": "slope 11", "patch": {"constraints": {"motor": {"slope": 11}}}}],
    "seeds": [4, 9]})");
  const json body = {{"suite", suite}, {"scenario", "lab"}, {"variant", "slope 11"}, {"seed", 9}};
  const json answer = call_json(Method::kPost, "/api/v1/scorecard/run-config", dump(body));
  ASSERT_EQ(last_.status, 200) << last_.body;
  const json& config = answer["config"];
  EXPECT_EQ(config["duration"], 2.0);
  EXPECT_EQ(config["plant"]["seed"], 9);
  EXPECT_EQ(config["plant"]["motor_lag"], 0.05);
  const json& motor = config["constraints"]["motor"];
  EXPECT_EQ(motor["slope"], 11.0);
  EXPECT_FALSE(motor.contains("left") && motor["left"].contains("slope")) << motor.dump();
  // The same config the suite's run is made with, field for field.
  const Suite decoded = decode_suite(suite);
  EXPECT_EQ(config, encode_config(decoded.config(0, 1, 1)));
  // The seed is the suite's first when absent; a plant that draws nothing takes none.
  json first = body;
  first.erase("seed");
  EXPECT_EQ(call_json(Method::kPost, "/api/v1/scorecard/run-config",
                      dump(first))["config"]["plant"]["seed"],
            4);
  json ideal = body;
  ideal["scenario"] = "ideal";
  EXPECT_FALSE(
      call_json(Method::kPost, "/api/v1/scorecard/run-config", dump(ideal))["config"].contains(
          "plant"));
  // Refusals, each naming its field.
  json bad = body;
  bad["scenario"] = "circle";
  expect_problem(call(Method::kPost, "/api/v1/scorecard/run-config", dump(bad)), 422, "/scenario");
  bad = body;
  bad["variant"] = 3;
  expect_problem(call(Method::kPost, "/api/v1/scorecard/run-config", dump(bad)), 422, "/variant");
  bad = body;
  bad["seed"] = 5;
  expect_problem(call(Method::kPost, "/api/v1/scorecard/run-config", dump(bad)), 422, "/seed");
  bad = body;
  bad["suite"]["variants"][1]["patch"]["dt"] = 5;
  expect_problem(call(Method::kPost, "/api/v1/scorecard/run-config", dump(bad)), 422,
                 "/suite/variants/1/patch/dt");
  bad = body;
  bad["extra"] = 1;
  expect_problem(call(Method::kPost, "/api/v1/scorecard/run-config", dump(bad)), 422, "/extra");
  bad = body;
  bad.erase("suite");
  expect_problem(call(Method::kPost, "/api/v1/scorecard/run-config", dump(bad)), 422, "/suite");
}

// POST /api/v1/config/merge: the scorecard's merge of a variant into a config, the config's
// fields kept as written, the result checked as a session's config.
TEST_F(RestApi, ConfigMergeIsTheScorecardsMergeOverTheConfigAsWritten) {
  const auto merge = [this](const json& config, const json& patch) {
    const json answer = call_json(Method::kPost, "/api/v1/config/merge",
                                  dump({{"config", config}, {"patch", patch}}));
    EXPECT_EQ(last_.status, 200) << last_.body;
    return answer["config"];
  };
  const json config = json::parse(R"({
    "duration": 5, "mode": "path",
    "path": {"waypoints": [[0, 0], [1, 0], [1, 1]], "speed": 0.3},
    "lqr": {"q": [1, 1, 1], "r": [1, 1],
            "integral": {"q": [0.5, 0.5], "limit": 0.2, "anti_windup": "clamp"}},
    "trajectory": {"time_scaling": {"mode": "auto", "margin": 0.9}},
    "constraints": {"enabled": true, "motor": {"left": {"slope": 14, "forward": {"deadband": 80}},
                                               "right": {"slope": 12}}}})");
  const json patch = json::parse(R"({
    "lqr": {"q": [4, 4, 2], "integral": null},
    "path": {"waypoints": [[2, 2]]},
    "trajectory": {"time_scaling": {"margin": 0.8}},
    "constraints": {"motor": {"slope": 11}}})");
  const json merged = merge(config, patch);
  // Arrays replace, null removes, objects merge member by member.
  EXPECT_EQ(merged["lqr"], json::parse(R"({"q": [4, 4, 2], "r": [1, 1]})"));
  EXPECT_EQ(merged["path"]["waypoints"], json::parse("[[2, 2]]"));
  EXPECT_EQ(merged["trajectory"]["time_scaling"],
            json::parse(R"({"mode": "auto", "margin": 0.8})"));
  // The motor rule: the patch's slope replaces every wheel's; the left's deadband stays.
  EXPECT_EQ(merged["constraints"]["motor"],
            json::parse(R"({"slope": 11, "left": {"forward": {"deadband": 80}}, "right": {}})"));
  // Only what the config or the patch wrote: no field filled with its default.
  EXPECT_FALSE(merged.contains("dt"));
  EXPECT_EQ(merged["duration"], 5);
  // The config it stands for is the one the scorecard makes of the same config and patch.
  EXPECT_EQ(encode_config(decode_config(merged)),
            encode_config(patch_config(decode_config(config), patch)));
  // A patch that mends a bad field of the config: its value wins, so the merge stands.
  EXPECT_EQ(merge(json::parse(R"({"dt": 5})"), json::parse(R"({"dt": 0.02})")),
            json::parse(R"({"dt": 0.02})"));
}

// A robot's name for its plant stays as written (the server resolves it only to check it).
TEST_F(RestApi, ConfigMergeKeepsARobotsPlantByName) {
  // One identified robot, as the server's resolver knows its robots; none again afterwards.
  struct OneRobot {
    OneRobot() {
      set_plant_resolver([](std::string_view robot) -> std::optional<json> {
        if (robot != "lab-3") return std::nullopt;
        return json{{"motor_lag", {0.21, 0.18}}, {"latency", 0.12}};
      });
    }
    ~OneRobot() { set_plant_resolver(nullptr); }
    OneRobot(const OneRobot&) = delete;
    OneRobot& operator=(const OneRobot&) = delete;
  } resolver;
  const json body =
      json::parse(R"({"config": {"plant": {"robot": "lab-3"}, "control": {"model": "robot"}},
                                    "patch": {"lqr": {"q": [2, 2, 1]}}})");
  const json answer = call_json(Method::kPost, "/api/v1/config/merge", dump(body));
  EXPECT_EQ(last_.status, 200) << last_.body;
  EXPECT_EQ(answer["config"],
            json::parse(R"({"plant": {"robot": "lab-3"}, "control": {"model": "robot"},
                                              "lqr": {"q": [2, 2, 1]}})"));
  // A robot the server knows nothing of is refused where it was named.
  json unknown = body;
  unknown["config"]["plant"]["robot"] = "lab-4";
  expect_problem(call(Method::kPost, "/api/v1/config/merge", dump(unknown)), 422,
                 "/config/plant/robot");
  unknown = body;
  unknown["patch"]["plant"] = {{"robot", "lab-4"}};
  expect_problem(call(Method::kPost, "/api/v1/config/merge", dump(unknown)), 422,
                 "/patch/plant/robot");
}

TEST_F(RestApi, ConfigMergeNamesTheBadFieldInThePartItCameFrom) {
  const auto refused = [this](const std::string& body, int status, const std::string& pointer) {
    expect_problem(call(Method::kPost, "/api/v1/config/merge", body), status, pointer);
  };
  refused(R"({"config": {}, "patch": {"lqr": {"q": [1, -1, 1]}}})", 422, "/patch/lqr/q");
  refused(R"({"config": {}, "patch": {"lqr": {"colour": 1}}})", 422, "/patch/lqr/colour");
  refused(R"({"config": {}, "patch": {"constraints": {"motor": {"slope": "x"}}}})", 422,
          "/patch/constraints/motor/slope");
  refused(R"({"config": {"dt": 5}, "patch": {"lqr": {"q": [2, 2, 1]}}})", 422, "/config/dt");
  refused(R"({"config": {"lqr": {"q": [1, -1, 1]}}, "patch": {"lqr": {"r": [2, 2]}}})", 422,
          "/config/lqr/q");
  refused(R"({"config": {"control": {"model": "robot"}}, "patch": {}})", 422,
          "/config/control/model");
  refused(R"({"config": [], "patch": {}})", 422, "/config");
  refused(R"({"config": {}, "patch": [1]})", 422, "/patch");
  refused(R"({"config": {}, "patch": null})", 422, "/patch");
  refused(R"({"patch": {}})", 422, "/config");
  refused(R"({"config": {}})", 422, "/patch");
  refused(R"({"config": {}, "patch": {}, "robot": "lab-3"})", 422, "/robot");
  refused(R"({"config": {}, "patch": )", 400, "");
  refused("", 400, "");
  std::string deep = R"({"config": {}, "patch": {"lqr": )";
  deep += std::string(100, '[');
  deep += std::string(100, ']');
  deep += "}}";
  refused(deep, 400, "");
}

TEST_F(RestApi, CompareAnswersTheScorecardAndNamesBadFields) {
  const json card = call_json(Method::kPost, "/api/v1/compare", kSuite);
  ASSERT_EQ(last_.status, 200) << last_.body;
  ASSERT_EQ(card["rows"].size(), 4U);
  EXPECT_EQ(card["rows"][1]["scenario"], "ideal");
  EXPECT_EQ(card["rows"][1]["variant"], "R x100");
  EXPECT_EQ(card["rows"][0]["steps"], 40);
  EXPECT_EQ(card["summary"].size(), 2U);
  EXPECT_TRUE(card["best"].contains("rms_error"));
  json bad = json::parse(kSuite);
  bad["variants"][1]["patch"]["lqr"]["r"] = {0, 1};
  expect_problem(call(Method::kPost, "/api/v1/compare", dump(bad)), 422, "/variants/1/patch/lqr/r");
  bad = json::parse(kSuite);
  bad["scenarios"][0]["config"]["plant"] = {{"latency", -1}};
  expect_problem(call(Method::kPost, "/api/v1/compare", dump(bad)), 422,
                 "/scenarios/0/config/plant/latency");
  context_.limits.suite.max_steps = 100;  // the suite asks for 4 x 40
  expect_problem(call(Method::kPost, "/api/v1/compare", kSuite), 413);
  context_.limits.suite = {};
  expect_problem(call(Method::kPost, "/api/v1/compare", "[1]"), 422);
  expect_problem(call(Method::kPost, "/api/v1/compare", "{"), 400);
  const json standard = call_json(Method::kGet, "/api/v1/suites/standard");
  // The route answers the suite the scorecard runs, whole: the scenarios and variants that
  // scorecard_test.cc checks one by one.
  EXPECT_EQ(standard, ddrive::api::standard_suite());
  EXPECT_EQ(standard["scenarios"].size(), 25U);
  EXPECT_GE(standard["variants"].size(), 18U);
}

TEST_F(RestApi, CompareJobsReportProgressAndTheirResult) {
  expect_problem(call(Method::kPost, "/api/v1/compare/jobs", kSuite), 503);  // no job runner
  CompareJobs jobs;
  context_.compare_jobs = &jobs;
  const json started = call_json(Method::kPost, "/api/v1/compare/jobs", kSuite);
  ASSERT_EQ(last_.status, 202) << last_.body;
  EXPECT_EQ(started["total"], 4);
  const std::string id = started["id"];
  ASSERT_NE(last_.header("Location"), nullptr);
  EXPECT_EQ(*last_.header("Location"), "/api/v1/compare/jobs/" + id);
  json job;
  for (int i = 0; i < 1000; ++i) {
    job = call_json(Method::kGet, "/api/v1/compare/jobs/" + id);
    if (job["state"] != "running") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_EQ(job["state"], "done");
  EXPECT_EQ(job["done"], 4);
  EXPECT_EQ(job["result"]["rows"].size(), 4U);
  EXPECT_EQ(call(Method::kDelete, "/api/v1/compare/jobs/" + id).status, 204);
  expect_problem(call(Method::kGet, "/api/v1/compare/jobs/" + id), 404);
  expect_problem(call(Method::kDelete, "/api/v1/compare/jobs/" + id), 404);
  json bad = json::parse(kSuite);
  bad["seeds"] = {"one"};
  expect_problem(call(Method::kPost, "/api/v1/compare/jobs", dump(bad)), 422, "/seeds/0");
}

TEST_F(RestApi, SessionCapIs429) {
  registry_.max_sessions = 1;
  create();
  expect_problem(call(Method::kPost, "/api/v1/sessions", "{}"), 429);
}

TEST_F(RestApi, BindNeedsAKnownRobot) {
  const std::string id = create();
  expect_problem(call(Method::kPost, "/api/v1/sessions/" + id + "/bind", R"({"robot": "r1"})"), 422,
                 "/robot");
  expect_problem(call(Method::kPost, "/api/v1/sessions/" + id + "/bind", R"({"robot": 5})"), 422,
                 "/robot");
  EXPECT_EQ(call(Method::kPost, "/api/v1/sessions/" + id + "/bind", R"({"robot": null})").status,
            200);
}

TEST(SessionSummary, CarriesTheSaturationSharesAndTheRobotLink) {
  SessionSnapshot session;
  session.id = "a";
  session.state = SessionState::kRunning;
  session.plant = "robot";
  session.robot = "bot-1";
  session.step = 40;
  session.saturated_fraction = 0.25;
  session.saturated_recent = 0.5;
  session.link = LinkFigures{true, 12.5, 50.0};
  std::string text;
  append_summary_json(text, session);
  const json summary = json::parse(text);
  EXPECT_EQ(summary["saturated_fraction"], 0.25);
  EXPECT_EQ(summary["saturated_recent"], 0.5);
  EXPECT_EQ(summary["link"],
            json({{"connected", true}, {"command_latency_ms", 12.5}, {"line_rate", 50.0}}));
  EXPECT_TRUE(summary["frame"].is_null());

  // A simulated session has no link; a robot without an acknowledged command no latency.
  session.link.reset();
  text.clear();
  append_summary_json(text, session);
  EXPECT_TRUE(json::parse(text)["link"].is_null());
  session.link = LinkFigures{false, std::nullopt, 0.0};
  text.clear();
  append_summary_json(text, session);
  EXPECT_TRUE(json::parse(text)["link"]["command_latency_ms"].is_null());
}

TEST(StreamCommands, Parse) {
  EXPECT_EQ(parse_stream_command(R"({"type": "start", "rate": 10})").rate.factor, 10);
  EXPECT_TRUE(parse_stream_command(R"({"type": "start", "rate": "max"})").rate.is_max());
  EXPECT_EQ(parse_stream_command(R"({"type": "pause"})").command, Command::kPause);
  EXPECT_EQ(parse_stream_command(R"({"type": "stop"})").command, Command::kStop);
  EXPECT_EQ(parse_stream_command(R"({"type": "reset"})").command, Command::kReset);
  // Each refused as 422 naming the field.
  const auto refused = [](std::string_view message) {
    try {
      parse_stream_command(message);
    } catch (...) {
      const Problem problem = problem_of(std::current_exception());
      return std::to_string(problem.status) + " " + problem.pointer;
    }
    return std::string("accepted");
  };
  EXPECT_EQ(refused(R"({"type": "fly"})"), "422 /type");
  EXPECT_EQ(refused(R"({"type": "pause", "x": 1})"), "422 /x");
  EXPECT_EQ(refused("[]"), "422 /");
}

TEST(ErrorMapping, EveryErrorBecomesAProblem) {
  EXPECT_EQ(error_response(std::make_exception_ptr(ConfigError("/dt", "bad"))).status, 422);
  EXPECT_EQ(error_response(std::make_exception_ptr(std::bad_alloc())).status, 503);
  EXPECT_EQ(error_response(std::make_exception_ptr(std::runtime_error("x"))).status, 500);
  ApiError limited(429, "slow down");
  limited.retry_after = 3;
  const Response response = error_response(std::make_exception_ptr(limited));
  ASSERT_NE(response.header("Retry-After"), nullptr);
  EXPECT_EQ(*response.header("Retry-After"), "3");
  // A pointer made of a client's invalid UTF-8 still gives valid JSON.
  const Response odd = problem(422, "bad", "/\xff\xfe");
  json parsed;
  EXPECT_NO_THROW(parsed = json::parse(odd.body));
}

// Every route of the table is in the OpenAPI description. (The server adds the robots'
// routes to the same table; the integration test checks the spec's other routes answer.)
TEST(OpenApi, SpecNamesEveryRoute) {
  const std::set<std::string> spec = test::openapi_routes(openapi_yaml());
  const RouteTable routes = RouteTable::standard();
  for (const Route& route : routes.routes()) {
    EXPECT_TRUE(spec.contains(std::string(method_name(route.method)) + " " + route.pattern))
        << route.pattern;
  }
  EXPECT_GE(routes.routes().size(), 20U);
}

}  // namespace
}  // namespace ddrive::api
