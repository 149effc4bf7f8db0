#include "ddrive/api/handlers.h"

#include <algorithm>
#include <charconv>
#include <cmath>

#include "ddrive/api/compare_jobs.h"
#include "ddrive/api/config_json.h"
#include "ddrive/api/frame_codec.h"
#include "ddrive/api/json_fields.h"
#include "ddrive/api/json_input.h"
#include "ddrive/api/problem.h"
#include "ddrive/api/run_mcap.h"
#include "ddrive/api/tune_jobs.h"
#include "ddrive/core/angle.h"
#include "ddrive/core/curves.h"
#include "ddrive/core/lqr.h"
#include "ddrive/core/simulation.h"

namespace ddrive::api {
namespace {

using nlohmann::json;

Response json_response(std::string body, int status = 200) {
  Response response;
  response.status = status;
  response.body = std::move(body);
  return response;
}

// The body as JSON; an empty body is an empty object, or 400 when `required`.
json body_json(const Request& request, bool required = true) {
  // Any Content-Type is read as JSON: curl's -d and fetch() without headers send others.
  if (request.body.empty()) {
    if (required) throw ApiError(400, "a JSON body is required");
    return json::object();
  }
  return parse_json(request.body);
}

std::string id_of(const Request& request) { return std::string(request.params[0]); }

std::optional<long> long_param(const Request& request, std::string_view name) {
  const std::optional<std::string> text = query_param(request.query, name);
  if (!text) return std::nullopt;
  long value = 0;
  const char* end = text->data() + text->size();
  const auto [ptr, error] = std::from_chars(text->data(), end, value);
  if (error != std::errc{} || ptr != end || value < 0) {
    throw ApiError(422,
                   "query parameter '" + std::string(name) + "' must be a non-negative integer");
  }
  return value;
}

Response session_response(const SessionSnapshot& session, int status = 200) {
  std::string body;
  body.reserve(2048);
  append_session_json(body, session);
  return json_response(std::move(body), status);
}

Response summary_response(const SessionSnapshot& session) {
  std::string body;
  body.reserve(1024);
  append_summary_json(body, session);
  return json_response(std::move(body));
}

Response control(const Request& request, Context& context, Command command) {
  Rate rate;
  if (command == Command::kStart) {
    const json body = body_json(request, false);
    const JsonFields fields(body, "", {"rate"});
    if (const json* value = fields.find("rate")) rate = rate_from_json(*value, "/rate");
  }
  return summary_response(context.registry.control(id_of(request), command, rate));
}

json matrix_json(const auto& matrix) {
  json rows = json::array();
  for (Eigen::Index i = 0; i < matrix.rows(); ++i) {
    json row = json::array();
    for (Eigen::Index j = 0; j < matrix.cols(); ++j) row.push_back(matrix(i, j));
    rows.push_back(std::move(row));
  }
  return rows;
}

}  // namespace

Response handle_healthz(const Request& /*request*/, Context& context) {
  return json_response(R"({"status":"ok","sessions":)" + std::to_string(context.registry.size()) +
                       "}");
}

Response handle_metrics(const Request& /*request*/, Context& context) {
  Response response;
  response.content_type = "text/plain; version=0.0.4; charset=utf-8";
  if (context.metrics_text) response.body = context.metrics_text();
  return response;
}

Response handle_openapi(const Request& /*request*/, Context& /*context*/) {
  Response response;
  response.content_type = "application/yaml";
  response.body = std::string(openapi_yaml());
  return response;
}

Response handle_list_sessions(const Request& /*request*/, Context& context) {
  const std::vector<SessionSnapshot> sessions = context.registry.list();
  std::string body = "{\"sessions\":[";
  body.reserve(64 + sessions.size() * 900);
  for (std::size_t i = 0; i < sessions.size(); ++i) {
    if (i > 0) body += ',';
    append_summary_json(body, sessions[i]);
  }
  body += "]}";
  return json_response(std::move(body));
}

Response handle_create_session(const Request& request, Context& context) {
  const RunConfig config = decode_config(body_json(request));
  const SessionSnapshot session = context.registry.create(config);
  Response response = session_response(session, 201);
  response.headers.emplace_back("Location", "/api/v1/sessions/" + session.id);
  return response;
}

Response handle_get_session(const Request& request, Context& context) {
  return session_response(context.registry.get(request.params[0], true));
}

Response handle_patch_session(const Request& request, Context& context) {
  const json patch = body_json(request);
  json_object(patch, "");
  return session_response(context.registry.patch(request.params[0], patch));
}

Response handle_delete_session(const Request& request, Context& context) {
  context.registry.remove(request.params[0]);
  Response response;
  response.status = 204;
  response.content_type.clear();
  return response;
}

Response handle_start(const Request& request, Context& context) {
  return control(request, context, Command::kStart);
}
Response handle_pause(const Request& request, Context& context) {
  return control(request, context, Command::kPause);
}
Response handle_stop(const Request& request, Context& context) {
  return control(request, context, Command::kStop);
}
Response handle_reset(const Request& request, Context& context) {
  return control(request, context, Command::kReset);
}

Response handle_bind(const Request& request, Context& context) {
  const json body = body_json(request);
  const JsonFields fields(body, "", {"robot"});
  const json* it = &fields.require("robot");
  std::optional<std::string> robot;
  if (it->is_string()) {
    robot = it->get<std::string>();
  } else if (!it->is_null()) {
    throw ApiError(422, "must be a robot id (string) or null", "/robot");
  }
  return summary_response(context.registry.bind(request.params[0], robot));
}

Response handle_frames(const Request& request, Context& context) {
  const long from = long_param(request, "from").value_or(0);
  const long to = long_param(request, "to").value_or(std::numeric_limits<long>::max());
  const std::optional<std::string> format = query_param(request.query, "format");
  if (format && *format != "csv" && *format != "json") {
    throw ApiError(422, "query parameter 'format' must be csv or json");
  }
  const bool csv = format ? *format == "csv" : accepts(request.accept, "text/csv");
  const std::string id = id_of(request);
  // A piece at a time (older frames come from the run's record): the first here, so that an
  // unknown session is a 404 and the CSV header knows its columns; the rest while the body
  // is sent, never the whole run in memory.
  constexpr long kPiece = 500;  // frames: about 220 kB of JSON
  const auto piece_end = [to](long next) { return to - next > kPiece ? next + kPiece : to; };
  const std::vector<Frame> first = context.registry.frames(id, from, piece_end(from));
  const auto append = [csv](std::string& out, const std::vector<Frame>& frames, bool any) {
    for (const Frame& frame : frames) {
      if (csv) {
        append_frame_csv(out, frame);
        continue;
      }
      if (any) out += ',';
      any = true;
      append_frame_json(out, frame);
    }
  };
  Response response;
  if (csv) {
    response.content_type = "text/csv; charset=utf-8";
    response.body = csv_header(!first.empty() && first.front().true_pose.has_value(),
                               !first.empty() && first.front().mpc.has_value(),
                               !first.empty() && first.front().twin.has_value());
  } else {
    response.body = "{\"id\":";
    append_json_string(response.body, id);
    response.body += ",\"frames\":[";
  }
  response.body.reserve(response.body.size() + first.size() * (csv ? 220 : 420));
  append(response.body, first, false);
  const long next = piece_end(from);
  if (first.empty() || next >= to) {
    if (!csv) response.body += "]}";
    return response;
  }
  response.body_source = [registry = &context.registry, id, at = next, to, csv, piece_end,
                          append](std::string& out) mutable {
    const long end = piece_end(at);
    const std::vector<Frame> frames = registry->frames(id, at, end);
    append(out, frames, true);
    at = end;
    if (frames.empty() || at >= to) {
      if (!csv) out += "]}";
      return false;
    }
    return true;
  };
  return response;
}

Response handle_session_mcap(const Request& request, Context& context) {
  const std::string id = id_of(request);
  // The snapshot first: its steps are the file's frames, and the end it names (state, fault)
  // is the end of those frames when the run is over.
  const SessionSnapshot session = context.registry.get(id, false);
  const std::string config_json = session.config_json ? *session.config_json : "{}";
  const RunConfig config = decode_config(parse_json(config_json));
  mcap::KeyValues metadata{{"session", id},
                           {"plant", std::string(session.plant)},
                           {"state", std::string(state_name(session.state))}};
  if (session.robot) metadata.emplace_back("robot", *session.robot);
  // What the pieces share: the file, and the snapshot the end's views point into.
  struct Export {
    Export(SessionSnapshot snapshot, const RunConfig& config, std::string_view config_text,
           const mcap::KeyValues& metadata)
        : session(std::move(snapshot)), file(config, config_text, metadata) {}
    SessionSnapshot session;
    RunMcap file;
    long next = 0;  // the step the next piece starts at
  };
  auto out = std::make_shared<Export>(session, config, config_json, metadata);
  Response response;
  response.content_type = "application/octet-stream";
  response.headers.emplace_back("Content-Disposition",
                                "attachment; filename=\"session-" + id + ".mcap\"");
  response.body = out->file.take_bytes();
  // A piece at a time while the body is sent (older frames come from the run's record): a
  // long run's file is never one string in memory.
  response.body_source = [registry = &context.registry, id, out](std::string& body) {
    constexpr long kPiece = 4096;  // [frames]
    const long to = std::min(out->session.step, out->next + kPiece);
    const std::vector<Frame> frames = registry->frames(id, out->next, to);
    for (const Frame& frame : frames) out->file.add(frame);
    out->next += static_cast<long>(frames.size());
    const bool more = !frames.empty() && out->next < out->session.step;
    if (!more) {
      const SessionSnapshot& s = out->session;
      out->file.finish(RunEnd{is_terminal(s.state) ? state_name(s.state) : std::string_view{},
                              s.stop_reason, s.fault});
    }
    body += out->file.take_bytes();
    return more;
  };
  return response;
}

Response handle_simulate(const Request& request, Context& context) {
  const RunConfig config = decode_config(body_json(request));
  const double steps = std::round(config.duration / config.dt);
  if (steps > static_cast<double>(context.limits.max_batch_steps)) {
    throw ApiError(422,
                   "duration / dt is above the batch limit of " +
                       std::to_string(context.limits.max_batch_steps) + " steps",
                   "/duration");
  }
  const std::optional<std::string> frames_param = query_param(request.query, "frames");
  const bool with_frames = !frames_param || (*frames_param != "false" && *frames_param != "0");
  Simulation simulation(config);
  std::string body = "{\"frames\":[";
  if (with_frames) body.reserve(static_cast<std::size_t>(steps) * 420 + 512);
  bool first = true;
  while (const std::optional<Frame> frame = simulation.step()) {
    if (!with_frames) continue;
    if (!first) body += ',';
    first = false;
    append_frame_json(body, *frame);
  }
  body += "],\"metrics\":";
  body += dump(metrics_to_json(simulation.metrics()));
  body += ",\"feasibility\":";
  body += dump(feasibility_to_json(check_feasibility(config)));
  body += '}';
  return json_response(std::move(body));
}

Response handle_feasibility(const Request& request, Context& /*context*/) {
  return json_response(
      dump(feasibility_to_json(check_feasibility(decode_config(body_json(request))))));
}

Response handle_gain(const Request& request, Context& /*context*/) {
  const json body = body_json(request);
  const JsonFields fields(body, "", {"v", "theta", "dt", "q", "r"});
  fields.require("v");
  double v = 0.0;  // [m/s]
  fields.number_in("v", v, -ConfigLimits::kMaxSpeed, ConfigLimits::kMaxSpeed, "m/s");
  double theta = 0.0;  // [rad]
  fields.number_in("theta", theta, -kPi, kPi, "rad");
  // The config decoder knows every rule for dt, Q and R: reuse it and translate its pointers.
  json document = {{"dt", body.contains("dt") ? body["dt"] : json(0.05)}, {"lqr", json::object()}};
  if (body.contains("q")) document["lqr"]["q"] = body["q"];
  if (body.contains("r")) document["lqr"]["r"] = body["r"];
  RunConfig config;
  try {
    config = decode_config(document);
  } catch (const ConfigError& e) {
    std::string pointer = e.pointer();
    if (pointer.starts_with("/lqr")) pointer.erase(0, 4);
    throw ApiError(422, pointer + ": " + e.reason(), pointer);
  }
  const LqrSolver solver(config.q, config.r, config.dt);
  const LqrSolution solution = solver.solve(v, theta);
  json eigenvalues = json::array();
  for (const auto& value : solution.eigenvalues)
    eigenvalues.push_back({value.real(), value.imag()});
  const json out = {
      {"K", matrix_json(solution.k)},          {"P", matrix_json(solution.p)},
      {"eigenvalues", std::move(eigenvalues)}, {"spectral_radius", solution.spectral_radius},
      {"converged", solution.converged},       {"iterations", solution.iterations},
      {"residual", solution.residual}};
  return json_response(dump(out));
}

Response handle_compare(const Request& request, Context& context) {
  const Suite suite = decode_suite(body_json(request), context.limits.suite);
  return json_response(dump(scorecard_to_json(suite, run_suite(suite))));
}

namespace {
CompareJobs& compare_jobs(Context& context) {
  if (!context.compare_jobs) throw ApiError(503, "background scorecards are not available");
  return *context.compare_jobs;
}
}  // namespace

Response handle_compare_job_create(const Request& request, Context& context) {
  CompareJobs& jobs = compare_jobs(context);
  const json job = jobs.start(decode_suite(body_json(request), context.limits.suite));
  Response response = json_response(dump(job), 202);
  response.headers.emplace_back("Location", "/api/v1/compare/jobs/" + job["id"].get<std::string>());
  return response;
}

Response handle_compare_job_get(const Request& request, Context& context) {
  return json_response(dump(compare_jobs(context).get(request.params[0])));
}

Response handle_compare_job_delete(const Request& request, Context& context) {
  compare_jobs(context).remove(request.params[0]);
  Response response;
  response.status = 204;
  response.content_type.clear();
  return response;
}

namespace {
TuneJobs& tune_jobs(Context& context) {
  if (!context.tune_jobs) throw ApiError(503, "background tunes are not available");
  return *context.tune_jobs;
}
}  // namespace

Response handle_tune_job_create(const Request& request, Context& context) {
  TuneJobs& jobs = tune_jobs(context);
  TuneLimits limits;
  limits.suite = context.limits.suite;
  const json job = jobs.start(decode_tune(body_json(request), limits));
  Response response = json_response(dump(job), 202);
  response.headers.emplace_back("Location", "/api/v1/tune/jobs/" + job["id"].get<std::string>());
  return response;
}

Response handle_tune_job_get(const Request& request, Context& context) {
  const long since = long_param(request, "since").value_or(0);
  return json_response(
      dump(tune_jobs(context).get(request.params[0], static_cast<std::size_t>(since))));
}

Response handle_tune_job_delete(const Request& request, Context& context) {
  tune_jobs(context).remove(request.params[0]);
  Response response;
  response.status = 204;
  response.content_type.clear();
  return response;
}

Response handle_standard_suite(const Request& /*request*/, Context& /*context*/) {
  static const std::string body = dump(standard_suite());
  return json_response(body);
}

// The config that one run of a suite is made with, as the scorecard makes it: the scenario's
// config, the variant's patch merged (with the motor rule of patch_config), the seed set on a
// plant that draws at random, a robot's plant resolved. The dashboard opens a scorecard row or
// applies a tuned variant with it, so the page keeps no copy of those rules.
Response handle_scorecard_run_config(const Request& request, Context& context) {
  const json body = body_json(request);
  const JsonFields fields(body, "", {"suite", "scenario", "variant", "seed"});
  const json& document = fields.object("suite");
  Suite suite;
  try {
    suite = decode_suite(document, context.limits.suite);
  } catch (const ApiError& e) {
    throw ApiError(e.status(), e.what(), e.pointer().empty() ? "" : "/suite" + e.pointer());
  }
  const auto index_of = [&fields](const auto& items, std::string_view member) {
    const json& name = fields.require(member);
    const std::string pointer = fields.pointer(member);
    if (!name.is_string())
      throw ApiError(422, pointer + ": must be a name of the suite's", pointer);
    for (std::size_t i = 0; i < items.size(); ++i) {
      if (items[i].name == name.get<std::string>()) return i;
    }
    throw ApiError(422,
                   pointer + ": no " + std::string(member) + " of the suite is named \"" +
                       name.get<std::string>() + "\"",
                   pointer);
  };
  const std::size_t scenario = index_of(suite.scenarios, "scenario");
  const std::size_t variant = index_of(suite.variants, "variant");
  std::size_t seed = 0;
  if (fields.find("seed")) {
    std::uint64_t value = 0;
    fields.integer("seed", value, 0.0, 9007199254740991.0);
    const auto found = std::find(suite.seeds.begin(), suite.seeds.end(), value);
    if (found == suite.seeds.end()) {
      throw ApiError(422, "/seed: " + std::to_string(value) + " is not one of the suite's seeds",
                     "/seed");
    }
    seed = static_cast<std::size_t>(found - suite.seeds.begin());
  }
  return json_response(
      dump(json{{"config", encode_config(suite.config(scenario, variant, seed))}}));
}

namespace {

// Whether `document` holds the field at `pointer` (false for a pointer it cannot hold).
bool holds(const json& document, const std::string& pointer) {
  try {
    return document.contains(json::json_pointer(pointer));
  } catch (const json::exception&) {
    return false;
  }
}

// Where a field of the merged config came from, for the pointer of its refusal: the patch's
// when the patch sets it or the object it sits in (a field left at its default under a patched
// block), else the config's.
std::string merged_field_pointer(const json& config, const json& patch,
                                 const std::string& pointer) {
  if (holds(patch, pointer)) return "/patch" + pointer;
  if (holds(config, pointer)) return "/config" + pointer;
  for (std::size_t end = pointer.rfind('/'); end != 0 && end != std::string::npos;
       end = pointer.rfind('/', end - 1)) {
    if (holds(patch, pointer.substr(0, end))) return "/patch" + pointer;
  }
  return "/config" + pointer;
}

}  // namespace

// A config with a merge patch merged in as the scorecard merges a variant's (merge_config_patch:
// RFC 7396 and the motor-field rule), the config's own fields kept as written, and the result
// checked as POST /api/v1/sessions checks a config. The dashboard applies a tuned variant to
// its form with it, so the page keeps no copy of the merge.
Response handle_merge_config(const Request& request, Context& /*context*/) {
  const json body = body_json(request);
  const JsonFields fields(body, "", {"config", "patch"});
  const json& config = fields.object("config");
  const json& patch = fields.object("patch");
  json merged = merge_config_patch(config, patch);
  try {
    (void)decode_config(merged);
  } catch (const ConfigError& e) {
    const std::string pointer = merged_field_pointer(config, patch, e.pointer());
    throw ApiError(422, pointer + ": " + e.reason(), pointer);
  }
  return json_response(dump(json{{"config", std::move(merged)}}));
}

Response handle_scorecard_figures(const Request& /*request*/, Context& /*context*/) {
  static const std::string body = dump(figures_to_json());
  return json_response(body);
}

Response handle_curves(const Request& /*request*/, Context& /*context*/) {
  json curves = json::array();
  for (const CurveInfo& info : curve_catalog()) {
    curves.push_back({{"name", info.name}, {"description", info.description}});
  }
  return json_response(dump(json{{"curves", std::move(curves)}}));
}

Response handle_presets(const Request& /*request*/, Context& /*context*/) {
  static const std::string body = [] {
    json list = json::array();
    for (const Preset& preset : presets()) {
      list.push_back({{"name", preset.name},
                      {"title", preset.title},
                      {"description", preset.description},
                      {"config", encode_config(preset.config)}});
    }
    return dump(json{{"presets", std::move(list)}});
  }();
  return json_response(body);
}

Response handle_get_estop(const Request& /*request*/, Context& context) {
  return json_response(dump(json{{"engaged", context.registry.estop_engaged()}}));
}

Response handle_set_estop(const Request& request, Context& context) {
  const json body = body_json(request);
  const JsonFields fields(body, "", {"engaged"});
  fields.require("engaged");
  bool engaged = false;
  fields.boolean("engaged", engaged);
  const int stopped = context.registry.set_estop(engaged);
  return json_response(dump(json{{"engaged", engaged}, {"stopped", stopped}}));
}

Response handle_upgrade_required(const Request& /*request*/, Context& /*context*/) {
  Response response = problem(426, "this route is a WebSocket: send an upgrade request");
  response.headers.emplace_back("Upgrade", "websocket");
  return response;
}

StreamCommand parse_stream_command(std::string_view message) {
  const json body = parse_json(message);
  const json* type = &JsonFields(body, "", {"type", "rate"}).require("type");
  if (!type->is_string()) throw ConfigError("/type", "must be a string");
  const std::string& name = type->get_ref<const std::string&>();
  StreamCommand command;
  if (name == "start") {
    command.command = Command::kStart;
    if (const auto it = body.find("rate"); it != body.end()) {
      command.rate = rate_from_json(*it, "/rate");
    }
    return command;
  }
  JsonFields(body, "", {"type"});
  if (name == "pause") {
    command.command = Command::kPause;
  } else if (name == "stop") {
    command.command = Command::kStop;
  } else if (name == "reset") {
    command.command = Command::kReset;
  } else {
    throw ApiError(422, "type must be start, pause, stop or reset", "/type");
  }
  return command;
}

}  // namespace ddrive::api
