#include "ddrive/api/config_json.h"

#include <array>
#include <cmath>
#include <initializer_list>
#include <memory>
#include <mutex>
#include <span>
#include <sstream>
#include <string_view>

#include "ddrive/api/json_fields.h"

namespace ddrive::api {
namespace {

using nlohmann::json;

[[noreturn]] void reject(const std::string& pointer, const std::string& message) {
  throw ConfigError(pointer, message);
}

// The names of the config's enums, as the JSON has them.
constexpr std::pair<std::string_view, PoseSource> kPoseSourceNames[] = {
    {"odometry", PoseSource::kOdometry}, {"external", PoseSource::kExternal}};
constexpr std::pair<std::string_view, TimeScalingMode> kTimeScalingNames[] = {
    {"none", TimeScalingMode::kNone},
    {"uniform", TimeScalingMode::kUniform},
    {"auto", TimeScalingMode::kAuto}};
constexpr std::pair<std::string_view, Allocation> kAllocationNames[] = {
    {"clip", Allocation::kClip},
    {"desaturate", Allocation::kDesaturate},
    {"turn_first", Allocation::kTurnFirst}};
constexpr std::pair<std::string_view, AntiWindup> kAntiWindupNames[] = {
    {"conditional", AntiWindup::kConditional},
    {"clamp", AntiWindup::kClamp},
    {"none", AntiWindup::kNone}};
constexpr std::pair<std::string_view, PathFollower> kFollowerNames[] = {
    {"heading", PathFollower::kHeading}, {"crosstrack", PathFollower::kCrosstrack}};
constexpr std::pair<std::string_view, ControlLaw> kControlLawNames[] = {{"lqr", ControlLaw::kLqr},
                                                                        {"mpc", ControlLaw::kMpc}};
constexpr Names<PoseSource> kPoseSources{kPoseSourceNames};
constexpr Names<ControlLaw> kControlLaws{kControlLawNames};
constexpr Names<TimeScalingMode> kTimeScalingModes{kTimeScalingNames};
constexpr Names<Allocation> kAllocations{kAllocationNames};
constexpr Names<AntiWindup> kAntiWindups{kAntiWindupNames};
constexpr Names<PathFollower> kFollowers{kFollowerNames};

template <typename Enum>
std::string name_of(Enum value, Names<Enum> names) {
  for (const auto& [text, candidate] : names) {
    if (candidate == value) return std::string(text);
  }
  return std::string(names.front().first);
}

// A diagonal given as a vector, or the full matrix as rows.
template <int N>
Eigen::Matrix<double, N, N> decode_weight(const json& value, const std::string& pointer) {
  if (!value.is_array() || value.size() != static_cast<std::size_t>(N)) {
    reject(pointer, "must be " + std::to_string(N) + " diagonal entries or " + std::to_string(N) +
                        " rows of " + std::to_string(N));
  }
  Eigen::Matrix<double, N, N> matrix = Eigen::Matrix<double, N, N>::Zero();
  if (!value[0].is_array()) {
    for (int i = 0; i < N; ++i) {
      matrix(i, i) = JsonFields::as_number(value[static_cast<std::size_t>(i)],
                                           pointer + "/" + std::to_string(i));
    }
    return matrix;
  }
  for (int i = 0; i < N; ++i) {
    const json& row = value[static_cast<std::size_t>(i)];
    const std::string row_pointer = pointer + "/" + std::to_string(i);
    if (!row.is_array() || row.size() != static_cast<std::size_t>(N)) {
      reject(row_pointer, "must be a row of " + std::to_string(N) + " numbers");
    }
    for (int j = 0; j < N; ++j) {
      matrix(i, j) = JsonFields::as_number(row[static_cast<std::size_t>(j)],
                                           row_pointer + "/" + std::to_string(j));
    }
  }
  return matrix;
}

void decode_curve(const json& value, const std::string& pointer, CurveSpec& curve) {
  const JsonFields fields(value, pointer, {"curve", "amplitude", "frequency"});
  if (const json* name = fields.find("curve")) {
    if (!name->is_string()) reject(fields.pointer("curve"), "must be a curve name");
    const std::optional<Curve> found = curve_from_name(name->get<std::string>());
    if (!found) {
      std::string names;
      for (const CurveInfo& info : curve_catalog()) {
        names += (names.empty() ? "" : ", ") + std::string(info.name);
      }
      reject(fields.pointer("curve"),
             "unknown curve '" + name->get<std::string>() + "'; one of: " + names);
    }
    curve.curve = *found;
  }
  fields.number("amplitude", curve.amplitude);
  fields.number("frequency", curve.frequency);
}

void decode_direction(const JsonFields& fields, MotorDirection& direction) {
  fields.number("slope", direction.slope);
  fields.number("deadband", direction.deadband);
}

// Layered: "motor" slope/deadband apply to every wheel and direction, a wheel's to both of
// its directions, a direction's to itself.
void decode_motor(const json& value, const std::string& pointer, MotorModel& motor) {
  const JsonFields fields(value, pointer, {"slope", "deadband", "left", "right"});
  for (MotorDirection* direction :
       {&motor.left.forward, &motor.left.reverse, &motor.right.forward, &motor.right.reverse}) {
    decode_direction(fields, *direction);
  }
  for (const char* side : {"left", "right"}) {
    const json* wheel_value = fields.find(side);
    if (!wheel_value) continue;
    WheelMotor& wheel = std::string_view(side) == "left" ? motor.left : motor.right;
    const JsonFields wheel_fields(*wheel_value, fields.pointer(side),
                                  {"slope", "deadband", "forward", "reverse"});
    decode_direction(wheel_fields, wheel.forward);
    decode_direction(wheel_fields, wheel.reverse);
    for (const char* way : {"forward", "reverse"}) {
      const json* direction_value = wheel_fields.find(way);
      if (!direction_value) continue;
      const JsonFields direction_fields(*direction_value, wheel_fields.pointer(way),
                                        {"slope", "deadband"});
      decode_direction(direction_fields,
                       std::string_view(way) == "forward" ? wheel.forward : wheel.reverse);
    }
  }
}

void decode_waypoints(const json& value, const std::string& pointer,
                      std::vector<Waypoint>& waypoints) {
  if (!value.is_array()) reject(pointer, "must be an array of [x, y] pairs");
  if (value.size() > ConfigLimits::kMaxWaypoints) {
    reject(pointer, "must hold at most " + std::to_string(ConfigLimits::kMaxWaypoints) +
                        " waypoints, got " + std::to_string(value.size()));
  }
  waypoints.clear();
  waypoints.reserve(value.size());
  for (std::size_t i = 0; i < value.size(); ++i) {
    const std::string item = pointer + "/" + std::to_string(i);
    const json& pair = value[i];
    if (!pair.is_array() || pair.size() != 2) reject(item, "must be an [x, y] pair");
    waypoints.push_back(Waypoint{JsonFields::as_number(pair[0], item + "/0"),
                                 JsonFields::as_number(pair[1], item + "/1")});
  }
}

template <int N>
json encode_weight(const Eigen::Matrix<double, N, N>& matrix) {
  const bool diagonal = (matrix - Eigen::Matrix<double, N, N>(matrix.diagonal().asDiagonal()))
                            .cwiseAbs()
                            .maxCoeff() == 0.0;
  json out = json::array();
  for (int i = 0; i < N; ++i) {
    if (diagonal) {
      out.push_back(matrix(i, i));
      continue;
    }
    json row = json::array();
    for (int j = 0; j < N; ++j) row.push_back(matrix(i, j));
    out.push_back(row);
  }
  return out;
}

json encode_direction(const MotorDirection& direction) {
  return json{{"slope", direction.slope}, {"deadband", direction.deadband}};
}

bool same(const MotorDirection& a, const MotorDirection& b) {
  return a.slope == b.slope && a.deadband == b.deadband;
}

json encode_motor(const MotorModel& motor) {
  const MotorDirection& first = motor.left.forward;
  if (same(first, motor.left.reverse) && same(first, motor.right.forward) &&
      same(first, motor.right.reverse)) {
    return encode_direction(first);
  }
  auto wheel = [](const WheelMotor& w) {
    return json{{"forward", encode_direction(w.forward)}, {"reverse", encode_direction(w.reverse)}};
  };
  return json{{"left", wheel(motor.left)}, {"right", wheel(motor.right)}};
}

std::mutex& resolver_mutex() {
  static std::mutex mutex;
  return mutex;
}
std::shared_ptr<const PlantResolver>& resolver_slot() {
  static std::shared_ptr<const PlantResolver> resolver;
  return resolver;
}

void decode_plant_fields(const json& value, PlantConfig& plant);

// {"robot": ID, ...}: the robot's identified block, the other fields beside "robot" over it.
void decode_robot_plant(const json& value, PlantConfig& plant) {
  const json& robot = value["robot"];
  if (!robot.is_string()) reject("/plant/robot", "must be a robot id (string)");
  const std::string& id = robot.get_ref<const std::string&>();
  std::shared_ptr<const PlantResolver> resolver;
  {
    std::lock_guard lock(resolver_mutex());
    resolver = resolver_slot();
  }
  std::optional<json> block;
  if (resolver && *resolver) block = (*resolver)(id);
  if (!block || !block->is_object()) {
    reject("/plant/robot", "robot '" + id.substr(0, 64) +
                               "' is unknown or has no identification (POST "
                               "/api/v1/robots/{id}/identification makes one)");
  }
  for (const auto& [key, member] : value.items()) {
    if (key != "robot") (*block)[key] = member;
  }
  decode_plant_fields(*block, plant);
}

void decode_plant(const json& value, PlantConfig& plant) {
  if (value.is_object() && value.contains("robot")) {
    decode_robot_plant(value, plant);
    return;
  }
  decode_plant_fields(value, plant);
}

void decode_plant_fields(const json& value, PlantConfig& plant) {
  const JsonFields fields(
      value, "/plant",
      {"motor_lag", "latency", "encoder_ticks", "motor_gain", "wheel_radius_scale",
       "wheel_speed_noise", "pose_source", "pose_noise", "seed"});
  // One number for both wheels, or [left, right].
  if (const json* lag = fields.find("motor_lag"); lag && lag->is_array()) {
    fields.numbers("motor_lag", plant.motor_lag);
  } else if (lag) {
    fields.number("motor_lag", plant.motor_lag[0]);
    plant.motor_lag[1] = plant.motor_lag[0];
  }
  fields.number("latency", plant.latency);
  fields.integer("encoder_ticks", plant.encoder_ticks, 0.0, ConfigLimits::kMaxEncoderTicks);
  fields.numbers("motor_gain", plant.motor_gain);
  fields.numbers("wheel_radius_scale", plant.wheel_radius_scale);
  fields.number("wheel_speed_noise", plant.wheel_speed_noise);
  fields.choice("pose_source", plant.pose_source, kPoseSources);
  fields.numbers("pose_noise", plant.pose_noise);
  fields.integer("seed", plant.seed, 0.0, static_cast<double>(ConfigLimits::kMaxSeed));
}

json encode_plant(const PlantConfig& plant) {
  const json lag =
      plant.motor_lag[0] == plant.motor_lag[1] ? json(plant.motor_lag[0]) : json(plant.motor_lag);
  return json{
      {"motor_lag", lag},
      {"latency", plant.latency},
      {"encoder_ticks", plant.encoder_ticks},
      {"motor_gain", plant.motor_gain},
      {"wheel_radius_scale", plant.wheel_radius_scale},
      {"wheel_speed_noise", plant.wheel_speed_noise},
      {"pose_source", name_of(plant.pose_source, kPoseSources)},
      {"pose_noise", plant.pose_noise},
      {"seed", plant.seed},
  };
}

void decode_time_scaling(const json& value, TimeScalingConfig& scaling) {
  const JsonFields fields(value, "/trajectory/time_scaling", {"mode", "margin", "max_accel"});
  fields.choice("mode", scaling.mode, kTimeScalingModes);
  fields.number("margin", scaling.margin);
  fields.number("max_accel", scaling.max_accel);
}

void decode_align(const json& value, AlignConfig& align) {
  const JsonFields fields(value, "/trajectory/align",
                          {"tolerance", "gain", "max_omega", "timeout"});
  fields.number("tolerance", align.tolerance);
  fields.number("gain", align.gain);
  fields.number("max_omega", align.max_omega);
  fields.number("timeout", align.timeout);
}

void decode_integral(const json& value, IntegralConfig& integral) {
  const JsonFields fields(value, "/lqr/integral", {"q", "limit", "anti_windup"});
  fields.numbers("q", integral.q);
  fields.number("limit", integral.limit);
  fields.choice("anti_windup", integral.anti_windup, kAntiWindups);
}

// The robot "model": "robot" takes its belief from, as ConfigContext orders them.
std::string model_robot(const json& document, const ConfigContext& context) {
  if (context.bound_robot) return *context.bound_robot;
  if (std::optional<std::string> robot = plant_robot_of(document)) return *robot;
  if (context.plant_robot) return *context.plant_robot;
  reject("/control/model",
         "\"robot\" is a robot's identified model: bind the session to a robot, or name one in "
         "\"plant\": {\"robot\": ID}");
}

void decode_control(const json& value, const json& document, const ConfigContext& context,
                    ControlConfig& control) {
  const JsonFields fields(value, "/control", {"law", "horizon", "max_iterations", "model"});
  fields.choice("law", control.law, kControlLaws);
  fields.integer("horizon", control.horizon, 1.0, ConfigLimits::kMaxHorizon);
  fields.integer("max_iterations", control.max_iterations, 1.0, ConfigLimits::kMaxMpcIterations);
  const json* model = fields.find("model");
  if (!model || model->is_null()) return;
  if (model->is_string()) {
    if (*model != "robot") {
      reject("/control/model", "must be {\"motor_lag\", \"latency\"}, \"robot\" or null");
    }
    const std::string id = model_robot(document, context);
    const std::optional<ControlModel> identified = identified_control_model(id);
    if (!identified) {
      reject("/control/model", "robot '" + id.substr(0, 64) +
                                   "' is unknown or has no identification (POST "
                                   "/api/v1/robots/{id}/identification makes one)");
    }
    control.model = *identified;
    return;
  }
  const JsonFields model_fields(*model, "/control/model", {"motor_lag", "latency"});
  ControlModel& belief = control.model.emplace();
  model_fields.number("motor_lag", belief.motor_lag);
  model_fields.number("latency", belief.latency);
}

json encode_control(const ControlConfig& control) {
  json out{{"law", name_of(control.law, kControlLaws)},
           {"horizon", control.horizon},
           {"max_iterations", control.max_iterations}};
  if (control.model) {
    out["model"] = {{"motor_lag", control.model->motor_lag}, {"latency", control.model->latency}};
  }
  return out;
}

json encode_curve(const CurveSpec& curve) {
  return json{{"curve", std::string(curve_name(curve.curve))},
              {"amplitude", curve.amplitude},
              {"frequency", curve.frequency}};
}

}  // namespace

void set_plant_resolver(PlantResolver resolver) {
  auto next = resolver ? std::make_shared<const PlantResolver>(std::move(resolver)) : nullptr;
  std::lock_guard lock(resolver_mutex());
  resolver_slot() = std::move(next);
}

std::optional<std::string> plant_robot_of(const json& document) {
  if (!document.is_object()) return std::nullopt;
  const auto plant = document.find("plant");
  if (plant == document.end() || !plant->is_object()) return std::nullopt;
  const auto robot = plant->find("robot");
  if (robot == plant->end() || !robot->is_string()) return std::nullopt;
  return robot->get<std::string>();
}

std::optional<ControlModel> identified_control_model(std::string_view id) {
  std::shared_ptr<const PlantResolver> resolver;
  {
    std::lock_guard lock(resolver_mutex());
    resolver = resolver_slot();
  }
  if (!resolver || !*resolver) return std::nullopt;
  const std::optional<json> block = (*resolver)(id);
  if (!block || !block->is_object()) return std::nullopt;
  // The plant block as encode_plant() writes it: the lag one number or [left, right].
  PlantConfig plant;
  decode_plant_fields(*block, plant);
  return ControlModel{0.5 * (plant.motor_lag[0] + plant.motor_lag[1]), plant.latency};
}

namespace {

// The config's sections, each decoded onto the defaults in `config`: a section leaves
// untouched what it does not name.

void decode_mode(const json& mode, RunConfig& config) {
  if (mode == "trajectory") {
    config.mode = Mode::kTrajectory;
  } else if (mode == "path") {
    config.mode = Mode::kPath;
  } else {
    reject("/mode", "must be \"trajectory\" or \"path\"");
  }
}

void decode_robot(const json& robot, RunConfig& config) {
  const JsonFields fields(robot, "/robot", {"wheel_radius", "half_track"});
  fields.number("wheel_radius", config.robot.wheel_radius);
  fields.number("half_track", config.robot.half_track);
}

void decode_initial_pose(const json& pose, RunConfig& config) {
  const JsonFields fields(pose, "/initial_pose", {"x", "y", "theta"});
  fields.number("x", config.initial_pose.x);
  fields.number("y", config.initial_pose.y);
  fields.number("theta", config.initial_pose.theta);
}

void decode_lqr(const json& lqr, RunConfig& config) {
  const JsonFields fields(lqr, "/lqr", {"q", "r", "integral"});
  if (const json* q = fields.find("q")) config.q = decode_weight<3>(*q, "/lqr/q");
  if (const json* r = fields.find("r")) config.r = decode_weight<2>(*r, "/lqr/r");
  if (const json* integral = fields.find("integral"); integral && !integral->is_null()) {
    decode_integral(*integral, config.integral.emplace());
  }
}

void decode_trajectory(const json& trajectory, RunConfig& config) {
  const JsonFields fields(trajectory, "/trajectory",
                          {"x", "y", "point_speed", "time_scaling", "align"});
  if (const json* x = fields.find("x")) decode_curve(*x, "/trajectory/x", config.trajectory.x);
  if (const json* y = fields.find("y")) decode_curve(*y, "/trajectory/y", config.trajectory.y);
  fields.number("point_speed", config.trajectory.point_speed);
  if (const json* scaling = fields.find("time_scaling")) {
    decode_time_scaling(*scaling, config.trajectory.time_scaling);
  }
  if (const json* align = fields.find("align"); align && !align->is_null()) {
    decode_align(*align, config.trajectory.align.emplace());
  }
}

void decode_path(const json& path, RunConfig& config) {
  const JsonFields fields(path, "/path", {"waypoints", "speed", "follower", "margin", "max_accel"});
  if (const json* waypoints = fields.find("waypoints")) {
    decode_waypoints(*waypoints, "/path/waypoints", config.path.waypoints);
  }
  fields.number("speed", config.path.speed);
  fields.choice("follower", config.path.follower, kFollowers);
  fields.number("margin", config.path.margin);
  fields.number("max_accel", config.path.max_accel);
}

void decode_constraints(const json& constraints, RunConfig& config) {
  const JsonFields fields(constraints, "/constraints", {"enabled", "motor", "allocation"});
  fields.boolean("enabled", config.constraints.enabled);
  fields.choice("allocation", config.constraints.allocation, kAllocations);
  if (const json* motor = fields.find("motor")) {
    decode_motor(*motor, "/constraints/motor", config.constraints.motor);
  }
}

}  // namespace

RunConfig decode_config(const json& document, const ConfigContext& context) {
  RunConfig config;
  const JsonFields root(document, "",
                        {"mode", "dt", "duration", "robot", "initial_pose", "lqr", "trajectory",
                         "path", "tolerance", "constraints", "plant", "control", "twin"});
  if (const json* mode = root.find("mode")) decode_mode(*mode, config);
  root.number("dt", config.dt);
  root.number("duration", config.duration);
  root.number("tolerance", config.tolerance);
  if (const json* robot = root.find("robot")) decode_robot(*robot, config);
  if (const json* pose = root.find("initial_pose")) decode_initial_pose(*pose, config);
  if (const json* lqr = root.find("lqr")) decode_lqr(*lqr, config);
  if (const json* trajectory = root.find("trajectory")) decode_trajectory(*trajectory, config);
  if (const json* path = root.find("path")) decode_path(*path, config);
  if (const json* constraints = root.find("constraints")) {
    decode_constraints(*constraints, config);
  }
  if (const json* plant = root.find("plant"); plant && !plant->is_null()) {
    decode_plant(*plant, config.plant.emplace());
  }
  if (const json* control = root.find("control")) {
    decode_control(*control, document, context, config.control);
  }
  if (const json* twin = root.find("twin"); twin && !twin->is_null()) {
    const JsonFields fields(*twin, "/twin", {"window"});
    fields.number("window", config.twin.emplace().window);
  }
  validate(config);
  return config;
}

// A motor field set at one level of a patch replaces that field at the deeper levels of the
// base, so that {"motor": {"slope": 14}} changes every wheel even when the base has per-wheel
// values (which would otherwise keep winning over the general one).
void clear_overridden_motor_fields(json& base_motor, const json& patch_motor) {
  if (!base_motor.is_object() || !patch_motor.is_object()) return;
  for (const char* key : {"slope", "deadband"}) {
    for (const char* side : {"left", "right"}) {
      if (!base_motor.contains(side) || !base_motor[side].is_object()) continue;
      json& wheel = base_motor[side];
      const bool general = patch_motor.contains(key);
      const bool per_wheel = patch_motor.contains(side) && patch_motor[side].is_object() &&
                             patch_motor[side].contains(key);
      if (general) wheel.erase(key);
      for (const char* way : {"forward", "reverse"}) {
        if ((general || per_wheel) && wheel.contains(way) && wheel[way].is_object()) {
          wheel[way].erase(key);
        }
      }
    }
  }
}

json merge_config_patch(json document, const json& patch) {
  const auto constraints = patch.find("constraints");
  const auto base_constraints = document.find("constraints");
  if (constraints != patch.end() && constraints->is_object() && constraints->contains("motor") &&
      base_constraints != document.end() && base_constraints->is_object()) {
    // find(), not operator[]: a document without a motor block stays without one.
    if (const auto motor = base_constraints->find("motor"); motor != base_constraints->end()) {
      clear_overridden_motor_fields(*motor, constraints->at("motor"));
    }
  }
  if (const auto plant = patch.find("plant"); plant != patch.end() && plant->is_object() &&
                                              plant->contains("robot") && document.is_object()) {
    document.erase("plant");
  }
  document.merge_patch(patch);
  return document;
}

RunConfig patch_config(const RunConfig& base, const json& patch, const ConfigContext& context) {
  if (!patch.is_object()) reject("", "a config patch must be an object");
  return decode_config(merge_config_patch(encode_config(base), patch), context);
}

json encode_config(const RunConfig& config) {
  json waypoints = json::array();
  for (const Waypoint& waypoint : config.path.waypoints) {
    waypoints.push_back(json::array({waypoint.x, waypoint.y}));
  }
  json document{
      {"mode", config.mode == Mode::kPath ? "path" : "trajectory"},
      {"dt", config.dt},
      {"duration", config.duration},
      {"robot",
       {{"wheel_radius", config.robot.wheel_radius}, {"half_track", config.robot.half_track}}},
      {"initial_pose",
       {{"x", config.initial_pose.x},
        {"y", config.initial_pose.y},
        {"theta", config.initial_pose.theta}}},
      {"lqr", {{"q", encode_weight<3>(config.q)}, {"r", encode_weight<2>(config.r)}}},
      {"trajectory",
       {{"x", encode_curve(config.trajectory.x)},
        {"y", encode_curve(config.trajectory.y)},
        {"point_speed", config.trajectory.point_speed},
        {"time_scaling",
         {{"mode", name_of(config.trajectory.time_scaling.mode, kTimeScalingModes)},
          {"margin", config.trajectory.time_scaling.margin},
          {"max_accel", config.trajectory.time_scaling.max_accel}}}}},
      {"path",
       {{"waypoints", waypoints},
        {"speed", config.path.speed},
        {"follower", name_of(config.path.follower, kFollowers)},
        {"margin", config.path.margin},
        {"max_accel", config.path.max_accel}}},
      {"tolerance", config.tolerance},
      {"constraints",
       {{"enabled", config.constraints.enabled},
        {"motor", encode_motor(config.constraints.motor)},
        {"allocation", name_of(config.constraints.allocation, kAllocations)}}},
  };
  if (config.integral) {
    document["lqr"]["integral"] = {
        {"q", config.integral->q},
        {"limit", config.integral->limit},
        {"anti_windup", name_of(config.integral->anti_windup, kAntiWindups)}};
  }
  if (const std::optional<AlignConfig>& align = config.trajectory.align) {
    document["trajectory"]["align"] = {{"tolerance", align->tolerance},
                                       {"gain", align->gain},
                                       {"max_omega", align->max_omega},
                                       {"timeout", align->timeout}};
  }
  if (config.plant) document["plant"] = encode_plant(*config.plant);
  document["control"] = encode_control(config.control);
  if (config.twin) document["twin"] = {{"window", config.twin->window}};
  return document;
}

}  // namespace ddrive::api
