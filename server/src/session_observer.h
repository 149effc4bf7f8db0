// What an in-process listener (the robot service) hears of the sessions: typed events, not
// the fleet stream's text.
#pragma once

#include <memory>
#include <string_view>

#include "ddrive/api/registry.h"

namespace ddrive::server {

// A run as it ended: the session's snapshot with its metrics, taken at the state change, so
// that a delete or a reset right after it does not change what is heard. (The run's frames
// are in its record: the run recorder writes them as they come.)
struct EndedRun {
  api::SessionSnapshot snapshot;
};

class SessionObserver {
 public:
  virtual ~SessionObserver() = default;
  // A session's run ended: its state is finished, stopped or faulted. Called with the
  // session's lock held: hand the work elsewhere, never call back into the session.
  virtual void on_run_ended(std::shared_ptr<const EndedRun> run) = 0;
  // The stop-all latch was engaged or released.
  virtual void on_estop_changed(bool engaged) = 0;
};

}  // namespace ddrive::server
