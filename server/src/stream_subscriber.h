// A WebSocket client as the sessions and the fleet hub see it: somewhere to queue messages.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

namespace ddrive::server {

class StreamSubscriber {
 public:
  virtual ~StreamSubscriber() = default;
  // Queues a text message. `droppable` messages (frames, fleet summaries) may be dropped for
  // a slow reader, oldest first; the others (hello, state, config) never are. Thread-safe and
  // never blocks: the caller may hold its own lock.
  virtual void deliver(std::shared_ptr<const std::string> message, bool droppable) = 0;
  // Sends a close frame after what is queued. Thread-safe.
  virtual void close(std::uint16_t code) = 0;
};

}  // namespace ddrive::server
