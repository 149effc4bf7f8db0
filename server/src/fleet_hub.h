// The fleet stream's clients: every session's summary at 5 Hz, and events as they happen.
#pragma once

#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "stream_subscriber.h"

namespace ddrive::server {

class FleetHub {
 public:
  // Adds a client; `first` is its first message (the current fleet).
  void subscribe(const std::shared_ptr<StreamSubscriber>& subscriber,
                 std::shared_ptr<const std::string> first);
  void unsubscribe(const StreamSubscriber* subscriber);
  // Queues a message to every client. Fleet summaries are droppable, events are not.
  void broadcast(const std::shared_ptr<const std::string>& message, bool droppable);
  bool empty();
  std::size_t size();
  void close_all(std::uint16_t code);

 private:
  std::mutex mutex_;
  std::vector<std::shared_ptr<StreamSubscriber>> subscribers_;
};

}  // namespace ddrive::server
