// The fleet stream's clients: every session's summary at 5 Hz, in the view each client asked
// for (api/stream_codec.h), and events as they happen.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "ddrive/api/stream_codec.h"
#include "stream_subscriber.h"

namespace ddrive::server {

class FleetHub {
 public:
  // Adds a client of `view`; `first` is its first message (the current fleet in that view),
  // made with `first_tick`, the number of last_tick() when it was read. When a summary went
  // out since (a tick passed while `first` was made), the client is not added and this
  // returns false: its next summary would not be first_tick + 1, so the caller makes `first`
  // again; with `even_if_passed` it is added all the same (its first summary then follows a
  // gap). Added, the client's summaries are numbered first_tick + 1, + 2, ..., a gap only
  // where one was dropped for it.
  bool subscribe(const std::shared_ptr<StreamSubscriber>& subscriber, api::FleetView view,
                 std::shared_ptr<const std::string> first, std::uint64_t first_tick,
                 bool even_if_passed = false);
  // Adds an in-process listener of the events only (created, deleted, state, estop, event):
  // no summaries, and it counts in none of watched(), empty() and size().
  void subscribe_events(const std::shared_ptr<StreamSubscriber>& subscriber);
  void unsubscribe(const StreamSubscriber* subscriber);
  // Queues an event to every client; events are not droppable.
  void broadcast(const std::shared_ptr<const std::string>& message, bool droppable);
  // Queues the periodic summary of `tick`, droppable: `full` to the clients of the full view,
  // `map` to those of the map view; a null message is skipped (made only for a view someone
  // watches). Called at every tick, watched or not, so that last_tick() is the latest.
  void broadcast_summary(const api::FleetTick& tick, const std::shared_ptr<const std::string>& full,
                         const std::shared_ptr<const std::string>& map);
  // The tick of the latest broadcast_summary(), {0, 0} before the first.
  api::FleetTick last_tick();
  // Whether a client watches `view`.
  bool watched(api::FleetView view);
  bool empty();
  std::size_t size();
  void close_all(std::uint16_t code);

 private:
  struct Client {
    std::shared_ptr<StreamSubscriber> subscriber;
    api::FleetView view;
    bool events_only = false;
  };

  std::mutex mutex_;
  std::vector<Client> clients_;
  api::FleetTick last_tick_;
};

}  // namespace ddrive::server
