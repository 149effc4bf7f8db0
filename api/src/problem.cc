#include "ddrive/api/problem.h"

#include <new>
#include <nlohmann/json.hpp>

#include "ddrive/api/json_input.h"
#include "ddrive/core/config.h"

namespace ddrive::api {

std::string_view reason_phrase(int status) {
  switch (status) {
    case 200:
      return "OK";
    case 201:
      return "Created";
    case 204:
      return "No Content";
    case 304:
      return "Not Modified";
    case 400:
      return "Bad Request";
    case 401:
      return "Unauthorized";
    case 403:
      return "Forbidden";
    case 404:
      return "Not Found";
    case 405:
      return "Method Not Allowed";
    case 409:
      return "Conflict";
    case 413:
      return "Content Too Large";
    case 415:
      return "Unsupported Media Type";
    case 421:
      return "Misdirected Request";
    case 422:
      return "Unprocessable Content";
    case 426:
      return "Upgrade Required";
    case 429:
      return "Too Many Requests";
    case 431:
      return "Request Header Fields Too Large";
    case 500:
      return "Internal Server Error";
    case 503:
      return "Service Unavailable";
    default:
      return "Error";
  }
}

void append_problem_members(std::string& out, const Problem& problem) {
  out += ",\"title\":";
  append_json_string(out, reason_phrase(problem.status));
  out += ",\"status\":";
  out += std::to_string(problem.status);
  out += ",\"detail\":";
  append_json_string(out, problem.detail);
  if (!problem.pointer.empty()) {
    out += ",\"pointer\":";
    append_json_string(out, problem.pointer);
    out += ",\"errors\":[{\"pointer\":";
    append_json_string(out, problem.pointer);
    out += ",\"detail\":";
    append_json_string(out, problem.detail);
    out += "}]";
  }
}

std::string problem_json(int status, std::string_view detail, std::string_view pointer) {
  std::string out = R"({"type":"about:blank")";
  append_problem_members(out, Problem{status, std::string(detail), std::string(pointer), {}, {}});
  out += '}';
  return out;
}

Response problem(int status, std::string_view detail, std::string_view pointer) {
  Response response;
  response.status = status;
  response.content_type = "application/problem+json";
  response.body = problem_json(status, detail, pointer);
  return response;
}

Problem problem_of(std::exception_ptr error) noexcept {
  try {
    try {
      std::rethrow_exception(error);
    } catch (const ApiError& e) {
      return Problem{e.status(), e.what(), e.pointer(), e.retry_after, e.allow};
    } catch (const ConfigError& e) {
      return Problem{422, e.what(), e.pointer().empty() ? "/" : e.pointer(), {}, {}};
    } catch (const nlohmann::json::exception& e) {
      return Problem{400, e.what(), {}, {}, {}};
    } catch (const std::bad_alloc&) {
      return Problem{503, "out of memory", {}, {}, {}};
    } catch (...) {
      return Problem{500, "internal error", {}, {}, {}};
    }
  } catch (...) {  // a string that could not be copied
    return Problem{};
  }
}

Response error_response(std::exception_ptr error) noexcept {
  try {
    const Problem mapped = problem_of(error);
    Response response = problem(mapped.status, mapped.detail, mapped.pointer);
    if (mapped.retry_after) {
      response.headers.emplace_back("Retry-After", std::to_string(*mapped.retry_after));
    }
    if (mapped.allow) response.headers.emplace_back("Allow", *mapped.allow);
    if (mapped.status == 401) response.headers.emplace_back("WWW-Authenticate", "Bearer");
    return response;
  } catch (...) {
    Response response;
    response.status = 500;
    response.content_type = "text/plain";
    return response;
  }
}

}  // namespace ddrive::api
