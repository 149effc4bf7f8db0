#include "ddrive/api/config_json.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <vector>

namespace ddrive::api {
namespace {

using nlohmann::json;

// The contract's example config (issue: the config and frame contract).
const char* kExample = R"({ "mode": "trajectory", "dt": 0.05, "duration": 20,
  "robot": {"wheel_radius": 0.0325, "half_track": 0.063},
  "initial_pose": {"x": 0, "y": 0, "theta": 0},
  "lqr": {"q": [1, 1, 1], "r": [1, 1]},
  "trajectory": {"x": {"curve": "sin", "amplitude": 1, "frequency": 1},
                 "y": {"curve": "sin", "amplitude": 0.5, "frequency": 2},
                 "point_speed": 0.3},
  "path": {"waypoints": [[0, 0], [1, 0.5]], "speed": 0.3},
  "tolerance": 0.05,
  "constraints": {"enabled": false, "motor": {"slope": 13, "deadband": 100}} })";

std::string rejected_pointer(const json& document) {
  try {
    decode_config(document);
  } catch (const ConfigError& error) {
    return error.pointer();
  }
  return "(accepted)";
}

json with(const std::string& pointer, json value) {
  json document = json::parse(kExample);
  document[json::json_pointer(pointer)] = std::move(value);
  return document;
}

TEST(ConfigJson, DecodesTheContractExample) {
  const RunConfig config = decode_config(json::parse(kExample));
  EXPECT_EQ(config.mode, Mode::kTrajectory);
  EXPECT_DOUBLE_EQ(config.dt, 0.05);
  EXPECT_EQ(config.trajectory.y.curve, Curve::kSin);
  EXPECT_DOUBLE_EQ(config.trajectory.y.frequency, 2.0);
  EXPECT_EQ(config.path.waypoints.size(), 2u);
  EXPECT_DOUBLE_EQ(config.path.waypoints[1].y, 0.5);
  EXPECT_DOUBLE_EQ(config.constraints.motor.right.reverse.slope, 13.0);
  EXPECT_EQ(config.q, StateMatrix::Identity());
}

TEST(ConfigJson, EmptyObjectTakesTheDefaults) {
  const RunConfig config = decode_config(json::object());
  EXPECT_DOUBLE_EQ(config.duration, 20.0);
  EXPECT_DOUBLE_EQ(config.tolerance, 0.05);
}

TEST(ConfigJson, RoundTripsThroughEncode) {
  json document = json::parse(kExample);
  document["lqr"]["q"] = json::parse("[[2, 0.1, 0], [0.1, 2, 0], [0, 0, 1]]");
  document["constraints"]["motor"] = json::parse(
      R"({"left": {"forward": {"slope": 12, "deadband": 95}}, "right": {"deadband": 110}})");
  const RunConfig config = decode_config(document);
  const RunConfig again = decode_config(encode_config(config));
  EXPECT_EQ(again.q, config.q);
  EXPECT_DOUBLE_EQ(again.constraints.motor.left.forward.slope, 12.0);
  EXPECT_DOUBLE_EQ(again.constraints.motor.left.reverse.slope, 13.0);  // from the defaults
  EXPECT_DOUBLE_EQ(again.constraints.motor.right.reverse.deadband, 110.0);
  EXPECT_EQ(encode_config(again), encode_config(config));
}

TEST(ConfigJson, MotorLayersFromGeneralToSpecific) {
  const RunConfig config = decode_config(json::parse(
      R"({"constraints": {"motor": {"slope": 14, "left": {"deadband": 90,
          "reverse": {"slope": 15}}}}})"));
  const MotorModel& m = config.constraints.motor;
  EXPECT_DOUBLE_EQ(m.right.forward.slope, 14.0);
  EXPECT_DOUBLE_EQ(m.left.forward.deadband, 90.0);
  EXPECT_DOUBLE_EQ(m.left.reverse.slope, 15.0);
  EXPECT_DOUBLE_EQ(m.left.reverse.deadband, 90.0);
  EXPECT_DOUBLE_EQ(m.right.reverse.deadband, 100.0);
}

