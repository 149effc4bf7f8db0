// A Foxglove WebSocket client as the hub and the feeds see it: somewhere to queue the
// protocol's messages (foxglove_session.h is the connection).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

namespace ddrive::server {

class FoxgloveClient {
 public:
  virtual ~FoxgloveClient() = default;
  // Queues a text message (serverInfo, advertise, unadvertise, status): never dropped.
  // Thread-safe and never blocks.
  virtual void send_text(std::shared_ptr<const std::string> message) = 0;
  // Queues a messageData of `payload` (which `holder` keeps alive) for subscription
  // `subscription`, received at `time_ns` [ns]: dropped oldest first for a slow reader, as
  // the session streams' frames are. Thread-safe and never blocks.
  virtual void send_data(std::uint32_t subscription, std::uint64_t time_ns,
                         std::shared_ptr<const std::string> holder, std::string_view payload) = 0;
  // Sends a close frame after what is queued. Thread-safe.
  virtual void close(std::uint16_t code) = 0;
};

}  // namespace ddrive::server
