// The REST routes of the robots, their calibrations, saved configurations and run records:
//   GET    /api/v1/robots                          every robot, with the software stop state
//   GET    /api/v1/robots/{id}                     one robot
//   DELETE /api/v1/robots/{id}                     forget a disconnected, undriven robot
//   POST   /api/v1/robots/{id}/calibration         start a calibration job (202)
//   GET    /api/v1/robots/{id}/calibration         the robot's calibration in use
//   PUT    /api/v1/robots/{id}/calibration         set one by hand (stored before the 200)
//   GET    /api/v1/robots/{id}/calibration/job     the job's progress, or its outcome
//   DELETE /api/v1/robots/{id}/calibration/job     abort the job
//   GET    /api/v1/robots/{id}/calibrations        the history, newest first
//   POST   /api/v1/robots/{id}/key                 enroll: a fresh key, returned this once
//   DELETE /api/v1/robots/{id}/key                 revoke it (the robot connected with it drops)
//   GET    /api/v1/configs, GET|PUT|DELETE /api/v1/configs/{name}
//   GET    /api/v1/runs, GET /api/v1/runs/{id}, GET /api/v1/runs/{id}/frames
#pragma once

#include "ddrive/api/router.h"
#include "ddrive/persistence/store.h"
#include "ddrive/robot/robot_registry.h"

namespace ddrive::robot {

// `store` may be null (no persistence): the routes that need it answer 503.
void add_robot_routes(api::RouteTable& routes, RobotRegistry& registry, persistence::Store* store);

// The robot's REST shape with the bound session's id looked up among `sessions`, and whether
// `auth` holds a key for it ("has_key").
nlohmann::json robot_json(const Robot& robot, api::SessionRegistry& sessions,
                          const RobotAuth& auth);

}  // namespace ddrive::robot
