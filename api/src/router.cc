#include "ddrive/api/router.h"

#include "ddrive/api/handlers.h"
#include "ddrive/api/problem.h"

namespace ddrive::api {
namespace {

// Matches "/a/{x}/b" against "/a/123/b", filling params in order.
bool match_pattern(std::string_view pattern, std::string_view path,
                   std::array<std::string_view, 2>& params) {
  std::size_t param = 0;
  while (!pattern.empty() && !path.empty()) {
    if (pattern.front() != '/' || path.front() != '/') return false;
    pattern.remove_prefix(1);
    path.remove_prefix(1);
    const std::size_t pattern_end = pattern.find('/');
    const std::size_t path_end = path.find('/');
    const std::string_view pattern_segment = pattern.substr(0, pattern_end);
    const std::string_view path_segment = path.substr(0, path_end);
    if (pattern_segment.size() >= 2 && pattern_segment.front() == '{' &&
        pattern_segment.back() == '}') {
      if (path_segment.empty() || param >= params.size()) return false;
      params[param++] = path_segment;
    } else if (pattern_segment != path_segment) {
      return false;
    }
    pattern.remove_prefix(pattern_segment.size());
    path.remove_prefix(path_segment.size());
  }
  return pattern.empty() && path.empty();
}

}  // namespace

RouteTable RouteTable::standard() {
  RouteTable table;
  const auto add = [&table](Method method, const char* pattern, const char* name, Handler handler,
                            bool needs_token = true, StreamKind stream = StreamKind::kNone,
                            bool blocking = false) {
    table.add(Route{method, pattern, name, std::move(handler), needs_token, stream, blocking});
  };
  add(Method::kGet, "/healthz", "healthz", handle_healthz, false);
  add(Method::kGet, "/metrics", "metrics", handle_metrics);
  add(Method::kGet, "/api/v1/openapi.yaml", "openapi", handle_openapi);
  add(Method::kGet, "/api/v1/sessions", "sessions_list", handle_list_sessions);
  add(Method::kPost, "/api/v1/sessions", "sessions_create", handle_create_session);
  add(Method::kGet, "/api/v1/sessions/{id}", "session_get", handle_get_session);
  add(Method::kPatch, "/api/v1/sessions/{id}", "session_patch", handle_patch_session);
  add(Method::kDelete, "/api/v1/sessions/{id}", "session_delete", handle_delete_session);
  add(Method::kPost, "/api/v1/sessions/{id}/start", "session_start", handle_start);
  add(Method::kPost, "/api/v1/sessions/{id}/pause", "session_pause", handle_pause);
  add(Method::kPost, "/api/v1/sessions/{id}/stop", "session_stop", handle_stop);
  add(Method::kPost, "/api/v1/sessions/{id}/reset", "session_reset", handle_reset);
  add(Method::kPost, "/api/v1/sessions/{id}/bind", "session_bind", handle_bind);
  // Older frames come from the run's record: off the I/O threads.
  add(Method::kGet, "/api/v1/sessions/{id}/frames", "session_frames", handle_frames, true,
      StreamKind::kNone, true);
  // A long run's file is CPU-bound (about 6 ms a minute of run), its older frames read from
  // the run's record: off the I/O threads.
  add(Method::kGet, "/api/v1/sessions/{id}/mcap", "session_mcap", handle_session_mcap, true,
      StreamKind::kNone, true);
  add(Method::kGet, "/api/v1/sessions/{id}/stream", "session_stream", handle_upgrade_required, true,
      StreamKind::kSession);
  add(Method::kGet, "/api/v1/stream", "fleet_stream", handle_upgrade_required, true,
      StreamKind::kFleet);
  add(Method::kPost, "/api/v1/simulate", "simulate", handle_simulate, true, StreamKind::kNone,
      true);
  add(Method::kPost, "/api/v1/compare", "compare", handle_compare, true, StreamKind::kNone, true);
  add(Method::kPost, "/api/v1/compare/jobs", "compare_job_create", handle_compare_job_create);
  add(Method::kGet, "/api/v1/compare/jobs/{id}", "compare_job_get", handle_compare_job_get);
  add(Method::kDelete, "/api/v1/compare/jobs/{id}", "compare_job_delete",
      handle_compare_job_delete);
  add(Method::kPost, "/api/v1/tune/jobs", "tune_job_create", handle_tune_job_create);
  add(Method::kGet, "/api/v1/tune/jobs/{id}", "tune_job_get", handle_tune_job_get);
  add(Method::kDelete, "/api/v1/tune/jobs/{id}", "tune_job_delete", handle_tune_job_delete);
  add(Method::kGet, "/api/v1/suites/standard", "suite_standard", handle_standard_suite);
  add(Method::kGet, "/api/v1/scorecard/figures", "scorecard_figures", handle_scorecard_figures);
  // Checks every run's config of the suite: off the I/O threads, as the scorecard is.
  add(Method::kPost, "/api/v1/scorecard/run-config", "scorecard_run_config",
      handle_scorecard_run_config, true, StreamKind::kNone, true);
  add(Method::kPost, "/api/v1/config/merge", "config_merge", handle_merge_config);
  add(Method::kPost, "/api/v1/gain", "gain", handle_gain);
  add(Method::kPost, "/api/v1/feasibility", "feasibility", handle_feasibility);
  add(Method::kGet, "/api/v1/curves", "curves", handle_curves);
  add(Method::kGet, "/api/v1/presets", "presets", handle_presets);
  add(Method::kGet, "/api/v1/estop", "estop_get", handle_get_estop);
  add(Method::kPost, "/api/v1/estop", "estop_set", handle_set_estop);
  return table;
}

void RouteTable::add(Route route) { routes_.push_back(std::move(route)); }

int RouteTable::match(Request& request, bool& path_matched) const {
  path_matched = false;
  // HEAD is answered as GET without a body.
  const Method method = request.method == Method::kHead ? Method::kGet : request.method;
  for (std::size_t i = 0; i < routes_.size(); ++i) {
    std::array<std::string_view, 2> params{};
    if (!match_pattern(routes_[i].pattern, request.path, params)) continue;
    path_matched = true;
    if (routes_[i].method != method) continue;
    request.params = params;
    return static_cast<int>(i);
  }
  return -1;
}

bool RouteTable::authorized(const Request& request, std::string_view token, bool allow_query) {
  if (token.empty()) return true;
  constexpr std::string_view kBearer = "Bearer ";
  const std::string_view header = request.authorization;
  if (header.size() > kBearer.size() && header.substr(0, kBearer.size()) == kBearer &&
      constant_time_equal(header.substr(kBearer.size()), token)) {
    return true;
  }
  if (allow_query) {
    if (const auto value = query_param(request.query, "token")) {
      return constant_time_equal(*value, token);
    }
  }
  return false;
}

Dispatch RouteTable::dispatch(Request& request, Context& context) const {
  Dispatch result;
  try {
    bool path_matched = false;
    result.route = match(request, path_matched);
    if (result.route < 0) {
      if (!path_matched) throw ApiError(404, "no such resource");
      ApiError error(405, "method not allowed");
      std::string allow;
      for (const Route& route : routes_) {
        std::array<std::string_view, 2> params{};
        if (!match_pattern(route.pattern, request.path, params)) continue;
        if (!allow.empty()) allow += ", ";
        allow += method_name(route.method);
      }
      error.allow = allow;
      throw error;
    }
    const Route& route = routes_[static_cast<std::size_t>(result.route)];
    if (route.needs_token &&
        !authorized(request, context.token, route.stream != StreamKind::kNone)) {
      throw ApiError(401, "missing or wrong token (Authorization: Bearer TOKEN)");
    }
    result.response = route.handler(request, context);
  } catch (...) {
    result.response = error_response(std::current_exception());
  }
  return result;
}

}  // namespace ddrive::api
