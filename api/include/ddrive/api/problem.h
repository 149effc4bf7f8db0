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

// A problem document's fields (RFC 9457), as every error maps to one.
struct Problem {
  int status = 500;
  std::string detail;
  std::string pointer;               // the offending field's JSON pointer, or empty
  std::optional<int> retry_after;    // [s]
  std::optional<std::string> allow;  // the methods a 405 allows
};

// The mapping of every error to a problem: ApiError -> its status; ddrive::ConfigError ->
// 422 with its pointer; nlohmann::json errors -> 400; std::bad_alloc -> 503; anything else ->
// 500 (without details). Never throws.
Problem problem_of(std::exception_ptr error) noexcept;

// The problem document's members after "type": ,"title":..,"status":..,"detail":..
// [,"pointer":..,"errors":[{"pointer","detail"}]] (a leading comma, no braces).
void append_problem_members(std::string& out, const Problem& problem);

// The problem body alone: {"type":"about:blank",...}.
std::string problem_json(int status, std::string_view detail, std::string_view pointer = {});

// An application/problem+json response.
Response problem(int status, std::string_view detail, std::string_view pointer = {});

// The response for any error: problem_of()'s document with its headers (Retry-After, Allow,
// WWW-Authenticate for 401). Never throws.
Response error_response(std::exception_ptr error) noexcept;

}  // namespace ddrive::api
