// What the robot side's REST routes share: the JSON answer, the optional body, the lookups that
// answer 404 or 503, and the routes of a robot's latest job (calibration, identification).
#pragma once

#include <charconv>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "ddrive/api/json_input.h"
#include "ddrive/api/problem.h"
#include "ddrive/api/router.h"
#include "ddrive/persistence/store.h"
#include "ddrive/robot/robot_registry.h"

namespace ddrive::robot::routes {

// The words every route file uses.
using api::ApiError;
using api::Context;
using api::Method;
using api::Request;
using api::Response;
using nlohmann::json;

inline api::Response json_response(const nlohmann::json& body, int status = 200) {
  api::Response response;
  response.status = status;
  response.body = api::dump(body);
  return response;
}

// The request's JSON body, or null when it is empty (or only white space).
inline nlohmann::json body_or_null(const api::Request& request) {
  if (request.body.find_first_not_of(" \t\r\n") == std::string_view::npos) return nullptr;
  return api::parse_json(request.body);
}

// @throws api::ApiError 404 when no robot has `id`.
inline std::shared_ptr<Robot> require_robot(RobotRegistry& registry, std::string_view id) {
  auto robot = registry.find(id);
  if (!robot) throw api::ApiError(404, "no robot '" + std::string(id) + "'");
  return robot;
}

// @throws api::ApiError 503 without persistence.
inline persistence::Store& require_store(persistence::Store* store) {
  if (!store) throw api::ApiError(503, "persistence is not available");
  return *store;
}

// A run record's id in a path.
// @throws api::ApiError 404 unless `text` is a positive integer.
inline std::int64_t run_id_param(std::string_view text) {
  std::int64_t id = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), id);
  if (ec != std::errc() || ptr != text.data() + text.size() || id <= 0) {
    throw api::ApiError(404, "no run '" + std::string(text) + "'");
  }
  return id;
}

// 202 with the job's status and where to follow it: /api/v1/robots/{id}/{kind}/job.
inline api::Response job_accepted(const nlohmann::json& status, const std::string& robot_id,
                                  std::string_view kind) {
  api::Response response = json_response(status, 202);
  response.headers.emplace_back("Location",
                                "/api/v1/robots/" + robot_id + "/" + std::string(kind) + "/job");
  return response;
}

// GET and DELETE /api/v1/robots/{id}/{kind}/job, named robot_{name}_job and robot_{name}_abort:
// the latest job `find(registry, id)` returns, its status, or aborted by request; 404 with
// `none` when the robot had no such job since the server started.
template <class Find>
void add_job_routes(api::RouteTable& table, RobotRegistry& registry, const std::string& kind,
                    const std::string& name, std::string none, Find find) {
  const auto require_job = [&registry, none = std::move(none), find](std::string_view id) {
    require_robot(registry, id);
    auto job = find(registry, id);
    if (!job) throw api::ApiError(404, none);
    return job;
  };
  const std::string pattern = "/api/v1/robots/{id}/" + kind + "/job";
  table.add(api::Route{api::Method::kGet, pattern, "robot_" + name + "_job",
                       [require_job](const api::Request& request, api::Context&) {
                         return json_response(require_job(request.params[0])->status_json());
                       }});
  table.add(api::Route{api::Method::kDelete, pattern, "robot_" + name + "_abort",
                       [require_job](const api::Request& request, api::Context&) {
                         const auto job = require_job(request.params[0]);
                         job->abort("aborted by request");
                         return json_response(job->status_json());
                       }});
}

}  // namespace ddrive::robot::routes
