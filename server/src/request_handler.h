// What the server answers to one HTTP request, as a function of the request alone (as
// Beast's handle_request, with no socket in sight): the Host check, CORS, rate limiting, the
// API's dispatch, the static files and the checks before a WebSocket upgrade. HttpSession
// reads a request, calls handle_request() and does what the answer says; tests call it
// without a connection.
#pragma once

#include <memory>
#include <string>
#include <string_view>

#include "ddrive/api/http.h"
#include "ddrive/api/stream_codec.h"
#include "shared_state.h"
#include "tracking_session.h"

namespace ddrive::server {

// What the handler reads of a request (views into the transport's parsed request).
struct IncomingRequest {
  api::Request request;  // method, target, body, content type, accept, authorization, upgrade
  std::string_view host;
  std::string_view origin;
  std::string_view if_none_match;
  std::string_view websocket_protocol;  // Sec-WebSocket-Protocol: the subprotocols offered
  std::string client;                   // the peer's address, for the rate limiter
};

struct HttpAnswer {
  enum class Next {
    kRespond,      // write `response`
    kRunBlocking,  // dispatch the route off the I/O threads (Route::blocking), then finish it
                   // with add_api_headers()
    kUpgrade,      // hand the connection to a WebSocket session (of `session`, if any)
  };
  Next next = Next::kRespond;
  api::Response response;
  int route = -1;           // the matched route's index for metrics; -1 when none
  bool close = false;       // close the connection after the response (wrong Host, refused upgrade)
  std::string cors_origin;  // the request's Origin when CORS allows it, else empty
  std::shared_ptr<TrackingSession> session;           // kUpgrade to a session stream
  api::FleetView fleet_view = api::FleetView::kFull;  // kUpgrade to the fleet stream
  bool foxglove = false;                              // kUpgrade to the Foxglove WebSocket
};

// Never throws: every refusal is a problem+json response.
HttpAnswer handle_request(SharedState& state, IncomingRequest& in) noexcept;

// The headers every API response carries: Cache-Control, and CORS's for an allowed origin.
void add_api_headers(api::Response& response, std::string_view cors_origin);

}  // namespace ddrive::server
