// What the robot side needs of the server's sessions, and nothing more: how a session bound to
// a robot gets its plant, the software stop as it changes, and the fleet stream's events. The
// program (server/app) implements it over its session manager, so that the robot side does not
// see the sessions' strands, runs or streams.
#pragma once

#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string_view>

#include "ddrive/core/config.h"
#include "ddrive/server/plant.h"

namespace ddrive::robot {

// Makes the plant for a robot id, or null when no robot has that id (422 at /robot).
// @throws api::ApiError (409) when the robot cannot be driven now.
using SessionPlantFactory = std::function<std::unique_ptr<server::Plant>(std::string_view robot_id,
                                                                         const RunConfig& config)>;

class SessionHooks {
 public:
  virtual ~SessionHooks() = default;
  // How "POST /api/v1/sessions/{id}/bind {"robot": ID}" turns ID into a plant. Set before the
  // server serves.
  virtual void set_plant_factory(SessionPlantFactory factory) = 0;
  // `listener(engaged)` hears the stop-all latch engaged or released. Set before the server
  // serves; called on whichever thread changed it.
  virtual void on_estop_changed(std::function<void(bool engaged)> listener) = 0;
  // A {"type":"event","event":EVENT,...fields} message on the fleet stream.
  virtual void publish_event(std::string_view event, const nlohmann::json& fields) = 0;
};

}  // namespace ddrive::robot
