// A registry without an event loop for handler tests and the fuzzer: "start" runs the whole
// simulation at once, so a started session is finished when the call returns.
#pragma once

#include <cmath>
#include <map>
#include <memory>
#include <string>

#include "ddrive/api/config_json.h"
#include "ddrive/api/frame_codec.h"
#include "ddrive/api/json_input.h"
#include "ddrive/api/problem.h"
#include "ddrive/api/registry.h"
#include "ddrive/core/simulation.h"

namespace ddrive::api::testing {

class FakeRegistry final : public SessionRegistry {
 public:
  std::size_t max_sessions = 8;
  long max_steps = 400000;

  SessionSnapshot create(const RunConfig& config) override {
    if (sessions_.size() >= max_sessions) throw ApiError(429, "too many sessions");
    check_steps(config);
    const std::string id = "s" + std::to_string(++next_);
    sessions_[id].config = config;
    return snapshot(id, true);
  }
  std::vector<SessionSnapshot> list() override {
    std::vector<SessionSnapshot> out;
    for (const auto& [id, session] : sessions_) out.push_back(snapshot(id, false));
    return out;
  }
  SessionSnapshot get(std::string_view id, bool with_metrics) override {
    return snapshot(require(id), with_metrics);
  }
  SessionSnapshot patch(std::string_view id, const nlohmann::json& patch) override {
    Entry& entry = sessions_.at(require(id));
    if (entry.state != SessionState::kCreated) throw ApiError(409, "not created");
    RunConfig next = patch_config(entry.config, patch);
    check_steps(next);
    entry.config = next;
    return snapshot(std::string(id), true);
  }
  void remove(std::string_view id) override { sessions_.erase(require(id)); }
  SessionSnapshot control(std::string_view id, Command command, Rate rate) override {
    const std::string key = require(id);
    Entry& entry = sessions_.at(key);
    switch (command) {
      case Command::kStart: {
        if (estop_) throw ApiError(409, "estop");
        if (entry.state != SessionState::kCreated) throw ApiError(409, "not created");
        Simulation simulation(entry.config);
        entry.frames = run_to_end(simulation);
        entry.metrics = simulation.metrics();
        entry.state = SessionState::kFinished;
        entry.rate = rate;
        break;
      }
      case Command::kPause:
        throw ApiError(409, "not running");
      case Command::kStop:
        if (is_terminal(entry.state)) throw ApiError(409, "ended");
        entry.state = SessionState::kStopped;
        break;
      case Command::kReset:
        entry.frames.clear();
        entry.state = SessionState::kCreated;
        break;
    }
    return snapshot(key, false);
  }
  SessionSnapshot bind(std::string_view id, const std::optional<std::string>& robot) override {
    const std::string key = require(id);
    if (robot) throw ApiError(422, "no such robot connected", "/robot");
    return snapshot(key, false);
  }
  std::vector<Frame> frames(std::string_view id, long from, long to) override {
    const auto& frames = sessions_.at(require(id)).frames;
    std::vector<Frame> out;
    for (const Frame& frame : frames) {
      if (frame.step >= from && frame.step < to) out.push_back(frame);
    }
    return out;
  }
  std::size_t size() override { return sessions_.size(); }
  bool estop_engaged() override { return estop_; }
  int set_estop(bool engaged) override {
    estop_ = engaged;
    return 0;
  }

 private:
  struct Entry {
    RunConfig config;
    SessionState state = SessionState::kCreated;
    Rate rate;
    std::vector<Frame> frames;
    RunMetrics metrics;
  };

  void check_steps(const RunConfig& config) const {
    if (std::round(config.duration / config.dt) > static_cast<double>(max_steps)) {
      throw ApiError(422, "too many steps", "/duration");
    }
  }

  std::string require(std::string_view id) {
    const std::string key(id);
    if (!sessions_.contains(key)) throw ApiError(404, "no such session");
    return key;
  }

  SessionSnapshot snapshot(const std::string& id, bool with_metrics) {
    const Entry& entry = sessions_.at(id);
    SessionSnapshot out;
    out.id = id;
    out.state = entry.state;
    out.rate = entry.rate;
    out.mode = entry.config.mode;
    out.step = static_cast<long>(entry.frames.size());
    out.config_json = std::make_shared<const std::string>(dump(encode_config(entry.config)));
    if (!entry.frames.empty()) {
      std::string frame;
      append_frame_json(frame, entry.frames.back());
      auto holder = std::make_shared<const std::string>(std::move(frame));
      out.frame_json = *holder;
      out.frame_holder = std::move(holder);
    }
    if (with_metrics)
      out.metrics_json = std::make_shared<const std::string>(dump(metrics_to_json(entry.metrics)));
    return out;
  }

  std::map<std::string, Entry> sessions_;
  long next_ = 0;
  bool estop_ = false;
};

}  // namespace ddrive::api::testing
