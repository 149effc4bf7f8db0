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

std::string problem_json(int status, std::string_view detail, std::string_view pointer) {
  std::string out = R"({"type":"about:blank","title":)";
  append_json_string(out, reason_phrase(status));
  out += ",\"status\":";
  out += std::to_string(status);
  out += ",\"detail\":";
  append_json_string(out, detail);
  if (!pointer.empty()) {
    out += ",\"pointer\":";
    append_json_string(out, pointer);
    out += ",\"errors\":[{\"pointer\":";
    append_json_string(out, pointer);
    out += ",\"detail\":";
    append_json_string(out, detail);
    out += "}]";
  }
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

Response error_response(std::exception_ptr error) noexcept {
  try {
    try {
      std::rethrow_exception(error);
    } catch (const ApiError& e) {
      Response response = problem(e.status(), e.what(), e.pointer());
      if (e.retry_after)
        response.headers.emplace_back("Retry-After", std::to_string(*e.retry_after));
      if (e.allow) response.headers.emplace_back("Allow", *e.allow);
      if (e.status() == 401) response.headers.emplace_back("WWW-Authenticate", "Bearer");
      return response;
    } catch (const ConfigError& e) {
      return problem(422, e.what(), e.pointer().empty() ? "/" : e.pointer());
    } catch (const nlohmann::json::exception& e) {
      return problem(400, e.what());
    } catch (const std::bad_alloc&) {
      return problem(503, "out of memory");
    } catch (...) {
      return problem(500, "internal error");
    }
  } catch (...) {
    Response response;
    response.status = 500;
    response.content_type = "text/plain";
    return response;
  }
}

}  // namespace ddrive::api