TEST(ConfigJson, NamesUnknownFields) {
  EXPECT_EQ(rejected_pointer(json::parse(R"({"speed": 1})")), "/speed");
  EXPECT_EQ(rejected_pointer(with("/robot/mass", 1.0)), "/robot/mass");
  EXPECT_EQ(rejected_pointer(with("/constraints/motor/left/sideways", 1)),
            "/constraints/motor/left/sideways");
}

TEST(ConfigJson, NamesWrongTypes) {
  EXPECT_EQ(rejected_pointer(with("/dt", "0.05")), "/dt");
  EXPECT_EQ(rejected_pointer(with("/dt", true)), "/dt");
  EXPECT_EQ(rejected_pointer(with("/robot", 3)), "/robot");
  EXPECT_EQ(rejected_pointer(with("/constraints/enabled", 1)), "/constraints/enabled");
  EXPECT_EQ(rejected_pointer(with("/path/waypoints/1", json::parse("[1]"))), "/path/waypoints/1");
  EXPECT_EQ(rejected_pointer(with("/path/waypoints/0/1", nullptr)), "/path/waypoints/0/1");
  EXPECT_EQ(rejected_pointer(with("/trajectory/x/curve", "tan")), "/trajectory/x/curve");
  EXPECT_EQ(rejected_pointer(with("/mode", "orbit")), "/mode");
  EXPECT_EQ(rejected_pointer(json::array()), "");
}

TEST(ConfigJson, NamesNonFiniteNumbers) {
  EXPECT_EQ(rejected_pointer(with("/duration", std::numeric_limits<double>::infinity())),
            "/duration");
  EXPECT_EQ(rejected_pointer(with("/initial_pose/x", std::nan(""))), "/initial_pose/x");
  // 1e309 overflows a double: nlohmann-json's parser refuses it before the decoder sees it
  // (the REST layer turns that into a 422 naming the field).
  EXPECT_THROW([[maybe_unused]] const json parsed = json::parse(R"({"tolerance": 1e309})"),
               json::out_of_range);
}

TEST(ConfigJson, NamesOutOfRangeValues) {
  EXPECT_EQ(rejected_pointer(with("/dt", 0.0001)), "/dt");
  EXPECT_EQ(rejected_pointer(with("/dt", 1.5)), "/dt");
  EXPECT_EQ(rejected_pointer(with("/duration", 86401)), "/duration");
  EXPECT_EQ(rejected_pointer(with("/initial_pose/theta", 4)), "/initial_pose/theta");
  EXPECT_EQ(rejected_pointer(with("/tolerance", -0.05)), "/tolerance");
  EXPECT_EQ(rejected_pointer(with("/lqr/q", json::parse("[1, 0, 1]"))), "/lqr/q");
  EXPECT_EQ(rejected_pointer(with("/lqr/q", json::parse("[1, 1]"))), "/lqr/q");
  EXPECT_EQ(rejected_pointer(with("/lqr/r", json::parse("[[1, 2], [2, 1]]"))), "/lqr/r");
  EXPECT_EQ(rejected_pointer(with("/lqr/r", json::parse("[[1, 0], [0.5, 1]]"))), "/lqr/r");
  json many = json::array();
  for (int i = 0; i < 10001; ++i) many.push_back({i, 0});
  EXPECT_EQ(rejected_pointer(with("/path/waypoints", many)), "/path/waypoints");
}

TEST(ConfigJson, ErrorMessagesSayWhatIsWrong) {
  try {
    decode_config(with("/initial_pose/theta", 4));
    FAIL();
  } catch (const ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find("[-3.14159, 3.14159]"), std::string::npos)
        << error.what();
  }
}

TEST(ConfigJson, PatchAppliesOnlyValidChanges) {
  const RunConfig base = decode_config(json::parse(kExample));
  const RunConfig patched = patch_config(base, json::parse(R"({"lqr": {"r": [100, 1]}})"));
  EXPECT_DOUBLE_EQ(patched.r(0, 0), 100.0);
  EXPECT_DOUBLE_EQ(patched.q(0, 0), 1.0);
  EXPECT_THROW(patch_config(base, json::parse(R"({"lqr": {"r": [0, 1]}})")), ConfigError);
  EXPECT_THROW(patch_config(base, json::parse(R"([1])")), ConfigError);
}

