#include "foxglove_hub.h"

#include <algorithm>
#include <chrono>

#include "ddrive/api/json_input.h"
#include "ddrive/api/problem.h"
#include "session_manager.h"

namespace ddrive::server {
namespace {

namespace foxglove = api::foxglove;
using api::RunTopic;

std::shared_ptr<const std::string> text(std::string message) {
  return std::make_shared<const std::string>(std::move(message));
}

std::string start_id() {
  const auto now = std::chrono::system_clock::now().time_since_epoch();
  return std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(now).count());
}

// The session id in a {"type":"created","session":{"id":...}} or {"type":"deleted","id":...}
// message; empty when there is none.
std::string session_id_in(std::string_view message, bool created) {
  const nlohmann::json document = nlohmann::json::parse(message, nullptr, false);
  if (!document.is_object()) return {};
  const nlohmann::json* holder = &document;
  if (created) {
    const auto it = document.find("session");
    if (it == document.end() || !it->is_object()) return {};
    holder = &*it;
  }
  const auto id = holder->find("id");
  return id != holder->end() && id->is_string() ? id->get<std::string>() : std::string();
}

}  // namespace

FoxgloveHub::FoxgloveHub(SessionManager& sessions)
    : sessions_(sessions), server_session_(start_id()) {}

void FoxgloveHub::start() {
  sessions_.fleet().subscribe_events(shared_from_this());
  for (const api::SessionSnapshot& session : sessions_.list()) on_created(session.id);
}

FoxgloveHub::SessionChannels& FoxgloveHub::register_locked(const std::string& session) {
  const auto [it, added] = by_session_.try_emplace(session);
  if (added) {
    it->second.first_channel = next_channel_;
    for (const api::RunTopicInfo& info : api::run_topics()) {
      channels_.emplace(next_channel_++, ChannelOwner{session, info.topic});
    }
  }
  return it->second;
}

void FoxgloveHub::channels_of_locked(const std::string& session, const SessionChannels& entry,
                                     std::vector<foxglove::ChannelInfo>& out) const {
  for (const api::RunTopicInfo& info : api::run_topics()) {
    out.push_back(
        {entry.first_channel + static_cast<std::uint32_t>(info.topic), session, info.topic});
  }
}

void FoxgloveHub::add_client(const std::shared_ptr<FoxgloveClient>& client) {
  std::string info;
  foxglove::append_server_info(info, "ddrive", server_session_);
  std::lock_guard lock(mutex_);
  std::vector<foxglove::ChannelInfo> channels;
  for (const auto& [session, entry] : by_session_) channels_of_locked(session, entry, channels);
  std::string advertise;
  foxglove::append_advertise(advertise, channels);
  client->send_text(text(std::move(info)));
  client->send_text(text(std::move(advertise)));  // always one, even with no channel
  clients_.push_back({client, {}});
}

void FoxgloveHub::remove_client(const FoxgloveClient* client) {
  std::vector<std::shared_ptr<FoxgloveFeed>> feeds;
  {
    std::lock_guard lock(mutex_);
    const auto it = std::find_if(clients_.begin(), clients_.end(), [client](const ClientState& c) {
      return c.client.get() == client;
    });
    if (it == clients_.end()) return;
    for (const auto& [subscription, channel] : it->subscriptions) {
      const auto owner = channels_.find(channel);
      if (owner == channels_.end()) continue;
      const auto entry = by_session_.find(owner->second.session);
      if (entry != by_session_.end() && entry->second.feed) feeds.push_back(entry->second.feed);
    }
    clients_.erase(it);
  }
  std::sort(feeds.begin(), feeds.end());
  feeds.erase(std::unique(feeds.begin(), feeds.end()), feeds.end());
  for (const auto& feed : feeds) feed->remove_client(client);
}

std::size_t FoxgloveHub::client_count() {
  std::lock_guard lock(mutex_);
  return clients_.size();
}

void FoxgloveHub::send_status(const std::shared_ptr<FoxgloveClient>& client,
                              std::string_view message) {
  std::string status;
  foxglove::append_status(status, foxglove::StatusLevel::kError, message);
  client->send_text(text(std::move(status)));
}

void FoxgloveHub::on_client_message(const std::shared_ptr<FoxgloveClient>& client,
                                    std::string_view message) {
  foxglove::ClientMessage parsed;
  try {
    parsed = foxglove::parse_client_message(message);
  } catch (...) {
    const api::Problem problem = api::problem_of(std::current_exception());
    send_status(client, problem.detail);
    return;
  }
  if (parsed.op == foxglove::ClientMessage::Op::kSubscribe) {
    subscribe(client, parsed);
  } else {
    unsubscribe(client, parsed);
  }
}

