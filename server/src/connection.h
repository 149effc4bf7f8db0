// A live client connection (HTTP or WebSocket), as the server's shutdown sees it.
#pragma once

namespace ddrive::server {

class Connection {
 public:
  virtual ~Connection() = default;
  // Ends the connection soon: a WebSocket sends a close frame (1001), HTTP closes its socket.
  // Thread-safe.
  virtual void shutdown() = 0;
};

}  // namespace ddrive::server
