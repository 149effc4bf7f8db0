// The robot side's view of the sessions (robot::SessionHooks) over the server's session manager.
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <string_view>

#include "ddrive/robot/session_hooks.h"
#include "session_manager.h"

namespace ddrive::app {

class SessionManagerHooks final : public robot::SessionHooks {
 public:
  // `sessions` must outlive this.
  explicit SessionManagerHooks(server::SessionManager& sessions) : sessions_(sessions) {}

  void set_plant_factory(robot::SessionPlantFactory factory) override;
  // Takes the session manager's one observer slot.
  void on_estop_changed(std::function<void(bool engaged)> listener) override;
  void publish_event(std::string_view event, const nlohmann::json& fields) override;

 private:
  server::SessionManager& sessions_;
};

}  // namespace ddrive::app