TEST(ConfigJson, PatchOfAGeneralMotorFieldReachesEveryWheel) {
  RunConfig base;
  base.constraints.motor.left.forward.slope = 12.0;
  const RunConfig patched =
      patch_config(base, json::parse(R"({"constraints": {"motor": {"slope": 14}}})"));
  EXPECT_DOUBLE_EQ(patched.constraints.motor.left.forward.slope, 14.0);
  EXPECT_DOUBLE_EQ(patched.constraints.motor.right.reverse.slope, 14.0);
}

// merge_config_patch on documents without motor or plant blocks is RFC 7396's merge: the
// cases of its appendix A, and neither argument changed (both are taken by value or const).
TEST(ConfigJson, MergeConfigPatchIsRfc7396OnOtherFields) {
  const std::vector<std::array<const char*, 3>> cases = {
      {R"({"a": "b"})", R"({"a": "c"})", R"({"a": "c"})"},
      {R"({"a": "b"})", R"({"b": "c"})", R"({"a": "b", "b": "c"})"},
      {R"({"a": "b"})", R"({"a": null})", R"({})"},
      {R"({"a": "b", "b": "c"})", R"({"a": null})", R"({"b": "c"})"},
      {R"({"a": ["b"]})", R"({"a": "c"})", R"({"a": "c"})"},
      {R"({"a": "c"})", R"({"a": ["b"]})", R"({"a": ["b"]})"},
      {R"({"a": {"b": "c"}})", R"({"a": {"b": "d", "c": null}})", R"({"a": {"b": "d"}})"},
      {R"({"a": [{"b": "c"}]})", R"({"a": [1]})", R"({"a": [1]})"},
      {R"(["a", "b"])", R"(["c", "d"])", R"(["c", "d"])"},
      {R"({"a": "b"})", R"(["c"])", R"(["c"])"},
      {R"({"a": "foo"})", "null", "null"},
      {R"({"a": "foo"})", R"("bar")", R"("bar")"},
      {R"({"e": null})", R"({"a": 1})", R"({"e": null, "a": 1})"},
      {R"([1, 2])", R"({"a": "b", "c": null})", R"({"a": "b"})"},
      {R"({})", R"({"a": {"bb": {"ccc": null}}})", R"({"a": {"bb": {}}})"},
  };
  for (const auto& [target, patch, want] : cases) {
    EXPECT_EQ(merge_config_patch(json::parse(target), json::parse(patch)), json::parse(want))
        << target << " + " << patch;
  }
}

// The motor-field rule: a slope or deadband the patch sets at one level of the motor block
// replaces it at the deeper levels the patch covers, and leaves the rest as written.
TEST(ConfigJson, MergeConfigPatchReplacesThePerWheelMotorFieldsItCovers) {
  const json document = json::parse(R"({"constraints": {"enabled": true, "motor": {
      "left": {"slope": 14, "deadband": 90, "forward": {"slope": 15, "deadband": 80}},
      "right": {"slope": 12, "reverse": {"deadband": 85}}}}})");
  // General: every wheel's slope goes (its own and its ways'), the deadbands stay.
  EXPECT_EQ(
      merge_config_patch(document, json::parse(R"({"constraints": {"motor": {"slope": 11}}})")),
      json::parse(R"({"constraints": {"enabled": true, "motor": {"slope": 11,
                "left": {"deadband": 90, "forward": {"deadband": 80}},
                "right": {"reverse": {"deadband": 85}}}}})"));
  // One wheel's deadband: that wheel's ways lose theirs, the other wheel is untouched.
  EXPECT_EQ(merge_config_patch(
                document, json::parse(R"({"constraints": {"motor": {"left": {"deadband": 70}}}})")),
            json::parse(R"({"constraints": {"enabled": true, "motor": {
          "left": {"slope": 14, "deadband": 70, "forward": {"slope": 15}},
          "right": {"slope": 12, "reverse": {"deadband": 85}}}}})"));
  // A document without a motor block gets only the patch's.
  EXPECT_EQ(merge_config_patch(json::parse(R"({"duration": 3})"),
                               json::parse(R"({"constraints": {"motor": {"slope": 11}}})")),
            json::parse(R"({"duration": 3, "constraints": {"motor": {"slope": 11}}})"));
  // A robot's name is kept as written; a patch naming a robot replaces the plant block.
  const json on_robot = json::parse(R"({"plant": {"robot": "lab-3", "seed": 4}})");
  EXPECT_EQ(merge_config_patch(on_robot, json::parse(R"({"lqr": {"q": [2, 2, 1]}})")),
            json::parse(R"({"plant": {"robot": "lab-3", "seed": 4}, "lqr": {"q": [2, 2, 1]}})"));
  EXPECT_EQ(merge_config_patch(on_robot, json::parse(R"({"plant": {"robot": "lab-4"}})")),
            json::parse(R"({"plant": {"robot": "lab-4"}})"));
}

