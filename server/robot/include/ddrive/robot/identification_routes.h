// The REST routes of identification:
//   POST   /api/v1/robots/{id}/identification      start an identification job (202)
//   GET    /api/v1/robots/{id}/identification      the robot's identification in use
//   GET    /api/v1/robots/{id}/identification/job  the job's progress, or its outcome
//   DELETE /api/v1/robots/{id}/identification/job  abort the job (the robot gets 0 0)
//   GET    /api/v1/robots/{id}/identifications     the history, newest first
//   POST   /api/v1/runs/{id}/identification        fit a recorded run's frames (not stored)
#pragma once

#include "ddrive/api/router.h"
#include "ddrive/persistence/store.h"
#include "ddrive/robot/robot_registry.h"

namespace ddrive::robot {

// `store` may be null (no persistence): the routes that need it answer 503.
void add_identification_routes(api::RouteTable& routes, RobotRegistry& registry,
                               persistence::Store* store);

}  // namespace ddrive::robot
