// The REST handlers: plain functions of a request and the context, returning a response.
// Errors are thrown (ApiError, ConfigError, ...) and mapped by RouteTable::dispatch.
#pragma once

#include <vector>

#include "ddrive/api/router.h"

namespace ddrive::api {

Response handle_healthz(const Request& request, Context& context);
Response handle_metrics(const Request& request, Context& context);
Response handle_openapi(const Request& request, Context& context);
Response handle_list_sessions(const Request& request, Context& context);
Response handle_create_session(const Request& request, Context& context);
Response handle_get_session(const Request& request, Context& context);
Response handle_patch_session(const Request& request, Context& context);
Response handle_delete_session(const Request& request, Context& context);
Response handle_start(const Request& request, Context& context);
Response handle_pause(const Request& request, Context& context);
Response handle_stop(const Request& request, Context& context);
Response handle_reset(const Request& request, Context& context);
Response handle_bind(const Request& request, Context& context);
Response handle_frames(const Request& request, Context& context);
// The session's run so far as an MCAP file (run_mcap.h).
Response handle_session_mcap(const Request& request, Context& context);
Response handle_simulate(const Request& request, Context& context);
Response handle_gain(const Request& request, Context& context);
Response handle_feasibility(const Request& request, Context& context);
Response handle_compare(const Request& request, Context& context);
Response handle_compare_job_create(const Request& request, Context& context);
Response handle_compare_job_get(const Request& request, Context& context);
Response handle_compare_job_delete(const Request& request, Context& context);
Response handle_tune_job_create(const Request& request, Context& context);
Response handle_tune_job_get(const Request& request, Context& context);
Response handle_tune_job_delete(const Request& request, Context& context);
Response handle_standard_suite(const Request& request, Context& context);
Response handle_scorecard_figures(const Request& request, Context& context);
Response handle_scorecard_run_config(const Request& request, Context& context);
Response handle_merge_config(const Request& request, Context& context);
Response handle_curves(const Request& request, Context& context);
Response handle_presets(const Request& request, Context& context);
Response handle_get_estop(const Request& request, Context& context);
Response handle_set_estop(const Request& request, Context& context);
// WebSocket routes reached without an upgrade: 426.
Response handle_upgrade_required(const Request& request, Context& context);

// Parses a WebSocket client message of a session stream ({"type":"start","rate":1}, ...).
// @throws ApiError 400/422 naming the field.
struct StreamCommand {
  Command command = Command::kStart;
  Rate rate;
};
StreamCommand parse_stream_command(std::string_view message);

// The report's scenarios, ready to load.
struct Preset {
  std::string name;
  std::string title;
  std::string description;
  RunConfig config;
};
const std::vector<Preset>& presets();

}  // namespace ddrive::api