TEST(ConfigJson, APlantObjectMakesTheRealisticPlantAndRoundTrips) {
  json document = json::parse(kExample);
  EXPECT_FALSE(decode_config(document).plant.has_value());  // absent: the report's plant
  document["plant"] = json::parse(R"({"motor_lag": 0.06, "latency": 0.05, "encoder_ticks": 1440,
      "motor_gain": [1.0, 0.95], "pose_source": "external", "pose_noise": [0.01, 0.02],
      "seed": 42})");
  const RunConfig config = decode_config(document);
  ASSERT_TRUE(config.plant.has_value());
  EXPECT_DOUBLE_EQ(config.plant->motor_lag[0], 0.06);
  EXPECT_DOUBLE_EQ(config.plant->motor_lag[1], 0.06);
  EXPECT_EQ(config.plant->encoder_ticks, 1440);
  EXPECT_DOUBLE_EQ(config.plant->motor_gain[1], 0.95);
  EXPECT_DOUBLE_EQ(config.plant->wheel_radius_scale[0], 1.0);  // a default
  EXPECT_EQ(config.plant->pose_source, PoseSource::kExternal);
  EXPECT_EQ(config.plant->seed, 42u);
  const json encoded = encode_config(config);
  EXPECT_EQ(encode_config(decode_config(encoded)), encoded);
  EXPECT_EQ(encoded["plant"]["pose_source"], "external");
  // A merge patch with null removes it again.
  EXPECT_FALSE(patch_config(config, json::parse(R"({"plant": null})")).plant.has_value());
  EXPECT_TRUE(patch_config(RunConfig{}, json::parse(R"({"plant": {"latency": 0.1}})")).plant);
}

TEST(ConfigJson, MotorLagIsOneNumberOrOnePerWheel) {
  json document = json::parse(kExample);
  document["plant"] = json::parse(R"({"motor_lag": [0.21, 0.18]})");
  const RunConfig config = decode_config(document);
  EXPECT_DOUBLE_EQ(config.plant->motor_lag[0], 0.21);
  EXPECT_DOUBLE_EQ(config.plant->motor_lag[1], 0.18);
  // Two lags are written as the pair, one lag for both as the number.
  EXPECT_EQ(encode_config(config)["plant"]["motor_lag"], json::parse("[0.21, 0.18]"));
  EXPECT_EQ(encode_config(decode_config(encode_config(config))), encode_config(config));
  document["plant"] = json::parse(R"({"motor_lag": [0.1, 0.1]})");
  EXPECT_EQ(encode_config(decode_config(document))["plant"]["motor_lag"], 0.1);
  // A bad lag is named where it is: the number, or the pair's element.
  EXPECT_EQ(rejected_pointer(with("/plant", json::parse(R"({"motor_lag": -1})"))),
            "/plant/motor_lag");
  EXPECT_EQ(rejected_pointer(with("/plant", json::parse(R"({"motor_lag": [0.1, 2]})"))),
            "/plant/motor_lag/1");
  EXPECT_EQ(rejected_pointer(with("/plant", json::parse(R"({"motor_lag": [0.1]})"))),
            "/plant/motor_lag");
  EXPECT_EQ(rejected_pointer(with("/plant", json::parse(R"({"motor_lag": "fast"})"))),
            "/plant/motor_lag");
}

