// The Foxglove WebSocket side of the server (GET /foxglove): which channels exist (six a
// session, run_mcap.h's topics under /sessions/{id}/), the connected clients and their
// subscriptions, and one FoxgloveFeed a subscribed-to session. It hears sessions come and go
// as an events-only listener of the fleet hub: a created session is advertised to every
// client, a deleted one unadvertised.
//
// Locks: the hub's mutex is taken under the fleet hub's and the sessions' (their events reach
// it there), so nothing here calls into a session or the fleet with it held.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "ddrive/api/foxglove_protocol.h"
#include "foxglove_client.h"
#include "foxglove_feed.h"
#include "stream_subscriber.h"

namespace ddrive::server {

class SessionManager;

class FoxgloveHub final : public StreamSubscriber,
                          public std::enable_shared_from_this<FoxgloveHub> {
 public:
  explicit FoxgloveHub(SessionManager& sessions);

  // Listens to the fleet's events and learns the sessions there are. Call once.
  void start();

  // A new client: queues its serverInfo and the advertise of every channel.
  void add_client(const std::shared_ptr<FoxgloveClient>& client);
  void remove_client(const FoxgloveClient* client);
  // A client's text message: subscribe or unsubscribe; anything else, an unknown channel or
  // a subscription id in use gets a status message of level error, and nothing else changes.
  void on_client_message(const std::shared_ptr<FoxgloveClient>& client, std::string_view text);
  std::size_t client_count();

  // StreamSubscriber, of the fleet hub's events: created and deleted sessions.
  void deliver(std::shared_ptr<const std::string> message, bool droppable) override;
  // The server is stopping: every client is closed with `code`.
  void close(std::uint16_t code) override;

 private:
  struct SessionChannels {
    std::uint32_t first_channel = 0;  // its topics are first_channel + RunTopic
    std::shared_ptr<FoxgloveFeed> feed;
  };
  struct ClientState {
    std::shared_ptr<FoxgloveClient> client;
    std::map<std::uint32_t, std::uint32_t> subscriptions;  // subscription id -> channel id
  };
  struct ChannelOwner {
    std::string session;
    api::RunTopic topic;
  };

  // With mutex_ held.
  SessionChannels& register_locked(const std::string& session);
  void channels_of_locked(const std::string& session, const SessionChannels& entry,
                          std::vector<api::foxglove::ChannelInfo>& out) const;
  void send_status(const std::shared_ptr<FoxgloveClient>& client, std::string_view message);
  void on_created(const std::string& session);
  void on_deleted(const std::string& session);
  void subscribe(const std::shared_ptr<FoxgloveClient>& client,
                 const api::foxglove::ClientMessage& message);
  void unsubscribe(const std::shared_ptr<FoxgloveClient>& client,
                   const api::foxglove::ClientMessage& message);

  SessionManager& sessions_;
  const std::string server_session_;  // serverInfo's sessionId: this process's start

  std::mutex mutex_;
  std::map<std::string, SessionChannels> by_session_;
  std::unordered_map<std::uint32_t, ChannelOwner> channels_;
  std::vector<ClientState> clients_;
  std::uint32_t next_channel_ = 1;
};

}  // namespace ddrive::server
