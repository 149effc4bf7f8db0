#include "foxglove_feed.h"

#include <algorithm>

#include "ddrive/api/config_json.h"
#include "ddrive/api/frame_codec.h"
#include "ddrive/api/json_input.h"
#include "ddrive/api/stream_codec.h"

namespace ddrive::server {
namespace {

using api::RunTopic;

std::size_t index_of(RunTopic topic) { return static_cast<std::size_t>(topic); }

StopReason stop_reason_from(std::string_view name) {
  if (name == "duration") return StopReason::kDuration;
  if (name == "reached") return StopReason::kReached;
  if (name == "fault") return StopReason::kFault;
  return StopReason::kNone;
}

// A string member, or empty when absent or not a string (null).
std::string string_member(const nlohmann::json& object, const char* key) {
  const auto it = object.find(key);
  return it != object.end() && it->is_string() ? it->get<std::string>() : std::string();
}

}  // namespace

FoxgloveFeed::FoxgloveFeed(const RunConfig& config, bool started) : events_(started) {
  set_scene_locked(config);
}

void FoxgloveFeed::set_scene_locked(const RunConfig& config) {
  auto scene = std::make_shared<std::string>();
  api::append_scene_update(*scene, config, last_t_);
  scene_ = std::move(scene);
}

void FoxgloveFeed::deliver(std::shared_ptr<const std::string> message, bool /*droppable*/) {
  const std::string_view text = *message;
  std::lock_guard lock(mutex_);
  // The frames are the many: tell them by their first bytes, as append_frame_message writes
  // them, and make nothing for a feed no one subscribes to.
  if (text.starts_with(R"({"type":"frame")")) {
    if (!subscriptions_.empty()) on_frame_locked(message);
  } else if (text.starts_with(R"({"type":"state")")) {
    on_state_locked(text);
  } else if (text.starts_with(R"({"type":"config")")) {
    on_config_locked(text);
  }
}

void FoxgloveFeed::close(std::uint16_t /*code*/) {}

void FoxgloveFeed::publish_locked(RunTopic topic, std::uint64_t time_ns,
                                  const std::shared_ptr<const std::string>& holder,
                                  std::string_view payload) {
  for (const Subscription& s : subscriptions_) {
    if (s.topic == topic) s.client->send_data(s.id, time_ns, holder, payload);
  }
}

void FoxgloveFeed::on_frame_locked(const std::shared_ptr<const std::string>& message) {
  const std::string_view frame_json = api::frame_in_message(*message);
  const std::optional<Frame> frame = api::decode_frame_json(frame_json);
  if (!frame) return;  // the session wrote it: never, short of a codec bug
  last_t_ = frame->t;
  const std::uint64_t ns = api::run_time_ns(frame->t);
  const auto pose = [&](RunTopic topic, double x, double y, double theta) {
    if (subscribers_[index_of(topic)] == 0) return;
    auto payload = std::make_shared<std::string>();
    payload->reserve(256);
    api::append_pose_in_frame(*payload, frame->t, x, y, theta);
    std::shared_ptr<const std::string> holder = std::move(payload);
    publish_locked(topic, ns, holder, *holder);
  };
  pose(RunTopic::kPose, frame->x, frame->y, frame->theta);
  if (frame->true_pose) {
    pose(RunTopic::kPoseTrue, frame->true_pose->x, frame->true_pose->y, frame->true_pose->theta);
  }
  pose(RunTopic::kReference, frame->x_ref, frame->y_ref, frame->theta_ref);
  // The frame's own JSON, shared with the session's stream message: no copy.
  if (subscribers_[index_of(RunTopic::kFrame)] > 0) {
    publish_locked(RunTopic::kFrame, ns, message, frame_json);
  }
  if (const std::optional<api::RunEvent> event = events_.on_frame(*frame)) log_locked(*event);
}

void FoxgloveFeed::log_locked(const api::RunEvent& event) {
  if (subscribers_[index_of(RunTopic::kLog)] == 0) return;
  auto payload = std::make_shared<std::string>();
  api::append_log(*payload, event.t, event.level, event.message);
  std::shared_ptr<const std::string> holder = std::move(payload);
  publish_locked(RunTopic::kLog, api::run_time_ns(event.t), holder, *holder);
}

void FoxgloveFeed::on_state_locked(std::string_view message) {
  const nlohmann::json state = nlohmann::json::parse(message, nullptr, false);
  if (!state.is_object()) return;
  const std::string name = string_member(state, "state");
  if (name == "created") {  // a reset: a new run begins with the next start
    events_ = api::RunEventFinder();
    last_t_ = 0.0;
    return;
  }
  api::RunEnd end;
  end.state = name;
  end.stop_reason = stop_reason_from(string_member(state, "stop_reason"));
  if (const std::string fault = string_member(state, "fault"); !fault.empty()) end.fault = fault;
  if (const std::optional<api::RunEvent> event = api::RunEventFinder::on_end(end, last_t_)) {
    log_locked(*event);
  }
}

void FoxgloveFeed::on_config_locked(std::string_view message) {
  const nlohmann::json document = nlohmann::json::parse(message, nullptr, false);
  if (!document.is_object() || !document.contains("config")) return;
  try {
    set_scene_locked(api::decode_config(document["config"]));
  } catch (const std::exception&) {
    return;  // the session's own config: never refused
  }
  if (subscribers_[index_of(RunTopic::kScene)] > 0) {
    publish_locked(RunTopic::kScene, api::run_time_ns(last_t_), scene_, *scene_);
  }
}

void FoxgloveFeed::add(const std::shared_ptr<FoxgloveClient>& client, std::uint32_t subscription,
                       RunTopic topic) {
  std::lock_guard lock(mutex_);
  subscriptions_.push_back({client, subscription, topic});
  ++subscribers_[index_of(topic)];
  if (topic == RunTopic::kScene) {
    client->send_data(subscription, api::run_time_ns(last_t_), scene_, *scene_);
  }
}

void FoxgloveFeed::remove(const FoxgloveClient* client, std::uint32_t subscription) {
  std::lock_guard lock(mutex_);
  std::erase_if(subscriptions_, [&](const Subscription& s) {
    if (s.client.get() != client || s.id != subscription) return false;
    --subscribers_[index_of(s.topic)];
    return true;
  });
}

void FoxgloveFeed::remove_client(const FoxgloveClient* client) {
  std::lock_guard lock(mutex_);
  std::erase_if(subscriptions_, [&](const Subscription& s) {
    if (s.client.get() != client) return false;
    --subscribers_[index_of(s.topic)];
    return true;
  });
}

}  // namespace ddrive::server