TEST(ConfigJson, AlignIsAbsentByDefaultAndRoundTrips) {
  json document = json::parse(kExample);
  EXPECT_FALSE(decode_config(document).trajectory.align.has_value());  // the report
  document["trajectory"]["align"] = json::parse(R"({"tolerance": 0.1})");
  const RunConfig config = decode_config(document);
  ASSERT_TRUE(config.trajectory.align.has_value());
  EXPECT_DOUBLE_EQ(config.trajectory.align->tolerance, 0.1);
  EXPECT_DOUBLE_EQ(config.trajectory.align->gain, 4.0);  // the defaults for the rest
  EXPECT_DOUBLE_EQ(config.trajectory.align->max_omega, 2.0);
  EXPECT_DOUBLE_EQ(config.trajectory.align->timeout, 5.0);
  const json encoded = encode_config(config);
  EXPECT_EQ(encode_config(decode_config(encoded)), encoded);
  EXPECT_FALSE(
      patch_config(config, json::parse(R"({"trajectory": {"align": null}})")).trajectory.align);
}

TEST(ConfigJson, NamesTheBadAlignField) {
  EXPECT_EQ(rejected_pointer(with("/trajectory/align", 1)), "/trajectory/align");
  EXPECT_EQ(rejected_pointer(with("/trajectory/align/rate", 1)), "/trajectory/align/rate");
  EXPECT_EQ(rejected_pointer(with("/trajectory/align/tolerance", 0)),
            "/trajectory/align/tolerance");
  EXPECT_EQ(rejected_pointer(with("/trajectory/align/tolerance", 4)),
            "/trajectory/align/tolerance");  // beyond pi
  EXPECT_EQ(rejected_pointer(with("/trajectory/align/max_omega", "fast")),
            "/trajectory/align/max_omega");
  EXPECT_EQ(rejected_pointer(with("/trajectory/align/timeout", -1)), "/trajectory/align/timeout");
  // The gain is bounded by 1 / dt = 20 /s: beyond it one step would overshoot the heading.
  EXPECT_EQ(rejected_pointer(with("/trajectory/align/gain", 20)), "(accepted)");
  EXPECT_EQ(rejected_pointer(with("/trajectory/align/gain", 21)), "/trajectory/align/gain");
}

TEST(ConfigJson, ControlDefaultsToTheReportsLawAndRoundTrips) {
  const RunConfig defaults = decode_config(json::parse(kExample));
  EXPECT_EQ(defaults.control.law, ControlLaw::kLqr);
  EXPECT_EQ(defaults.control.horizon, 20);
  EXPECT_EQ(defaults.control.max_iterations, 30);
  EXPECT_FALSE(defaults.control.model.has_value());  // absent: the kinematic model
  EXPECT_EQ(encode_config(defaults)["control"],
            json::parse(R"({"law": "lqr", "horizon": 20, "max_iterations": 30})"));

  json document = json::parse(kExample);
  document["control"] = json::parse(
      R"({"law": "lqr", "horizon": 7, "max_iterations": 4,
          "model": {"motor_lag": 0.25, "latency": 0.15}})");
  const RunConfig config = decode_config(document);
  EXPECT_EQ(config.control.horizon, 7);
  EXPECT_EQ(config.control.max_iterations, 4);
  ASSERT_TRUE(config.control.model.has_value());
  EXPECT_DOUBLE_EQ(config.control.model->motor_lag, 0.25);
  EXPECT_DOUBLE_EQ(config.control.model->latency, 0.15);
  EXPECT_EQ(encode_config(config)["control"], document["control"]);
  EXPECT_EQ(decode_config(encode_config(config)).control.model->latency, 0.15);

  // A model field left out is zero; null removes the model; a patch changes one field.
  const RunConfig lag_only =
      patch_config(RunConfig{}, json::parse(R"({"control": {"model": {"motor_lag": 0.1}}})"));
  ASSERT_TRUE(lag_only.control.model.has_value());
  EXPECT_EQ(lag_only.control.model->latency, 0.0);
  const RunConfig later =
      patch_config(lag_only, json::parse(R"({"control": {"model": {"latency": 0.2}}})"));
  EXPECT_EQ(later.control.model->motor_lag, 0.1);
  EXPECT_EQ(later.control.model->latency, 0.2);
  EXPECT_FALSE(patch_config(later, json::parse(R"({"control": {"model": null}})"))
                   .control.model.has_value());
}

