#include "fleet_hub.h"

#include <algorithm>

namespace ddrive::server {

void FleetHub::subscribe(const std::shared_ptr<StreamSubscriber>& subscriber,
                         std::shared_ptr<const std::string> first) {
  std::lock_guard lock(mutex_);
  subscriber->deliver(std::move(first), false);
  subscribers_.push_back(subscriber);
}

void FleetHub::unsubscribe(const StreamSubscriber* subscriber) {
  std::lock_guard lock(mutex_);
  std::erase_if(subscribers_, [subscriber](const auto& s) { return s.get() == subscriber; });
}

void FleetHub::broadcast(const std::shared_ptr<const std::string>& message, bool droppable) {
  std::lock_guard lock(mutex_);
  for (const auto& subscriber : subscribers_) subscriber->deliver(message, droppable);
}

bool FleetHub::empty() {
  std::lock_guard lock(mutex_);
  return subscribers_.empty();
}

std::size_t FleetHub::size() {
  std::lock_guard lock(mutex_);
  return subscribers_.size();
}

void FleetHub::close_all(std::uint16_t code) {
  std::vector<std::shared_ptr<StreamSubscriber>> subscribers;
  {
    std::lock_guard lock(mutex_);
    subscribers.swap(subscribers_);
  }
  for (const auto& subscriber : subscribers) subscriber->close(code);
}

}  // namespace ddrive::server
