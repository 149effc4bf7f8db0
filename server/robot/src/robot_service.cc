#include "ddrive/robot/robot_service.h"

#include <spdlog/spdlog.h>

#include <iostream>
#include <map>

#include "ddrive/api/config_json.h"
#include "ddrive/api/frame_codec.h"
#include "ddrive/api/json_input.h"
#include "ddrive/api/problem.h"
#include "ddrive/api/router.h"
#include "ddrive/robot/challenge.h"
#include "ddrive/robot/identification_routes.h"
#include "ddrive/robot/robot_plant.h"
#include "ddrive/robot/robot_routes.h"

namespace ddrive::robot {

namespace {
// Each known robot's latest identification back in use.
void restore_identifications(persistence::Store& store, RobotRegistry& registry) {
  for (const auto& robot : registry.robots()) {
    const auto stored = store.latest_identification(robot->id());
    if (!stored) continue;
    nlohmann::json document = nlohmann::json::parse(stored->document_json, nullptr, false);
    if (!document.is_object()) continue;
    document["id"] = stored->id;
    robot->set_identification(RobotIdentification{stored->id, stored->created_ms, document});
  }
}
}  // namespace

RobotService::RobotService(boost::asio::io_context& io, SessionHooks& sessions,
                           api::RouteTable& routes, api::Context& context,
                           RobotServiceOptions options)
    : io_(io),
      sessions_(sessions),
      routes_(routes),
      context_(context),
      options_(std::move(options)) {}

RobotService::~RobotService() {
  api::set_plant_resolver(nullptr);  // it reads the registry, which goes with this
}

RegistryHooks RobotService::make_hooks() {
  RegistryHooks hooks;
  hooks.robot_seen = [this](const Robot& robot) {
    if (!store_) return;
    persistence::RobotRecord record;
    record.id = robot.id();
    record.transport = robot.transport();
    record.ticks_per_rev = robot.ticks_per_rev();
    if (const auto g = robot.announced_geometry()) {
      record.wheel_radius = g->wheel_radius;
      record.half_track = g->half_track;
    }
    record.first_seen_ms = robot.first_seen_ms();
    record.last_seen_ms = robot.last_seen_ms();
    try {
      store_->upsert_robot(record);
    } catch (const std::exception& e) {
      spdlog::warn("robot {}: not stored: {}", robot.id(), e.what());
    }
  };
  hooks.save_calibration = [this](const std::string& robot_id, const CalibrationResult& result,
                                  std::int64_t created_ms, const std::string& meta) {
    if (!store_) return std::int64_t{0};
    return store_->add_calibration(robot_id, result, created_ms, meta);
  };
  hooks.save_identification = [this](const std::string& robot_id, const std::string& document,
                                     std::int64_t created_ms, const std::string& meta) {
    if (!store_) return std::int64_t{0};
    return store_->add_identification(robot_id, document, created_ms, meta);
  };
  hooks.auth_refused = [](const std::string& peer, const std::string& robot_id, AuthRefusal refusal,
                          bool limited) {
    // The peer and what it claimed; never a key or an answer.
    if (refusal == AuthRefusal::kRateLimited) {
      spdlog::debug("robot bridge: refused {}: rate-limited", peer);
      return;
    }
    spdlog::warn("robot bridge: refused {} claiming '{}': {}", peer, robot_id,
                 refusal_name(refusal));
    if (limited) {
      spdlog::warn("robot bridge: too many wrong answers from the address of {}: refused for now",
                   peer);
    }
  };
  hooks.event = [this](const std::string& message) {
    // The registry's message is complete; the session manager adds the envelope itself.
    try {
      auto fields = nlohmann::json::parse(message);
      const std::string name = fields.value("event", "robot");
      fields.erase("type");
      fields.erase("event");
      sessions_.publish_event(name, fields);
    } catch (...) {  // an event lost
    }
  };
  return hooks;
}

void RobotService::configure_auth() {
  const auto parse = [](const std::string& flag, const std::string& text) {
    if (text == "required") return AuthPolicy::kRequired;
    if (text == "off") return AuthPolicy::kOff;
    throw std::runtime_error(flag + ": expected 'required' or 'off', got '" + text + "'");
  };
  boost::system::error_code ec;
  const auto address = boost::asio::ip::make_address(options_.bind, ec);
  if (ec) throw std::runtime_error("--robot-bind: '" + options_.bind + "' is not an IP address");
  const bool loopback = address.is_loopback();
  AuthPolicy tcp = loopback ? AuthPolicy::kOff : AuthPolicy::kRequired;
  if (!options_.robot_auth.empty()) tcp = parse("--robot-auth", options_.robot_auth);
  if (tcp == AuthPolicy::kOff && !loopback) {
    // Anyone on the network could drive as any robot.
    throw std::runtime_error("--robot-auth off: the robot bridge binds to " + options_.bind +
                             ", beyond this host; off is allowed on loopback only");
  }
  const AuthPolicy serial = parse("--serial-auth", options_.serial_auth);
  if (options_.auth_failures_per_minute < 0.0) {
    throw std::runtime_error("--robot-auth-failures: must be >= 0");
  }
  // OpenSSL loads its providers on the first HMAC and random bytes (7 to 12 ms here): at
  // start, rather than in the first robot's HELLO.
  challenge_answer(Bytes(kKeyBytes), random_hex(kNonceBytes), "warm-up");
  RobotAuth& auth = registry_->auth();
  auth.set_policy("tcp", tcp);
  auth.set_policy("serial", serial);
  auth.set_failure_limit(options_.auth_failures_per_minute);
  if (tcp == AuthPolicy::kOff) {
    warnings_.push_back(
        "robot bridge: authentication is off (loopback): a robot without a key "
        "may connect as any id not enrolled; --robot-auth required needs keys");
  } else {
    notes_.push_back(
        "robot bridge: authentication required: robots answer the challenge with "
        "their key (POST /api/v1/robots/{id}/key)");
  }
  if (!options_.serial.empty()) {
    notes_.push_back(serial == AuthPolicy::kOff
                         ? "serial links: authentication off (a cable is its own credential); "
                           "an enrolled robot still needs its key"
                         : "serial links: authentication required");
  }
}

std::string RobotService::enroll(const std::string& id,
                                 const std::map<std::string, std::string>& stored) {
  if (const auto it = stored.find(id); it != stored.end() && decode_key(it->second)) {
    return it->second;
  }
  const std::string key_hex = random_hex(kKeyBytes);
  store_->set_robot_key({id, key_hex, unix_ms()});
  registry_->set_key(id, *decode_hex(key_hex));
  return key_hex;
}

void RobotService::add_metrics() {
  // The refusals beside the server's own figures: wraps the text source the /metrics route
  // calls, set before the server serves anything.
  auto& context = context_;
  context.metrics_text = [base = context.metrics_text, this] {
    std::string out = base ? base() : std::string();
    const RobotAuth& auth = registry_->auth();
    out +=
        "# HELP ddrive_robot_auth_refused_total Robot connections refused for their "
        "credentials, by reason.\n# TYPE ddrive_robot_auth_refused_total counter\n";
    for (const AuthRefusal refusal : {AuthRefusal::kNoAnswer, AuthRefusal::kNoKey,
                                      AuthRefusal::kWrongAnswer, AuthRefusal::kRateLimited}) {
      out += "ddrive_robot_auth_refused_total{reason=\"";
      out += refusal_name(refusal);
      out += "\"} ";
      out += std::to_string(auth.refused(refusal));
      out += '\n';
    }
    out +=
        "# TYPE ddrive_robot_connections_refused_total counter\n"
        "ddrive_robot_connections_refused_total ";
    out += std::to_string(registry_->refused());
    out += '\n';
    return out;
  };
}

void RobotService::restore() {
  if (!store_) return;
  int robots = 0;
  int calibrations = 0;
  for (const auto& record : store_->robots()) {
    std::optional<RobotGeometry> geometry;
    if (record.wheel_radius && record.half_track) {
      geometry = RobotGeometry{*record.wheel_radius, *record.half_track};
    }
    std::optional<RobotCalibration> calibration;
    if (const auto stored = store_->latest_calibration(record.id)) {
      calibration = RobotCalibration{stored->id, stored->created_ms, stored->result};
      ++calibrations;
    }
    registry_->restore(record.id, record.transport, record.ticks_per_rev, geometry,
                       record.last_seen_ms, calibration);
    ++robots;
  }
  int keys = 0;
  for (const auto& key : store_->robot_keys()) {
    const auto bytes = decode_key(key.key_hex);
    if (!bytes) {
      warnings_.push_back("robot " + key.robot_id + ": its stored key is not valid; enroll it");
      continue;
    }
    registry_->set_key(key.robot_id, *bytes);
    ++keys;
  }
  notes_.push_back("restored " + std::to_string(robots) + " robots, " + std::to_string(keys) +
                   " keys and " + std::to_string(calibrations) + " calibrations");
}

void RobotService::start(persistence::Store& store) {
  store_ = &store;
  registry_ = std::make_unique<RobotRegistry>(io_, make_hooks());
  configure_auth();
  restore();
  restore_identifications(*store_, *registry_);

  add_robot_routes(routes_, *registry_, store_);
  add_identification_routes(routes_, *registry_, store_);
  // "plant": {"robot": ID} in any config (sessions, simulate, the scorecard) is that robot's
  // identified plant block.
  api::set_plant_resolver(
      [registry = registry_.get()](std::string_view id) -> std::optional<nlohmann::json> {
        const auto robot = registry->find(id);
        if (!robot) return std::nullopt;
        const auto identification = robot->identification();
        if (!identification || !identification->document.contains("plant")) return std::nullopt;
        return identification->document["plant"];
      });
  add_metrics();

  sessions_.set_plant_factory(
      [this](std::string_view robot_id, const RunConfig&) -> std::unique_ptr<server::Plant> {
        auto robot = registry_->find(robot_id);
        if (!robot) return nullptr;  // 422 at /robot
        if (!robot->connected()) throw api::ApiError(409, "the robot is not connected", "/robot");
        if (registry_->latched()) throw api::ApiError(409, "the software stop is engaged");
        if (!robot->claim("session")) {
          throw api::ApiError(
              409, "the robot is already driven (" + robot->driver().value_or("") + ")", "/robot");
        }
        return std::make_unique<RobotPlant>(robot, "session");
      });

  // The software stop latches the robots too.
  sessions_.on_estop_changed(
      [registry = registry_.get()](bool engaged) { registry->set_latched(engaged); });

  const boost::asio::ip::tcp::endpoint endpoint(boost::asio::ip::make_address(options_.bind),
                                                options_.port);
  try {
    acceptor_ = std::make_shared<RobotAcceptor>(io_, *registry_, endpoint);
    acceptor_->run();
  } catch (const boost::system::system_error& e) {
    acceptor_.reset();
    bridge_error_ = options_.bind + ":" + std::to_string(options_.port) + ": " + e.code().message();
  }

  for (const std::string& spec : options_.serial) {
    std::string device = spec;
    unsigned baud = options_.baud;
    if (const auto at = spec.rfind('@'); at != std::string::npos) {
      device = spec.substr(0, at);
      baud = static_cast<unsigned>(std::stoul(spec.substr(at + 1)));
    }
    auto connector = std::make_shared<SerialConnector>(io_, *registry_, device, baud);
    connector->run();
    serial_.push_back(std::move(connector));
  }
  if (options_.emulate > 0 && acceptor_) spawn_emulators();
}

void RobotService::announce() {
  if (acceptor_) {
    std::cout << "ddrive-server robot bridge on " << options_.bind << ':' << acceptor_->port()
              << std::endl;
  } else {
    std::cout << "ddrive-server robot bridge off: " << bridge_error_ << std::endl;
    spdlog::error("the robot bridge cannot listen on {}; use --robot-port", bridge_error_);
  }
  for (const auto& note : notes_) spdlog::info("{}", note);
  for (const auto& warning : warnings_) spdlog::warn("{}", warning);
}

void RobotService::spawn_emulators() {
  const std::string exe = EmulatorLauncher::find_executable(options_.emulator);
  if (exe.empty()) {
    warnings_.push_back(
        "--emulate: ddrive-robot not found next to the server; give --emulator PATH");
    return;
  }
  // Enrolled like any robot, as emu-1..emu-N (the ids ddrive-robot gives them).
  std::string keys;
  try {
    std::map<std::string, std::string> stored;
    for (auto& key : store_->robot_keys()) stored.emplace(key.robot_id, std::move(key.key_hex));
    for (int i = 1; i <= options_.emulate; ++i) {
      const std::string id = "emu-" + std::to_string(i);
      keys += id + ' ' + enroll(id, stored) + '\n';
    }
  } catch (const std::exception& e) {
    warnings_.push_back(std::string("--emulate: the robots could not be enrolled: ") + e.what());
    return;
  }
  if (const auto failure = emulators_.launch(exe, port(), options_.emulate, keys)) {
    warnings_.push_back("--emulate: " + *failure);
    return;
  }
  notes_.push_back("started " + std::to_string(options_.emulate) + " emulated robots (emu-1..emu-" +
                   std::to_string(options_.emulate) + "), enrolled with their keys");
}

void RobotService::shutdown() {
  if (!registry_) return;
  registry_->stop_all("the server is stopping");
  if (acceptor_) acceptor_->stop();
  for (auto& connector : serial_) connector->stop();
  emulators_.stop();
}

}  // namespace ddrive::robot