void FoxgloveHub::subscribe(const std::shared_ptr<FoxgloveClient>& client,
                            const foxglove::ClientMessage& message) {
  struct Pending {
    std::uint32_t subscription;
    std::string session;
    RunTopic topic;
    std::shared_ptr<FoxgloveFeed> feed;
  };
  std::vector<Pending> pending;
  std::vector<std::string> errors;
  {
    std::lock_guard lock(mutex_);
    const auto state = std::find_if(clients_.begin(), clients_.end(),
                                    [&](const ClientState& c) { return c.client == client; });
    if (state == clients_.end()) return;
    for (const auto& [subscription, channel] : message.subscriptions) {
      const auto owner = channels_.find(channel);
      if (owner == channels_.end()) {
        errors.push_back("unknown channel " + std::to_string(channel));
        continue;
      }
      if (!state->subscriptions.emplace(subscription, channel).second) {
        errors.push_back("subscription id " + std::to_string(subscription) + " is in use");
        continue;
      }
      pending.push_back({subscription, owner->second.session, owner->second.topic,
                         by_session_.at(owner->second.session).feed});
    }
  }
  // A session's feed starts with its first subscription, outside the hub's lock: subscribing
  // takes the session's.
  for (Pending& p : pending) {
    if (!p.feed) {
      const std::shared_ptr<TrackingSession> session = sessions_.find(p.session);
      if (!session) continue;  // deleted meanwhile: its unadvertise is on its way
      auto feed =
          std::make_shared<FoxgloveFeed>(session->config(), session->snapshot(false).step > 0);
      bool fresh = false;
      {
        std::lock_guard lock(mutex_);
        const auto entry = by_session_.find(p.session);
        if (entry == by_session_.end()) continue;
        if (!entry->second.feed) {
          entry->second.feed = feed;
          fresh = true;
        } else {
          feed = entry->second.feed;
        }
      }
      if (fresh) session->subscribe(feed);
      for (Pending& q : pending) {
        if (q.session == p.session && !q.feed) q.feed = feed;
      }
    }
    p.feed->add(client, p.subscription, p.topic);
  }
  for (const std::string& error : errors) send_status(client, error);
}

void FoxgloveHub::unsubscribe(const std::shared_ptr<FoxgloveClient>& client,
                              const foxglove::ClientMessage& message) {
  std::vector<std::pair<std::shared_ptr<FoxgloveFeed>, std::uint32_t>> removals;
  std::vector<std::string> errors;
  {
    std::lock_guard lock(mutex_);
    const auto state = std::find_if(clients_.begin(), clients_.end(),
                                    [&](const ClientState& c) { return c.client == client; });
    if (state == clients_.end()) return;
    for (const std::uint32_t subscription : message.unsubscriptions) {
      const auto it = state->subscriptions.find(subscription);
      if (it == state->subscriptions.end()) {
        errors.push_back("unknown subscription " + std::to_string(subscription));
        continue;
      }
      const auto owner = channels_.find(it->second);
      if (owner != channels_.end()) {
        const auto entry = by_session_.find(owner->second.session);
        if (entry != by_session_.end() && entry->second.feed) {
          removals.emplace_back(entry->second.feed, subscription);
        }
      }
      state->subscriptions.erase(it);
    }
  }
  for (const auto& [feed, subscription] : removals) feed->remove(client.get(), subscription);
  for (const std::string& error : errors) send_status(client, error);
}

void FoxgloveHub::deliver(std::shared_ptr<const std::string> message, bool /*droppable*/) {
  const std::string_view body = *message;
  if (body.starts_with(R"({"type":"created")")) {
    if (const std::string id = session_id_in(body, true); !id.empty()) on_created(id);
  } else if (body.starts_with(R"({"type":"deleted")")) {
    if (const std::string id = session_id_in(body, false); !id.empty()) on_deleted(id);
  }
}

void FoxgloveHub::on_created(const std::string& session) {
  std::lock_guard lock(mutex_);
  if (by_session_.contains(session)) return;
  const SessionChannels& entry = register_locked(session);
  std::vector<foxglove::ChannelInfo> channels;
  channels_of_locked(session, entry, channels);
  std::string advertise;
  foxglove::append_advertise(advertise, channels);
  const auto shared = text(std::move(advertise));
  for (const ClientState& c : clients_) c.client->send_text(shared);
}

void FoxgloveHub::on_deleted(const std::string& session) {
  std::lock_guard lock(mutex_);
  const auto entry = by_session_.find(session);
  if (entry == by_session_.end()) return;
  std::vector<std::uint32_t> ids;
  for (const api::RunTopicInfo& info : api::run_topics()) {
    const std::uint32_t id = entry->second.first_channel + static_cast<std::uint32_t>(info.topic);
    ids.push_back(id);
    channels_.erase(id);
  }
  by_session_.erase(entry);
  std::string unadvertise;
  foxglove::append_unadvertise(unadvertise, ids);
  const auto shared = text(std::move(unadvertise));
  for (ClientState& c : clients_) {
    std::erase_if(c.subscriptions, [&](const auto& s) {
      return std::find(ids.begin(), ids.end(), s.second) != ids.end();
    });
    c.client->send_text(shared);
  }
}

void FoxgloveHub::close(std::uint16_t code) {
  std::vector<std::shared_ptr<FoxgloveClient>> clients;
  {
    std::lock_guard lock(mutex_);
    for (const ClientState& c : clients_) clients.push_back(c.client);
  }
  for (const auto& client : clients) client->close(code);
}

}  // namespace ddrive::server