TEST(ConfigJson, NamesTheBadControlField) {
  EXPECT_EQ(rejected_pointer(with("/control", 3)), "/control");
  EXPECT_EQ(rejected_pointer(with("/control/gain", 1)), "/control/gain");
  EXPECT_EQ(rejected_pointer(with("/control/law", "pid")), "/control/law");
  EXPECT_EQ(rejected_pointer(with("/control/horizon", 0)), "/control/horizon");
  EXPECT_EQ(rejected_pointer(with("/control/horizon", 101)), "/control/horizon");
  EXPECT_EQ(rejected_pointer(with("/control/horizon", 2.5)), "/control/horizon");
  EXPECT_EQ(rejected_pointer(with("/control/horizon", "20")), "/control/horizon");
  EXPECT_EQ(rejected_pointer(with("/control/max_iterations", 0)), "/control/max_iterations");
  EXPECT_EQ(rejected_pointer(with("/control/max_iterations", -5)), "/control/max_iterations");
  EXPECT_EQ(rejected_pointer(with("/control/model", "robot")), "/control/model");
  EXPECT_EQ(rejected_pointer(with("/control/model/lag", 0.1)), "/control/model/lag");
  EXPECT_EQ(rejected_pointer(with("/control/model/motor_lag", -0.25)), "/control/model/motor_lag");
  EXPECT_EQ(rejected_pointer(with("/control/model/latency", 1.5)), "/control/model/latency");
  EXPECT_EQ(rejected_pointer(with("/control/model/latency", "0.1")), "/control/model/latency");
  try {
    decode_config(with("/control/model/latency", 1.5));
    FAIL() << "accepted a latency beyond 1 s";
  } catch (const ConfigError& error) {
    EXPECT_STREQ(error.what(), "/control/model/latency: must be in [0, 1] [s], got 1.5");
  }
}

TEST(ConfigJson, NamesTheBadPlantField) {
  EXPECT_EQ(rejected_pointer(with("/plant", 3)), "/plant");
  EXPECT_EQ(rejected_pointer(with("/plant/lag", 0.1)), "/plant/lag");
  EXPECT_EQ(rejected_pointer(with("/plant/motor_lag", -1)), "/plant/motor_lag");
  EXPECT_EQ(rejected_pointer(with("/plant/latency", 2)), "/plant/latency");
  EXPECT_EQ(rejected_pointer(with("/plant/encoder_ticks", 12.5)), "/plant/encoder_ticks");
  EXPECT_EQ(rejected_pointer(with("/plant/encoder_ticks", -3)), "/plant/encoder_ticks");
  EXPECT_EQ(rejected_pointer(with("/plant/motor_gain", json::array({1.0}))), "/plant/motor_gain");
  EXPECT_EQ(rejected_pointer(with("/plant/motor_gain", json::array({1.0, "x"}))),
            "/plant/motor_gain/1");
  EXPECT_EQ(rejected_pointer(with("/plant/wheel_radius_scale", json::array({0.0, 1.0}))),
            "/plant/wheel_radius_scale/0");
  EXPECT_EQ(rejected_pointer(with("/plant/wheel_speed_noise", -0.1)), "/plant/wheel_speed_noise");
  EXPECT_EQ(rejected_pointer(with("/plant/pose_source", "gps")), "/plant/pose_source");
  EXPECT_EQ(rejected_pointer(with("/plant/pose_noise", json::array({0.0, 4.0}))),
            "/plant/pose_noise/1");
  EXPECT_EQ(rejected_pointer(with("/plant/seed", -1)), "/plant/seed");
  try {
    decode_config(with("/plant/motor_lag", -1));
  } catch (const ConfigError& error) {
    EXPECT_STREQ(error.what(), "/plant/motor_lag: must be in [0, 1] [s], got -1");
  }
}

}  // namespace
}  // namespace ddrive::api

