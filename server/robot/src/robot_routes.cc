#include "ddrive/robot/robot_routes.h"

#include <charconv>
#include <map>
#include <mutex>

#include "ddrive/api/calibration_json.h"
#include "ddrive/api/config_json.h"
#include "ddrive/api/frame_codec.h"
#include "ddrive/api/http.h"
#include "ddrive/api/json_input.h"
#include "ddrive/api/problem.h"
#include "ddrive/api/robot_protocol.h"
#include "ddrive/api/run_mcap.h"
#include "ddrive/robot/calibration_job.h"
#include "ddrive/robot/challenge.h"
#include "ddrive/robot/identification_job.h"
#include "route_helpers.h"

namespace ddrive::robot {
namespace {

using namespace routes;  // the routes' shared words and helpers

json calibration_json(const std::string& robot_id, const RobotCalibration& c) {
  json out = api::calibration_to_json(c.result);
  out["robot"] = robot_id;
  out["id"] = c.id;
  out["created"] = c.created_ms;
  out["age_s"] = static_cast<double>(unix_ms() - c.created_ms) / 1000.0;
  return out;
}

// The config as a list shows it: the mode's own reference only, and a path's waypoints as
// their count (a path may hold 10,000 of them).
json config_summary(json config) {
  if (!config.is_object()) return nullptr;
  const bool path = config.contains("mode") && config["mode"] == "path";
  config.erase(path ? "trajectory" : "path");
  if (auto it = config.find("path"); it != config.end() && it->is_object()) {
    const auto waypoints = it->find("waypoints");
    const std::size_t count =
        waypoints != it->end() && waypoints->is_array() ? waypoints->size() : 0;
    it->erase("waypoints");
    (*it)["waypoint_count"] = count;
  }
  return config;
}

// A run as the list shows it (`config` replaced by its `summary`), or whole.
json run_json(const persistence::RunRecord& r, bool with_config) {
  json metrics = json::parse(r.metrics_json, nullptr, false);
  // The metrics hold why the run ended; the record says it as a session's summary does.
  json stop_reason = nullptr;
  json fault = nullptr;
  if (metrics.is_object()) {
    if (const auto it = metrics.find("stop_reason"); it != metrics.end() && *it != "none") {
      stop_reason = *it;
    }
    if (const auto it = metrics.find("fault"); it != metrics.end()) fault = *it;
  }
  json config = json::parse(r.config_json, nullptr, false);
  const json mode = config.is_object() && config.contains("mode") ? config["mode"] : json(nullptr);
  json out = {{"id", r.id},
              {"session", r.session_id},
              {"robot", r.robot_id ? json(*r.robot_id) : json(nullptr)},
              {"mode", mode},
              {"plant", r.plant.empty() ? json(nullptr) : json(r.plant)},
              {"state", r.state},
              {"stop_reason", std::move(stop_reason)},
              {"fault", std::move(fault)},
              {"started", r.started_ms},
              {"ended", r.ended_ms ? json(*r.ended_ms) : json(nullptr)},
              {"frames", r.frame_count},
              {"bytes", r.bytes},
              {"incomplete", r.incomplete.has_value()},
              {"incomplete_reason", r.incomplete ? json(*r.incomplete) : json(nullptr)},
              {"metrics", std::move(metrics)}};
  if (with_config) {
    out["config"] = std::move(config);
  } else {
    out["summary"] = config_summary(std::move(config));
  }
  return out;
}

// How a run record ended, for its MCAP file's last log message; views into `r`. A run the
// server's stop cut short ("server_stopped") ends "stopped" without a reason of the law's.
api::RunEnd run_end(const persistence::RunRecord& r) {
  api::RunEnd end;
  end.state = r.state;
  const json record = run_json(r, false);
  if (record["stop_reason"].is_string()) {
    const std::string reason = record["stop_reason"].get<std::string>();
    end.stop_reason = reason == "duration"  ? StopReason::kDuration
                      : reason == "reached" ? StopReason::kReached
                      : reason == "fault"   ? StopReason::kFault
                                            : StopReason::kNone;
  }
  if (record["fault"].is_string()) end.fault = record["fault"].get<std::string>();
  return end;
}

// GET /api/v1/runs?mode=&plant=&robot=&limit=: each given filter must match.
persistence::RunFilter run_filter(const Request& request) {
  persistence::RunFilter filter;
  filter.mode = api::query_param(request.query, "mode");
  if (filter.mode && *filter.mode != "trajectory" && *filter.mode != "path") {
    throw ApiError(422, "query parameter 'mode' must be trajectory or path");
  }
  filter.plant = api::query_param(request.query, "plant");
  filter.robot = api::query_param(request.query, "robot");
  if (const auto limit = api::query_param(request.query, "limit")) {
    int value = 0;
    const auto [ptr, ec] = std::from_chars(limit->data(), limit->data() + limit->size(), value);
    if (ec != std::errc() || ptr != limit->data() + limit->size() || value < 1 || value > 1000) {
      throw ApiError(422, "query parameter 'limit' must be an integer in [1, 1000]");
    }
    filter.limit = value;
  }
  return filter;
}

// A robot id in a path that may name a robot not known yet (enrollment comes first).
std::string robot_id_param(std::string_view text) {
  if (!api::valid_robot_id(text)) {
    throw ApiError(422,
                   "a robot id is 1 to 32 characters of A-Z, a-z, 0-9, '_', '.' and '-', got '" +
                       std::string(text.substr(0, 64)) + "'");
  }
  return std::string(text);
}

}  // namespace

namespace {
// Which session each robot is bound to: one pass over the sessions for the whole fleet.
std::map<std::string, std::string, std::less<>> bound_sessions(api::SessionRegistry& sessions) {
  std::map<std::string, std::string, std::less<>> out;
  for (const auto& session : sessions.list()) {
    if (session.robot) out.emplace(*session.robot, session.id);
  }
  return out;
}

json robot_json(const Robot& robot, const std::map<std::string, std::string, std::less<>>& bound,
                const RobotAuth& auth) {
  json out = robot.status_json();
  out["has_key"] = auth.has_key(robot.id());
  if (!out["driver"].is_null() && out["driver"] != CalibrationJob::kDriver &&
      out["driver"] != IdentificationJob::kDriver) {
    if (const auto it = bound.find(robot.id()); it != bound.end()) out["session"] = it->second;
  }
  return out;
}
}  // namespace

json robot_json(const Robot& robot, api::SessionRegistry& sessions, const RobotAuth& auth) {
  return robot_json(robot, bound_sessions(sessions), auth);
}

namespace {

// What the robot routes act on: the registry, the store (null without persistence) and the
// lock that makes key changes one at a time, so that the store and the bridge always hold the
// same key.
struct Robots {
  Robots(RobotRegistry& r, persistence::Store* s) : registry(r), store(s) {}
  RobotRegistry& registry;
  persistence::Store* store;
  std::mutex keys_mutex;
};

Response no_content() {
  Response response;
  response.status = 204;
  response.content_type.clear();
  return response;
}

// ------------------------------------------------------------------ robots

Response handle_robots_list(Robots& robots, const Request& /*request*/, Context& context) {
  RobotRegistry& registry = robots.registry;
  json list = json::array();
  const auto bound = bound_sessions(context.registry);
  for (const auto& robot : registry.robots()) {
    list.push_back(robot_json(*robot, bound, registry.auth()));
  }
  const RobotAuth& auth = registry.auth();
  return json_response({{"robots", std::move(list)},
                        {"estop", context.registry.estop_engaged()},
                        {"refused", registry.refused()},
                        {"auth",
                         {{"tcp", policy_name(auth.policy("tcp"))},
                          {"serial", policy_name(auth.policy("serial"))},
                          {"refused", auth.refused_total()}}}});
}

Response handle_robot_get(Robots& robots, const Request& request, Context& context) {
  return json_response(robot_json(*require_robot(robots.registry, request.params[0]),
                                  context.registry, robots.registry.auth()));
}

Response handle_robot_delete(Robots& robots, const Request& request, Context& /*context*/) {
  const std::string id(request.params[0]);
  require_robot(robots.registry, id);
  if (!robots.registry.forget(id)) {
    throw ApiError(409, "the robot is connected or driven: only a disconnected robot can go");
  }
  if (robots.store) robots.store->delete_robot(id);
  return no_content();
}

// ------------------------------------------------------------------ calibration

Response handle_calibrate(Robots& robots, const Request& request, Context& context) {
  const std::string id(request.params[0]);
  require_robot(robots.registry, id);
  if (context.registry.estop_engaged()) throw ApiError(409, "the software stop is engaged");
  const CalibrationOptions options = api::decode_calibration_options(body_or_null(request));
  return routes::job_accepted(robots.registry.start_calibration(id, options)->status_json(), id,
                              "calibration");
}

Response handle_calibration_get(Robots& robots, const Request& request, Context& /*context*/) {
  const auto robot = require_robot(robots.registry, request.params[0]);
  const auto calibration = robot->calibration();
  if (!calibration) throw ApiError(404, "the robot has no calibration yet");
  return json_response(calibration_json(robot->id(), *calibration));
}

Response handle_calibration_put(Robots& robots, const Request& request, Context& /*context*/) {
  const auto robot = require_robot(robots.registry, request.params[0]);
  const CalibrationResult result = api::calibration_from_json(api::parse_json(request.body));
  if (robot->driver() && *robot->driver() == CalibrationJob::kDriver) {
    throw ApiError(409, "a calibration is running");
  }
  RobotCalibration calibration{0, unix_ms(), result};
  // Acknowledged only once committed.
  calibration.id =
      require_store(robots.store)
          .add_calibration(robot->id(), result, calibration.created_ms, R"({"source":"manual"})");
  robot->set_calibration(calibration);
  return json_response(calibration_json(robot->id(), calibration));
}

Response handle_calibrations(Robots& robots, const Request& request, Context& /*context*/) {
  const auto robot = require_robot(robots.registry, request.params[0]);
  json list = json::array();
  for (const auto& c : require_store(robots.store).calibrations(robot->id())) {
    json item = calibration_json(robot->id(), RobotCalibration{c.id, c.created_ms, c.result});
    item["meta"] = json::parse(c.meta_json, nullptr, false);
    list.push_back(std::move(item));
  }
  return json_response({{"calibrations", std::move(list)}});
}

// ------------------------------------------------------------------ enrollment

// The key is in this response and nowhere else ever again: not in GET, not in the logs. It is
// committed before the response, so an acknowledged key survives a restart.
Response handle_key_create(Robots& robots, const Request& request, Context& /*context*/) {
  const std::string id = robot_id_param(request.params[0]);
  persistence::Store& s = require_store(robots.store);
  std::lock_guard lock(robots.keys_mutex);
  const bool replaced = robots.registry.auth().has_key(id);
  const std::string key_hex = random_hex(kKeyBytes);
  const std::int64_t now = unix_ms();
  s.set_robot_key({id, key_hex, now});
  robots.registry.set_key(id, *decode_hex(key_hex));
  Response response =
      json_response({{"robot", id}, {"key", key_hex}, {"created", now}, {"replaced", replaced}},
                    replaced ? 200 : 201);
  response.headers.emplace_back("Cache-Control", "no-store");
  return response;
}

Response handle_key_delete(Robots& robots, const Request& request, Context& /*context*/) {
  const std::string id = robot_id_param(request.params[0]);
  persistence::Store& s = require_store(robots.store);
  std::lock_guard lock(robots.keys_mutex);
  if (!robots.registry.auth().has_key(id)) throw ApiError(404, "robot '" + id + "' has no key");
  // Off the disk first: a revocation acknowledged is one that a restart keeps.
  s.delete_robot_key(id);
  robots.registry.revoke_key(id);
  Response response;
  response.status = 204;
  return response;
}

// ------------------------------------------------------------------ saved configurations

Response handle_configs_list(Robots& robots, const Request& /*request*/, Context& /*context*/) {
  json list = json::array();
  for (const auto& c : require_store(robots.store).configs()) {
    list.push_back({{"name", c.name},
                    {"updated", c.updated_ms},
                    {"config", json::parse(c.config_json, nullptr, false)}});
  }
  return json_response({{"configs", std::move(list)}});
}

Response handle_config_get(Robots& robots, const Request& request, Context& /*context*/) {
  const auto c = require_store(robots.store).config(std::string(request.params[0]));
  if (!c) throw ApiError(404, "no saved config '" + std::string(request.params[0]) + "'");
  return json_response({{"name", c->name},
                        {"updated", c->updated_ms},
                        {"config", json::parse(c->config_json, nullptr, false)}});
}

Response handle_config_put(Robots& robots, const Request& request, Context& /*context*/) {
  const std::string name(request.params[0]);
  if (name.size() > 128) throw ApiError(422, "a config name has at most 128 characters");
  const RunConfig config = api::decode_config(api::parse_json(request.body));
  persistence::Store& s = require_store(robots.store);
  const bool existed = s.config(name).has_value();
  const std::int64_t now = unix_ms();
  s.save_config(name, api::dump(api::encode_config(config)), now);
  return json_response({{"name", name}, {"updated", now}, {"config", api::encode_config(config)}},
                       existed ? 200 : 201);
}

Response handle_config_delete(Robots& robots, const Request& request, Context& /*context*/) {
  if (!require_store(robots.store).delete_config(std::string(request.params[0]))) {
    throw ApiError(404, "no saved config '" + std::string(request.params[0]) + "'");
  }
  return no_content();
}

// ------------------------------------------------------------------ run records

Response handle_runs_list(Robots& robots, const Request& request, Context& /*context*/) {
  const persistence::RunFilter filter = run_filter(request);
  json list = json::array();
  for (const auto& r : require_store(robots.store).runs(filter)) {
    list.push_back(run_json(r, false));
  }
  return json_response({{"runs", std::move(list)}});
}

Response handle_run_get(Robots& robots, const Request& request, Context& /*context*/) {
  const auto r = require_store(robots.store).run(run_id_param(request.params[0]));
  if (!r) throw ApiError(404, "no run '" + std::string(request.params[0]) + "'");
  return json_response(run_json(*r, true));
}

// The run as an MCAP file, streamed: a piece of frames at a time is read from the record and
// written to the file while the body is sent, so a day-long run's file is never one string.
Response handle_run_mcap(Robots& robots, const Request& request, Context& /*context*/) {
  persistence::Store* store = robots.store;
  persistence::Store& s = require_store(store);
  const std::int64_t id = run_id_param(request.params[0]);
  const auto r = s.run(id);
  if (!r) throw ApiError(404, "no run '" + std::string(request.params[0]) + "'");
  const RunConfig config = api::decode_config(api::parse_json(r->config_json));
  api::mcap::KeyValues metadata{{"run", std::to_string(r->id)},
                                {"session", r->session_id},
                                {"plant", r->plant},
                                {"state", r->state},
                                {"started_ms", std::to_string(r->started_ms)}};
  if (r->robot_id) metadata.emplace_back("robot", *r->robot_id);
  // What the pieces share: the file, and the record the end's views point into.
  struct Export {
    Export(const persistence::RunRecord& run, const RunConfig& run_config,
           const api::mcap::KeyValues& run_metadata)
        : record(run), file(run_config, run.config_json, run_metadata) {}
    persistence::RunRecord record;
    api::RunMcap file;
    std::int64_t next = 0;  // the step the next piece starts at
  };
  auto out = std::make_shared<Export>(*r, config, metadata);
  Response response;
  response.body = out->file.take_bytes();
  response.body_source = [store, out](std::string& body) {
    constexpr std::int64_t kPiece = 4096;  // [frames]
    std::int64_t count = 0;
    const std::int64_t run = out->record.id;
    store->visit_frames(run, out->next, out->next + kPiece - 1,
                        [&](std::int64_t step, std::string_view text) {
                          const std::optional<Frame> frame = api::decode_frame_json(text);
                          if (!frame) {
                            throw std::runtime_error("run " + std::to_string(run) + ": frame " +
                                                     std::to_string(step) + " is not a frame");
                          }
                          out->file.add(*frame);
                          out->next = step + 1;
                          ++count;
                          return true;
                        });
    // Steps are contiguous from 0: a piece shorter than asked for is the last one.
    const bool more = count == kPiece;
    if (!more) out->file.finish(run_end(out->record));
    body += out->file.take_bytes();
    return more;
  };
  response.content_type = "application/octet-stream";
  response.headers.emplace_back("Content-Disposition",
                                "attachment; filename=\"run-" + std::to_string(id) + ".mcap\"");
  return response;
}

// Streamed a piece at a time (a day-long run is hundreds of MB of JSON).
Response handle_run_frames(Robots& robots, const Request& request, Context& /*context*/) {
  persistence::Store* store = robots.store;
  persistence::Store& s = require_store(store);
  const std::int64_t id = run_id_param(request.params[0]);
  if (!s.run(id)) throw ApiError(404, "no run '" + std::string(request.params[0]) + "'");
  Response response;
  response.body = "{\"frames\":[";
  response.body_source = [store, id, next = std::int64_t{0},
                          any = false](std::string& out) mutable {
    constexpr int kPiece = 500;  // frames: about 220 kB
    int count = 0;
    bool more = false;
    store->visit_frames(id, next, INT64_MAX, [&](std::int64_t step, std::string_view text) {
      if (count == kPiece) {
        more = true;
        return false;
      }
      if (any) out += ',';
      any = true;
      out += text;
      next = step + 1;
      ++count;
      return true;
    });
    if (!more) out += "]}";
    return more;
  };
  return response;
}

}  // namespace

void add_robot_routes(api::RouteTable& table, RobotRegistry& registry, persistence::Store* store) {
  using Handler = Response (*)(Robots&, const Request&, Context&);
  auto robots = std::make_shared<Robots>(registry, store);
  // `blocking`: CPU-bound, run off the I/O threads.
  const auto add = [&table, robots](Method method, std::string pattern, std::string name,
                                    Handler handler, bool blocking = false) {
    table.add(api::Route{method, std::move(pattern), std::move(name),
                         [robots, handler](const Request& request, Context& context) {
                           return handler(*robots, request, context);
                         },
                         true, api::StreamKind::kNone, blocking});
  };
  add(Method::kGet, "/api/v1/robots", "robots_list", handle_robots_list);
  add(Method::kGet, "/api/v1/robots/{id}", "robot_get", handle_robot_get);
  add(Method::kDelete, "/api/v1/robots/{id}", "robot_delete", handle_robot_delete);
  add(Method::kPost, "/api/v1/robots/{id}/calibration", "robot_calibrate", handle_calibrate);
  add(Method::kGet, "/api/v1/robots/{id}/calibration", "robot_calibration_get",
      handle_calibration_get);
  add(Method::kPut, "/api/v1/robots/{id}/calibration", "robot_calibration_put",
      handle_calibration_put);
  routes::add_job_routes(
      table, registry, "calibration", "calibration",
      "no calibration has run on this robot since the start",
      [](RobotRegistry& r, std::string_view id) { return r.calibration_job(id); });
  add(Method::kGet, "/api/v1/robots/{id}/calibrations", "robot_calibrations", handle_calibrations);
  add(Method::kPost, "/api/v1/robots/{id}/key", "robot_key_create", handle_key_create);
  add(Method::kDelete, "/api/v1/robots/{id}/key", "robot_key_delete", handle_key_delete);
  add(Method::kGet, "/api/v1/configs", "configs_list", handle_configs_list);
  add(Method::kGet, "/api/v1/configs/{name}", "config_get", handle_config_get);
  add(Method::kPut, "/api/v1/configs/{name}", "config_put", handle_config_put);
  add(Method::kDelete, "/api/v1/configs/{name}", "config_delete", handle_config_delete);
  add(Method::kGet, "/api/v1/runs", "runs_list", handle_runs_list);
  add(Method::kGet, "/api/v1/runs/{id}", "run_get", handle_run_get);
  add(Method::kGet, "/api/v1/runs/{id}/mcap", "run_mcap", handle_run_mcap, true);
  add(Method::kGet, "/api/v1/runs/{id}/frames", "run_frames", handle_run_frames, true);
}

}  // namespace ddrive::robot
