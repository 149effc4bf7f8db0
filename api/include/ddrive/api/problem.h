// Errors as RFC 9457 problem details, and the one function that maps errors to statuses.
#pragma once

#include <exception>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

#include "ddrive/api/http.h"

namespace ddrive::api {

// A request the API refuses. `pointer` is the JSON pointer of the offending field in the
// request body when there is one (RFC 6901), else empty.
class ApiError : public std::runtime_error {
 public:
  ApiError(int status, const std::string& detail, std::string pointer = {})
      : std::runtime_error(detail), status_(status), pointer_(std::move(pointer)) {}

  int status() const { return status_; }
  const std::string& pointer() const { return pointer_; }
  std::optional<int> retry_after;    // [s], sent as Retry-After (429, 503)
  std::optional<std::string> allow;  // sent as Allow (405)

 private:
  int status_;
  std::string pointer_;
};

std::string_view reason_phrase(int status);

// An application/problem+json response.
Response problem(int status, std::string_view detail, std::string_view pointer = {});

// The mapping of every error to a response: ApiError -> its status; ddrive::ConfigError ->
// 422 with its pointer; nlohmann::json errors -> 400; std::bad_alloc -> 503; anything else ->
// 500 (without details). Never throws.
Response error_response(std::exception_ptr error) noexcept;

// The problem body alone, e.g. for a WebSocket error message: {"type":"about:blank",...}.
// `extra_type` non-empty prepends "type": extra_type as a message envelope would.
std::string problem_json(int status, std::string_view detail, std::string_view pointer);

}  // namespace ddrive::api