namespace ddrive::api {
namespace {

// "plant": {"robot": ID} through a resolver that knows one robot, as the server's knows its
// identified ones; reset afterwards so that the other tests see none.
class PlantRobotTest : public ::testing::Test {
 protected:
  void SetUp() override {
    set_plant_resolver([](std::string_view robot) -> std::optional<nlohmann::json> {
      if (robot != "lab-3") return std::nullopt;
      return nlohmann::json{{"motor_lag", {0.21, 0.18}}, {"latency", 0.12}};
    });
  }
  void TearDown() override { set_plant_resolver(nullptr); }
};

TEST_F(PlantRobotTest, ARobotNameResolvesToItsIdentifiedPlantAndFieldsBesideItWin) {
  const RunConfig config = decode_config(nlohmann::json::parse(
      R"({"plant": {"robot": "lab-3", "wheel_speed_noise": 0.03, "latency": 0.1}})"));
  ASSERT_TRUE(config.plant.has_value());
  EXPECT_EQ(config.plant->motor_lag[0], 0.21);
  EXPECT_EQ(config.plant->motor_lag[1], 0.18);
  EXPECT_EQ(config.plant->latency, 0.1);  // given beside "robot"
  EXPECT_EQ(config.plant->wheel_speed_noise, 0.03);
  // Echoed with the numbers, not the name.
  const nlohmann::json echoed = encode_config(config)["plant"];
  EXPECT_FALSE(echoed.contains("robot"));
  EXPECT_EQ(echoed["motor_lag"], nlohmann::json({0.21, 0.18}));
}

TEST_F(PlantRobotTest, AnUnknownRobotOrANameThatIsNoStringIsRefusedAtPlantRobot) {
  EXPECT_EQ(rejected_pointer(nlohmann::json::parse(R"({"plant": {"robot": "lab-4"}})")),
            "/plant/robot");
  EXPECT_EQ(rejected_pointer(nlohmann::json::parse(R"({"plant": {"robot": 3}})")), "/plant/robot");
  // A field beside it is checked as in any plant block.
  EXPECT_EQ(rejected_pointer(nlohmann::json::parse(R"({"plant": {"robot": "lab-3", "x": 1}})")),
            "/plant/x");
  set_plant_resolver(nullptr);  // no robots at all (ddrive-sim)
  EXPECT_EQ(rejected_pointer(nlohmann::json::parse(R"({"plant": {"robot": "lab-3"}})")),
            "/plant/robot");
}

// "control": {"model": "robot"}: the identified lag (the mean of the wheels', (0.21 + 0.18) / 2
// = 0.195 s) and dead time (0.12 s) of the bound robot, else of the plant's robot.
TEST_F(PlantRobotTest, ModelRobotIsTheIdentifiedLagAndDeadTimeOfTheBoundOrThePlantRobot) {
  const auto expect_lab3 = [](const RunConfig& config) {
    ASSERT_TRUE(config.control.model.has_value());
    EXPECT_DOUBLE_EQ(config.control.model->motor_lag, 0.5 * (0.21 + 0.18));
    EXPECT_EQ(config.control.model->latency, 0.12);
  };
  const nlohmann::json on_plant =
      nlohmann::json::parse(R"({"plant": {"robot": "lab-3"}, "control": {"model": "robot"}})");
  expect_lab3(decode_config(on_plant));
  // Echoed with the numbers, which decode to the same.
  const nlohmann::json echoed = encode_config(decode_config(on_plant));
  EXPECT_TRUE(echoed["control"]["model"].is_object());
  expect_lab3(decode_config(echoed));
  // A bound session: its robot, with no plant robot and over another one.
  const nlohmann::json bare = nlohmann::json::parse(R"({"control": {"model": "robot"}})");
  expect_lab3(decode_config(bare, {"lab-3", std::nullopt}));
  EXPECT_EQ(rejected_pointer(bare), "/control/model");  // unbound, no robot named
  try {
    decode_config(on_plant, {"lab-4", std::nullopt});  // the bound robot wins: not identified
    ADD_FAILURE() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.pointer(), "/control/model");
  }
  // A suite's base: the scenario's plant robot, which the patched document no longer names.
  const RunConfig base = decode_config(nlohmann::json::parse(R"({"plant": {"robot": "lab-3"}})"));
  const nlohmann::json patch = nlohmann::json::parse(R"({"control": {"model": "robot"}})");
  expect_lab3(patch_config(base, patch, {std::nullopt, "lab-3"}));
  EXPECT_THROW(patch_config(base, patch), ConfigError);
  // Not a model.
  for (const char* text : {R"({"control": {"model": "lab-3"}})", R"({"control": {"model": 1}})",
                           R"({"control": {"model": ["robot"]}})"}) {
    EXPECT_EQ(rejected_pointer(nlohmann::json::parse(text)), "/control/model") << text;
  }
  // No robots at all (ddrive-sim): refused at the model, not the plant, when only the model
  // names a robot.
  set_plant_resolver(nullptr);
  try {
    decode_config(bare, {"lab-3", std::nullopt});
    ADD_FAILURE() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.pointer(), "/control/model");
  }
}

