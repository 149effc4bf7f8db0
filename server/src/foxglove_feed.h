// One session's messages for its Foxglove subscribers: a stream client of the session (it
// hears exactly the frames, states and configs the session streams) that turns each frame
// into the payloads of run_mcap.h's channels, once, and queues them to every subscription of
// each channel. Payloads are made only for channels someone subscribes to.
#pragma once

#include <array>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "ddrive/api/run_mcap.h"
#include "foxglove_client.h"
#include "stream_subscriber.h"

namespace ddrive::server {

class FoxgloveFeed final : public StreamSubscriber {
 public:
  // `config`: the session's config when the feed starts; `started`: whether its run has
  // frames already (no "run started" then).
  FoxgloveFeed(const RunConfig& config, bool started);

  // From the session, under its lock: frames, states and configs (api/stream_codec.h).
  void deliver(std::shared_ptr<const std::string> message, bool droppable) override;
  // The session closed (deleted, or the server stopping): the hub unadvertises its channels.
  void close(std::uint16_t code) override;

  // A client's subscription `subscription` to `topic`; a scene subscriber gets the current
  // scene at once (it changes only with the config).
  void add(const std::shared_ptr<FoxgloveClient>& client, std::uint32_t subscription,
           api::RunTopic topic);
  void remove(const FoxgloveClient* client, std::uint32_t subscription);
  void remove_client(const FoxgloveClient* client);

 private:
  struct Subscription {
    std::shared_ptr<FoxgloveClient> client;
    std::uint32_t id;
    api::RunTopic topic;
  };

  // All *_locked() run with mutex_ held.
  void publish_locked(api::RunTopic topic, std::uint64_t time_ns,
                      const std::shared_ptr<const std::string>& holder, std::string_view payload);
  void on_frame_locked(const std::shared_ptr<const std::string>& message);
  void on_state_locked(std::string_view message);
  void on_config_locked(std::string_view message);
  void log_locked(const api::RunEvent& event);
  void set_scene_locked(const RunConfig& config);

  std::mutex mutex_;
  std::vector<Subscription> subscriptions_;
  std::array<int, api::kRunTopicCount> subscribers_{};  // subscriptions of each topic
  std::shared_ptr<const std::string> scene_;            // SceneUpdate of the current config
  api::RunEventFinder events_;
  double last_t_ = 0.0;  // [s], of the last frame
};

}  // namespace ddrive::server
