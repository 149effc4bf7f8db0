#include "request_handler.h"

#include <exception>
#include <optional>

#include "ddrive/api/foxglove_protocol.h"
#include "ddrive/api/problem.h"
#include "ddrive/api/router.h"

namespace ddrive::server {
namespace {

constexpr std::string_view kFoxglovePath = "/foxglove";

bool is_api_path(std::string_view path) {
  return path.starts_with("/api/") || path == "/healthz" || path == "/metrics";
}

HttpAnswer respond(api::Response response, int route = -1) {
  HttpAnswer answer;
  answer.response = std::move(response);
  answer.route = route;
  return answer;
}

// As dispatch() maps errors: a 401 says how to authenticate (WWW-Authenticate).
HttpAnswer refuse(int status, const char* detail, int route) {
  HttpAnswer answer =
      respond(api::error_response(std::make_exception_ptr(api::ApiError(status, detail))), route);
  answer.close = true;
  return answer;
}

// GET /foxglove: the Foxglove WebSocket protocol, not one of the API's streams (its messages
// are the protocol's, api/foxglove_protocol.h), with the API's token and Origin rules. The
// token comes in the query: Foxglove sends no headers of its own.
HttpAnswer check_foxglove(SharedState& state, IncomingRequest& in) {
  if (!in.request.websocket_upgrade) {
    HttpAnswer answer = respond(api::problem(
        426, "GET /foxglove is a WebSocket (subprotocol foxglove.websocket.v1): send an upgrade"));
    answer.response.headers.emplace_back("Upgrade", "websocket");
    return answer;
  }
  if (!api::RouteTable::authorized(in.request, state.config().token, true)) {
    return refuse(401, "missing or wrong token (?token=TOKEN)", -1);
  }
  if (!state.host_policy().origin_allowed(in.origin)) {
    return refuse(403, "WebSocket upgrades from another origin are refused", -1);
  }
  if (!api::foxglove::offers_subprotocol(in.websocket_protocol)) {
    return refuse(400, "the Foxglove WebSocket speaks subprotocol foxglove.websocket.v1 only", -1);
  }
  HttpAnswer answer;
  answer.next = HttpAnswer::Next::kUpgrade;
  answer.foxglove = true;
  return answer;
}

HttpAnswer check_upgrade(SharedState& state, IncomingRequest& in) {
  bool path_matched = false;
  const int index = state.routes().match(in.request, path_matched);
  const api::Route* route =
      index < 0 ? nullptr : &state.routes().routes()[static_cast<std::size_t>(index)];
  if (!route || route->stream == api::StreamKind::kNone) {
    return refuse(404, "no WebSocket at this path", index);
  }
  if (!api::RouteTable::authorized(in.request, state.config().token, true)) {
    return refuse(401, "missing or wrong token (?token=TOKEN)", index);
  }
  if (!state.host_policy().origin_allowed(in.origin)) {
    return refuse(403, "WebSocket upgrades from another origin are refused", index);
  }
  HttpAnswer answer;
  answer.next = HttpAnswer::Next::kUpgrade;
  answer.route = index;
  if (route->stream == api::StreamKind::kSession) {
    answer.session = state.sessions().find(in.request.params[0]);
    if (!answer.session) return refuse(404, "no such session", index);
  } else {
    try {
      answer.fleet_view = api::fleet_view_from_query(in.request.query);
    } catch (...) {  // a view the fleet stream does not have: 422 naming `view`
      HttpAnswer refused = respond(api::error_response(std::current_exception()), index);
      refused.close = true;
      return refused;
    }
  }
  return answer;
}

HttpAnswer answer_api(SharedState& state, IncomingRequest& in, std::string_view cors_origin) {
  api::Request& request = in.request;
  if (!cors_origin.empty() && request.method == api::Method::kOptions) {
    api::Response preflight;
    preflight.status = 204;
    preflight.content_type.clear();
    preflight.headers.emplace_back("Access-Control-Allow-Methods", "GET, POST, PATCH, DELETE");
    preflight.headers.emplace_back("Access-Control-Allow-Headers", "Authorization, Content-Type");
    preflight.headers.emplace_back("Access-Control-Max-Age", "600");
    return respond(std::move(preflight));
  }
  if (request.path != "/healthz") {
    if (const std::optional<int> wait = state.rate_limiter().acquire(in.client)) {
      api::ApiError error(429, "too many requests from this client");
      error.retry_after = *wait;
      return respond(api::error_response(std::make_exception_ptr(error)));
    }
  }
  bool path_matched = false;
  const int index = state.routes().match(request, path_matched);
  if (index >= 0 && state.routes().routes()[static_cast<std::size_t>(index)].blocking) {
    HttpAnswer answer;
    answer.next = HttpAnswer::Next::kRunBlocking;
    answer.route = index;
    return answer;
  }
  api::Dispatch dispatch = state.routes().dispatch(request, state.context());
  return respond(std::move(dispatch.response), dispatch.route);
}

HttpAnswer answer_static(SharedState& state, const IncomingRequest& in) {
  const StaticFiles* files = state.static_files();
  if (!files) return respond(api::problem(404, "no web directory is being served"));
  if (in.request.method != api::Method::kGet && in.request.method != api::Method::kHead) {
    api::Response response = api::problem(405, "static files take GET or HEAD");
    response.headers.emplace_back("Allow", "GET, HEAD");
    return respond(std::move(response));
  }
  return respond(files->serve(in.request.path, in.if_none_match));
}

}  // namespace

void add_api_headers(api::Response& response, std::string_view cors_origin) {
  response.headers.emplace_back("Cache-Control", "no-store");
  if (!cors_origin.empty()) {
    response.headers.emplace_back("Access-Control-Allow-Origin", std::string(cors_origin));
    response.headers.emplace_back("Vary", "Origin");
  }
}

HttpAnswer handle_request(SharedState& state, IncomingRequest& in) noexcept {
  try {
    if (!state.host_policy().host_allowed(in.host)) {
      HttpAnswer answer = respond(api::problem(421, "the Host header does not name this server"));
      answer.close = true;
      return answer;
    }
    if (in.request.path == kFoxglovePath) return check_foxglove(state, in);
    if (in.request.websocket_upgrade) return check_upgrade(state, in);
    const bool cors = !in.origin.empty() && state.host_policy().cors_allowed(in.origin);
    const std::string_view cors_origin = cors ? in.origin : std::string_view();
    HttpAnswer answer;
    if (is_api_path(in.request.path)) {
      answer = answer_api(state, in, cors_origin);
      if (answer.next == HttpAnswer::Next::kRespond) {
        add_api_headers(answer.response, cors_origin);
      }
    } else {
      answer = answer_static(state, in);
      if (cors) {
        answer.response.headers.emplace_back("Access-Control-Allow-Origin",
                                             std::string(cors_origin));
        answer.response.headers.emplace_back("Vary", "Origin");
      }
    }
    answer.cors_origin = std::string(cors_origin);
    return answer;
  } catch (...) {  // out of memory while building a response: the mapping says 503
    return respond(api::error_response(std::current_exception()));
  }
}

}  // namespace ddrive::server
