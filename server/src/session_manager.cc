#include "session_manager.h"

#include <boost/asio/post.hpp>
#include <cmath>
#include <cstdio>

#include "ddrive/api/config_json.h"
#include "ddrive/api/json_input.h"
#include "ddrive/api/problem.h"
#include "ddrive/api/stream_codec.h"
#include "ddrive/threads/priority.h"
#include "model_plant.h"

namespace ddrive::server {
namespace {

namespace asio = boost::asio;
using api::ApiError;

constexpr auto kFleetPeriod = std::chrono::milliseconds(200);  // 5 Hz

std::shared_ptr<const std::string> encode_fleet(const std::vector<api::SessionSnapshot>& sessions,
                                                bool estop, api::FleetView view,
                                                const api::FleetTick& tick) {
  std::string message;
  if (view == api::FleetView::kMap) {
    message.reserve(256 + sessions.size() * 128);
    api::append_fleet_map_message(message, sessions, estop, tick);
  } else {
    message.reserve(96 + sessions.size() * 900);
    api::append_fleet_message(message, sessions, estop, tick);
  }
  return std::make_shared<const std::string>(std::move(message));
}

}  // namespace

SessionManager::SessionManager(asio::io_context& io, const Limits& limits)
    : io_(io),
      limits_(limits),
      fleet_work_(asio::make_work_guard(fleet_io_)),
      fleet_timer_(fleet_io_),
      ids_(std::random_device{}()) {}

SessionManager::~SessionManager() {
  asio::post(fleet_io_, [this] { fleet_timer_.cancel(); });
  fleet_work_.reset();
  if (fleet_thread_.joinable()) fleet_thread_.join();
}

std::shared_ptr<TrackingSession> SessionManager::find(std::string_view id) {
  std::lock_guard lock(mutex_);
  const auto it = by_id_.find(id);
  return it == by_id_.end() ? nullptr : it->second;
}

std::shared_ptr<TrackingSession> SessionManager::require(std::string_view id) {
  auto session = find(id);
  if (!session) throw ApiError(404, "no such session");
  return session;
}

api::SessionSnapshot SessionManager::create(const RunConfig& config) {
  std::string id;
  double phase = 0.0;
  {
    std::lock_guard lock(mutex_);
    if (stopped_) throw ApiError(503, "the server is shutting down");
    if (sessions_.size() >= limits_.max_sessions) {
      ApiError error(429, "too many sessions (at most " + std::to_string(limits_.max_sessions) +
                              "): delete some first");
      error.retry_after = 1;
      throw error;
    }
    char buffer[17];
    do {
      std::snprintf(buffer, sizeof buffer, "%016llx", static_cast<unsigned long long>(ids_()));
      id = buffer;
    } while (by_id_.contains(id));
    phase = phase_of(created_++);
  }
  asio::io_context* context = &io_;
  {
    std::lock_guard lock(mutex_);
    if (context_source_) context = &context_source_();
  }
  // Built outside the registry's lock: a config the controller rejects throws here.
  // The window in steps of this config's dt, at least one step.
  const long window_steps =
      std::max(1L, std::lround(limits_.history_window / std::max(config.dt, 1e-6)));
  auto session = std::make_shared<TrackingSession>(
      *context, id, config, std::make_unique<ModelPlant>(config), *this, limits_.max_session_steps,
      run_sink_, window_steps, phase);
  api::SessionSnapshot snapshot = session->snapshot(true);
  {
    std::lock_guard lock(mutex_);
    if (sessions_.size() >= limits_.max_sessions) {
      ApiError error(429, "too many sessions");
      error.retry_after = 1;
      throw error;
    }
    sessions_.push_back(session);
    by_id_.emplace(id, session);
  }
  std::string message;
  api::append_created_message(message, snapshot);
  fleet_.broadcast(std::make_shared<const std::string>(std::move(message)), false);
  return snapshot;
}

double SessionManager::phase_of(std::uint64_t k) {
  // 1 / golden ratio in 0.64 fixed point: k times it wraps modulo 2^64 exactly, so the
  // phase of the billionth session is as exact as the first's.
  constexpr std::uint64_t kInverseGolden = 0x9E3779B97F4A7C15ULL;
  // Its top 53 bits: a double's mantissa, so the phase stays below 1.
  return static_cast<double>((k * kInverseGolden) >> 11) * 0x1p-53;
}

std::vector<api::SessionSnapshot> SessionManager::list() {
  std::vector<std::shared_ptr<TrackingSession>> sessions;
  {
    std::lock_guard lock(mutex_);
    sessions = sessions_;
  }
  std::vector<api::SessionSnapshot> out;
  out.reserve(sessions.size());
  for (const auto& session : sessions) out.push_back(session->snapshot(false));
  return out;
}

api::SessionSnapshot SessionManager::get(std::string_view id, bool with_metrics) {
  return require(id)->snapshot(with_metrics);
}

api::SessionSnapshot SessionManager::patch(std::string_view id, const nlohmann::json& patch) {
  return require(id)->patch(patch);
}

void SessionManager::remove(std::string_view id) {
  std::shared_ptr<TrackingSession> session;
  {
    std::lock_guard lock(mutex_);
    const auto it = by_id_.find(id);
    if (it == by_id_.end()) throw ApiError(404, "no such session");
    session = it->second;
    by_id_.erase(it);
    std::erase(sessions_, session);
  }
  session->shutdown(1000, true);
  std::string message;
  api::append_deleted_message(message, session->id());
  fleet_.broadcast(std::make_shared<const std::string>(std::move(message)), false);
}

api::SessionSnapshot SessionManager::control(std::string_view id, api::Command command,
                                             api::Rate rate) {
  return require(id)->control(command, rate, estop_.load());
}

api::SessionSnapshot SessionManager::bind(std::string_view id,
                                          const std::optional<std::string>& robot) {
  const auto session = require(id);
  if (session->snapshot(false).state != api::SessionState::kCreated) {
    throw ApiError(409, "a session can be bound only while created");
  }
  const RunConfig config = session->config();
  std::unique_ptr<Plant> plant;
  if (robot) {
    PlantFactory factory;
    {
      std::lock_guard lock(mutex_);
      factory = plant_factory_;
    }
    if (factory) plant = factory(*robot, config);
    if (!plant) throw ApiError(422, "no such robot connected", "/robot");
    // The robot's motor map becomes the config's (409 unless created, like the bind).
    if (const auto patch = plant->config_patch()) session->patch(*patch);
    // The robot's identified model becomes the controller's belief when the config has none
    // ("model": "robot", resolved to its numbers); without an identification, the report's law.
    if (!session->config().control.model) {
      if (const std::optional<ControlModel> model = api::identified_control_model(*robot)) {
        session->patch(
            {{"control",
              {{"model", {{"motor_lag", model->motor_lag}, {"latency", model->latency}}}}}});
      }
    }
  } else {
    plant = std::make_unique<ModelPlant>(config);
  }
  return session->bind(std::move(plant));
}

std::vector<Frame> SessionManager::frames(std::string_view id, long from, long to) {
  return require(id)->frames(from, to);
}

std::size_t SessionManager::size() {
  std::lock_guard lock(mutex_);
  return sessions_.size();
}

int SessionManager::set_estop(bool engaged) {
  const bool was = estop_.exchange(engaged);
  int stopped = 0;
  if (engaged) {
    std::vector<std::shared_ptr<TrackingSession>> sessions;
    {
      std::lock_guard lock(mutex_);
      sessions = sessions_;
    }
    for (const auto& session : sessions) stopped += session->emergency_stop() ? 1 : 0;
  }
  if (was != engaged) {
    std::string message;
    api::append_estop_message(message, engaged);
    fleet_.broadcast(std::make_shared<const std::string>(std::move(message)), false);
    if (observer_) observer_->on_estop_changed(engaged);
  }
  return stopped;
}

void SessionManager::set_plant_factory(PlantFactory factory) {
  std::lock_guard lock(mutex_);
  plant_factory_ = std::move(factory);
}

void SessionManager::set_context_source(std::function<asio::io_context&()> source) {
  std::lock_guard lock(mutex_);
  context_source_ = std::move(source);
}

void SessionManager::publish_event(std::string_view event, const nlohmann::json& fields) {
  std::string message;
  api::append_event_message(message, event, fields);
  fleet_.broadcast(std::make_shared<const std::string>(std::move(message)), false);
}

std::shared_ptr<const std::string> SessionManager::fleet_message(api::FleetView view) {
  return encode_fleet(list(), estop_.load(), view, fleet_.last_tick());
}

void SessionManager::subscribe_fleet(const std::shared_ptr<StreamSubscriber>& subscriber,
                                     api::FleetView view) {
  // Made again only when a tick passed while it was made: rare, as a tick comes every 200 ms
  // and a message is made in a few. This runs on an I/O thread, so a machine too busy to make
  // one within a period gets a third try at most, then the client all the same (a gap before
  // its first summary) rather than an I/O thread held for as long as the load lasts.
  constexpr int kTries = 3;
  for (int attempt = 1;; ++attempt) {
    const api::FleetTick latest = fleet_.last_tick();
    if (fleet_.subscribe(subscriber, view, encode_fleet(list(), estop_.load(), view, latest),
                         latest.number, attempt == kTries)) {
      return;
    }
  }
}

void SessionManager::on_state_change(std::string_view, api::SessionState,
                                     const std::shared_ptr<const std::string>& state_message,
                                     std::shared_ptr<const EndedRun> ended) {
  fleet_.broadcast(state_message, false);
  if (observer_ && ended) observer_->on_run_ended(std::move(ended));
}

void SessionManager::start() {
  if (fleet_thread_.joinable()) return;
  // Tick 0 at the next whole millisecond of the system clock, so that tick k's time is a
  // whole number of milliseconds, epoch_ + k * 200, and is when the steady timer fires. Set
  // here, before start() returns: a client added from then on gets tick 0's time.
  const auto system_now = std::chrono::system_clock::now();
  const auto steady_now = std::chrono::steady_clock::now();
  const auto epoch = std::chrono::ceil<std::chrono::milliseconds>(system_now);
  epoch_ = epoch.time_since_epoch().count();
  fleet_.broadcast_summary({0, epoch_}, nullptr, nullptr);
  const auto first =
      steady_now +
      std::chrono::duration_cast<std::chrono::steady_clock::duration>(epoch - system_now) +
      kFleetPeriod;
  asio::post(fleet_io_, [this, first] {
    fleet_timer_.expires_at(first);
    fleet_timer_.async_wait([this](const boost::system::error_code& ec) {
      if (!ec) tick();
    });
  });
  fleet_thread_ = std::thread([this] {
    // Niced: about a tenth of an I/O thread's weight when both want a core. Not allowed (a
    // sandbox): the tick still runs, at the I/O threads' priority.
    static_cast<void>(threads::lower_this_threads_priority());
    fleet_io_.run();
  });
}

void SessionManager::tick() {
  {
    std::lock_guard lock(mutex_);
    if (stopped_) return;
  }
  ++ticks_;
  const api::FleetTick made{ticks_,
                            epoch_ + static_cast<std::int64_t>(ticks_) * kFleetPeriod.count()};
  if (ticks_ % 5 == 0) {  // once a second
    const long steps = steps_total_.total();
    steps_per_second_.store(static_cast<double>(steps - last_steps_));
    last_steps_ = steps;
  }
  // Each view is made only when a client watches it, from one snapshot of the sessions; the
  // tick is counted whether or not.
  std::shared_ptr<const std::string> full;
  std::shared_ptr<const std::string> map;
  if (!fleet_.empty()) {
    const std::vector<api::SessionSnapshot> sessions = list();
    const bool estop = estop_.load();
    if (fleet_.watched(api::FleetView::kFull))
      full = encode_fleet(sessions, estop, api::FleetView::kFull, made);
    if (fleet_.watched(api::FleetView::kMap))
      map = encode_fleet(sessions, estop, api::FleetView::kMap, made);
  }
  fleet_.broadcast_summary(made, full, map);
  fleet_timer_.expires_at(fleet_timer_.expiry() + kFleetPeriod);
  fleet_timer_.async_wait([this](const boost::system::error_code& ec) {
    if (!ec) tick();
  });
}

void SessionManager::shutdown(std::uint16_t close_code) {
  std::vector<std::shared_ptr<TrackingSession>> sessions;
  {
    std::lock_guard lock(mutex_);
    stopped_ = true;
    sessions = sessions_;
  }
  for (const auto& session : sessions) session->shutdown(close_code, false);
  fleet_.close_all(close_code);
  asio::post(fleet_io_, [this] { fleet_timer_.cancel(); });
}

}  // namespace ddrive::server
