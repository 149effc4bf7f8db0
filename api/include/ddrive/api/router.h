// The route table: one list of (method, pattern) -> handler, and the dispatch that matches a
// request, checks the token and maps every error to a problem response.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "ddrive/api/http.h"
#include "ddrive/api/registry.h"
#include "ddrive/api/scorecard.h"

namespace ddrive::api {

struct ApiLimits {
  long max_batch_steps = 200000;  // POST /simulate: duration / dt
  SuiteLimits suite;              // POST /compare and /compare/jobs
};

class CompareJobs;
class TuneJobs;

// What handlers may use beyond the request.
struct Context {
  SessionRegistry& registry;
  std::string token;  // required on routes that need it; empty disables the check
  ApiLimits limits;
  std::function<std::string()> metrics_text;  // Prometheus text for GET /metrics
  CompareJobs* compare_jobs = nullptr;        // background scorecards; absent: 503
  TuneJobs* tune_jobs = nullptr;              // background tunes; absent: 503
};

using Handler = std::function<Response(const Request&, Context&)>;

// What a WebSocket route streams; the transport hands its upgrade off itself.
enum class StreamKind {
  kNone,     // not a WebSocket route
  kSession,  // one session's frames and events ({id} is the session)
  kFleet,    // every session's summaries and events
};

struct Route {
  Method method;
  std::string pattern;  // "/api/v1/sessions/{id}": "{name}" matches one non-empty segment
  std::string name;     // for metrics and logs, e.g. "session_get"
  Handler handler;
  bool needs_token = true;
  StreamKind stream = StreamKind::kNone;
  // CPU-bound (a whole simulation or a suite): the transport runs the handler off its I/O
  // threads, so that streams and other requests are not delayed behind it.
  bool blocking = false;
};

struct Dispatch {
  Response response;
  int route = -1;  // index of the matched route, -1 when none matched
};

class RouteTable {
 public:
  // The API's routes (see api/openapi.yaml).
  static RouteTable standard();

  // Adds a route (e.g. the robots' endpoints); patterns are matched in order.
  void add(Route route);
  const std::vector<Route>& routes() const { return routes_; }

  // The route for a method and path, filling request.params; -1 if none. `path_matched`
  // tells a 405 from a 404.
  int match(Request& request, bool& path_matched) const;

  // Matches, checks the token, calls the handler and maps any error it throws. Never throws.
  Dispatch dispatch(Request& request, Context& context) const;

  // Whether the request carries the token: "Authorization: Bearer T", or for WebSocket
  // routes also "?token=T". Constant time in the token's content.
  static bool authorized(const Request& request, std::string_view token, bool allow_query);

 private:
  std::vector<Route> routes_;
};

// The OpenAPI description served at /api/v1/openapi.yaml (embedded at build time).
std::string_view openapi_yaml();

}  // namespace ddrive::api
