// Transport-neutral requests and responses: what a handler sees and returns. The server fills
// a Request from its HTTP parser (the views point into the parser's buffers and live as long
// as the handler call); tests and the fuzzer build them by hand.
#pragma once

#include <array>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace ddrive::api {

enum class Method { kGet, kHead, kPost, kPut, kPatch, kDelete, kOptions, kOther };

Method method_from_string(std::string_view method);
std::string_view method_name(Method method);

struct Request {
  Method method = Method::kGet;
  std::string_view path;   // without the query, e.g. "/api/v1/sessions/ab12"
  std::string_view query;  // after '?', without it; may be empty
  std::string_view body;
  std::string_view content_type;
  std::string_view accept;
  std::string_view authorization;  // the Authorization header as received
  bool websocket_upgrade = false;
  // Path parameters by position ("{id}" is params[0]), filled by the router.
  std::array<std::string_view, 2> params{};
};

// Splits a request target into path and query.
void set_target(Request& request, std::string_view target);

// A body made piece by piece while it is sent (chunked transfer encoding), so that a long
// export is never one string in memory. Each call appends the next piece to `out` (at least
// one byte, unless done) and returns false once nothing follows. Called on the server's
// workers, one call at a time. @throws to cut the response short (the connection closes).
using BodySource = std::function<bool(std::string& out)>;

struct Response {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;  // beyond type and length
  BodySource body_source;  // when set, the body follows `body` from it

  const std::string* header(std::string_view name) const;
};

// Every piece of a streamed body at once: `body` then the source's pieces (tests, and the
// transports without chunked encoding).
std::string drain_body(Response& response);

// The value of `name` in an application/x-www-form-urlencoded query, percent-decoded.
// Nothing when absent or when its escapes are malformed.
std::optional<std::string> query_param(std::string_view query, std::string_view name);

// Whether an Accept header prefers `type` (e.g. "text/csv") over JSON. Simple: present at all.
bool accepts(std::string_view accept, std::string_view type);

// Equal in constant time for equal lengths: the running time does not depend on where the
// strings differ, so a token cannot be guessed byte by byte.
bool constant_time_equal(std::string_view a, std::string_view b) noexcept;

}  // namespace ddrive::api
