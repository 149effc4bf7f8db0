#include "ddrive/robot/identification_routes.h"

#include "ddrive/api/frame_codec.h"
#include "ddrive/api/identification_json.h"
#include "ddrive/api/json_fields.h"
#include "ddrive/api/json_input.h"
#include "ddrive/api/problem.h"
#include "ddrive/robot/identification_job.h"
#include "route_helpers.h"

namespace ddrive::robot {
namespace {

using namespace routes;  // the routes' shared words and helpers

// A stored document with its id and meta, as the history lists it.
json stored_json(const persistence::StoredIdentification& stored, bool with_meta) {
  json document = json::parse(stored.document_json, nullptr, false);
  if (!document.is_object()) document = json::object();
  document["id"] = stored.id;
  if (with_meta) document["meta"] = json::parse(stored.meta_json, nullptr, false);
  return document;
}

}  // namespace

void add_identification_routes(api::RouteTable& table, RobotRegistry& registry,
                               persistence::Store* store) {
  auto add = [&table](Method method, std::string pattern, std::string name, api::Handler handler,
                      bool blocking = false) {
    table.add(api::Route{method, std::move(pattern), std::move(name), std::move(handler), true,
                         api::StreamKind::kNone, blocking});
  };

  add(Method::kPost, "/api/v1/robots/{id}/identification", "robot_identify",
      [&registry](const Request& request, Context& context) {
        const std::string id(request.params[0]);
        require_robot(registry, id);
        // The body first: a bad one is refused with its pointer whatever the robot's state.
        const ExcitationOptions options = api::decode_excitation_options(body_or_null(request));
        if (context.registry.estop_engaged()) throw ApiError(409, "the software stop is engaged");
        return routes::job_accepted(registry.start_identification(id, options)->status_json(), id,
                                    "identification");
      });

  add(Method::kGet, "/api/v1/robots/{id}/identification", "robot_identification_get",
      [&registry](const Request& request, Context&) {
        const auto robot = require_robot(registry, request.params[0]);
        const auto identification = robot->identification();
        if (!identification) throw ApiError(404, "the robot has no identification yet");
        return json_response(identification->document);
      });

  routes::add_job_routes(
      table, registry, "identification", "identification",
      "no identification has run on this robot since the start",
      [](RobotRegistry& r, std::string_view id) { return r.identification_job(id); });

  add(Method::kGet, "/api/v1/robots/{id}/identifications", "robot_identifications",
      [&registry, store](const Request& request, Context&) {
        const auto robot = require_robot(registry, request.params[0]);
        json list = json::array();
        for (const auto& stored : require_store(store).identifications(robot->id())) {
          list.push_back(stored_json(stored, true));
        }
        return json_response({{"identifications", std::move(list)}});
      });

  // A recorded run's frames through the CSV that ddrive-sim identify RUN.csv reads, so that
  // both give the same fit of the same frames.
  add(
      Method::kPost, "/api/v1/runs/{id}/identification", "run_identify",
      [store](const Request& request, Context&) {
        const json body = body_or_null(request);
        if (!body.is_null()) api::JsonFields(body, "", {});
        persistence::Store& s = require_store(store);
        const std::int64_t id = run_id_param(request.params[0]);
        const auto run = s.run(id);
        if (!run) throw ApiError(404, "no run '" + std::string(request.params[0]) + "'");
        std::string csv = api::csv_header();
        for (const persistence::RunFrame& row : s.run_frames(id)) {
          const std::optional<Frame> frame = api::decode_frame_json(row.frame_json);
          if (!frame) {
            throw ApiError(500, "run " + std::to_string(id) + ": frame " +
                                    std::to_string(row.step) + " is not a frame");
          }
          api::append_frame_csv(csv, *frame);
        }
        const IdentificationRecord record = api::record_from_csv(csv);
        const IdentificationResult result = identify(record);
        json out = api::identification_to_json(result, run->robot_id, unix_ms());
        out["run"] = id;
        return json_response(out);
      },
      true);
}

}  // namespace ddrive::robot
