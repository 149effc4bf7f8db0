// What an in-process listener (the robot service) hears of the sessions: typed events, not
// the fleet stream's text.
#pragma once

#include <string_view>

#include "ddrive/api/registry.h"

namespace ddrive::server {

class SessionObserver {
 public:
  virtual ~SessionObserver() = default;
  // A session's run ended: `state` is finished, stopped or faulted. Called with the
  // session's lock held: hand the work elsewhere, never call back into the session.
  virtual void on_run_ended(std::string_view session_id, api::SessionState state) = 0;
  // The stop-all latch was engaged or released.
  virtual void on_estop_changed(bool engaged) = 0;
};

}  // namespace ddrive::server