TEST_F(PlantRobotTest, APatchNamingARobotReplacesThePlantBlock) {
  const RunConfig base = decode_config(
      nlohmann::json::parse(R"({"plant": {"motor_lag": 0.05, "wheel_speed_noise": 0.2}})"));
  const RunConfig patched =
      patch_config(base, nlohmann::json::parse(R"({"plant": {"robot": "lab-3"}})"));
  ASSERT_TRUE(patched.plant.has_value());
  EXPECT_EQ(patched.plant->motor_lag[1], 0.18);
  EXPECT_EQ(patched.plant->wheel_speed_noise, 0.0);  // the base's noise went with its block
  // A patch without "robot" still merges.
  const RunConfig merged =
      patch_config(patched, nlohmann::json::parse(R"({"plant": {"seed": 9}})"));
  EXPECT_EQ(merged.plant->motor_lag[1], 0.18);
  EXPECT_EQ(merged.plant->seed, 9u);
}

}  // namespace
}  // namespace ddrive::api

namespace ddrive::api {
namespace {

TEST(ConfigJson, TwinIsAbsentByDefaultAndRoundTrips) {
  json document = json::parse(kExample);
  EXPECT_FALSE(decode_config(document).twin.has_value());
  document["twin"] = json::object();
  const RunConfig defaults = decode_config(document);
  ASSERT_TRUE(defaults.twin.has_value());
  EXPECT_EQ(defaults.twin->window, 2.0);  // [s], the default window
  document["twin"] = json{{"window", 0.5}};
  const RunConfig config = decode_config(document);
  EXPECT_EQ(config.twin->window, 0.5);
  const json encoded = encode_config(config);
  EXPECT_EQ(encoded["twin"], json({{"window", 0.5}}));
  EXPECT_EQ(encode_config(decode_config(encoded)), encoded);
  EXPECT_FALSE(encode_config(decode_config(json::parse(kExample))).contains("twin"));
  EXPECT_FALSE(patch_config(config, json::parse(R"({"twin": null})")).twin);
  EXPECT_EQ(patch_config(config, json::parse(R"({"twin": {"window": 4}})")).twin->window, 4.0);
}

TEST(ConfigJson, NamesTheBadTwinField) {
  EXPECT_EQ(rejected_pointer(with("/twin", 2)), "/twin");
  EXPECT_EQ(rejected_pointer(with("/twin/span", 2)), "/twin/span");
  EXPECT_EQ(rejected_pointer(with("/twin/window", 0)), "/twin/window");
  EXPECT_EQ(rejected_pointer(with("/twin/window", -1)), "/twin/window");
  EXPECT_EQ(rejected_pointer(with("/twin/window", "2")), "/twin/window");
  EXPECT_EQ(rejected_pointer(with("/twin/window", 600)), "(accepted)");  // the limit itself
  EXPECT_EQ(rejected_pointer(with("/twin/window", 600.5)), "/twin/window");
}

}  // namespace
}  // namespace ddrive::api
