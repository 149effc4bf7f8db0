#include "fleet_hub.h"

#include <algorithm>

namespace ddrive::server {

bool FleetHub::subscribe(const std::shared_ptr<StreamSubscriber>& subscriber, api::FleetView view,
                         std::shared_ptr<const std::string> first, std::uint64_t first_tick,
                         bool even_if_passed) {
  std::lock_guard lock(mutex_);
  if (last_tick_.number != first_tick && !even_if_passed) return false;
  subscriber->deliver(std::move(first), false);
  clients_.push_back({subscriber, view, false});
  return true;
}

void FleetHub::subscribe_events(const std::shared_ptr<StreamSubscriber>& subscriber) {
  std::lock_guard lock(mutex_);
  clients_.push_back({subscriber, api::FleetView::kFull, true});
}

void FleetHub::unsubscribe(const StreamSubscriber* subscriber) {
  std::lock_guard lock(mutex_);
  std::erase_if(clients_,
                [subscriber](const Client& c) { return c.subscriber.get() == subscriber; });
}

void FleetHub::broadcast(const std::shared_ptr<const std::string>& message, bool droppable) {
  std::lock_guard lock(mutex_);
  for (const Client& client : clients_) client.subscriber->deliver(message, droppable);
}

void FleetHub::broadcast_summary(const api::FleetTick& tick,
                                 const std::shared_ptr<const std::string>& full,
                                 const std::shared_ptr<const std::string>& map) {
  std::lock_guard lock(mutex_);
  last_tick_ = tick;
  for (const Client& client : clients_) {
    if (client.events_only) continue;
    const auto& message = client.view == api::FleetView::kMap ? map : full;
    if (message) client.subscriber->deliver(message, true);
  }
}

api::FleetTick FleetHub::last_tick() {
  std::lock_guard lock(mutex_);
  return last_tick_;
}

bool FleetHub::watched(api::FleetView view) {
  std::lock_guard lock(mutex_);
  return std::any_of(clients_.begin(), clients_.end(),
                     [view](const Client& c) { return !c.events_only && c.view == view; });
}

bool FleetHub::empty() { return size() == 0; }

std::size_t FleetHub::size() {
  std::lock_guard lock(mutex_);
  return static_cast<std::size_t>(std::count_if(clients_.begin(), clients_.end(),
                                                [](const Client& c) { return !c.events_only; }));
}

void FleetHub::close_all(std::uint16_t code) {
  std::vector<Client> clients;
  {
    std::lock_guard lock(mutex_);
    clients.swap(clients_);
  }
  for (const Client& client : clients) client.subscriber->close(code);
}

}  // namespace ddrive::server
