// The session registry: creates, finds and removes tracking sessions, runs the fleet stream's
// 5 Hz summary, and holds the hooks a robot bridge plugs into.
//
// Extension points (see also ddrive/server/plant.h):
//   - set_plant_factory(): how "POST /api/v1/sessions/{id}/bind {"robot": ID}" turns a robot
//     id into a Plant; without a factory every robot id is unknown (422 at /robot).
//   - set_estop() / estop_engaged(): the stop-all latch; engaging stops every active session
//     and refuses starts until released (REST: /api/v1/estop).
//   - publish_event(): a {"type":"event","event":NAME,...} message on the fleet stream.
#pragma once

#include <atomic>
#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "ddrive/api/registry.h"
#include "fleet_hub.h"
#include "server_config.h"
#include "session_observer.h"
#include "sharded_counter.h"
#include "tracking_session.h"

namespace ddrive::server {

// Makes the plant for a robot id, or null when no such robot is connected.
using PlantFactory =
    std::function<std::unique_ptr<Plant>(std::string_view robot_id, const RunConfig& config)>;

class SessionManager final : public api::SessionRegistry, public SessionEvents {
 public:
  SessionManager(boost::asio::io_context& io, const Limits& limits);
  ~SessionManager() override;

  // api::SessionRegistry
  api::SessionSnapshot create(const RunConfig& config) override;
  std::vector<api::SessionSnapshot> list() override;
  api::SessionSnapshot get(std::string_view id, bool with_metrics) override;
  api::SessionSnapshot patch(std::string_view id, const nlohmann::json& patch) override;
  void remove(std::string_view id) override;
  api::SessionSnapshot control(std::string_view id, api::Command command, api::Rate rate) override;
  api::SessionSnapshot bind(std::string_view id, const std::optional<std::string>& robot) override;
  std::vector<Frame> frames(std::string_view id, long from, long to) override;
  std::size_t size() override;
  bool estop_engaged() override { return estop_.load(); }
  int set_estop(bool engaged) override;

  // The session, or null.
  std::shared_ptr<TrackingSession> find(std::string_view id);

  void set_plant_factory(PlantFactory factory);
  // An in-process listener of runs ending and of the stop-all latch (the robot service).
  // Set before start().
  void set_observer(std::shared_ptr<SessionObserver> observer) { observer_ = std::move(observer); }
  // Where new sessions record their runs as they go (the run recorder); set before start().
  // Without one, a session keeps its whole run in memory.
  void set_run_sink(RunSink* sink) { run_sink_ = sink; }
  // Where new sessions run (e.g. IoPool::next); without it, on the constructor's context.
  void set_context_source(std::function<boost::asio::io_context&()> source);
  void publish_event(std::string_view event, const nlohmann::json& fields);
  FleetHub& fleet() { return fleet_; }
  // The fleet summary in `view`: {"type":"fleet","tick",...,"sessions":[...],"estop":bool}, or
  // the map view's {"type":"fleet_map",...} (api/stream_codec.h), with the latest tick.
  std::shared_ptr<const std::string> fleet_message(api::FleetView view);
  // Adds a fleet stream client of `view`: its first message is the fleet now, with the latest
  // tick's number and time, and its summaries from the next tick on are numbered one more
  // each (FleetHub::subscribe).
  void subscribe_fleet(const std::shared_ptr<StreamSubscriber>& subscriber, api::FleetView view);

  // Starts the 5 Hz fleet tick on a thread of its own, below the I/O threads' priority: a
  // summary of thousands of sessions (their snapshots, 0.5 to 2 MB of text) never holds up an
  // I/O thread's timers and sockets, and on a busy machine it waits for them, not they for it.
  // Tick k is scheduled at the next whole millisecond of the system clock plus k * 200 ms (on
  // the steady clock from there), each made however late, so each summary carries its exact
  // scheduled time (api::FleetTick).
  void start();
  // Whether the calling thread is the fleet tick's (for tests).
  bool on_fleet_thread() const { return std::this_thread::get_id() == fleet_thread_.get_id(); }
  // Stops every session and closes every stream with `close_code`; the tick ends.
  void shutdown(std::uint16_t close_code);

  // The timer phase of the k-th session created, in [0, 1) of its period: k times the golden
  // ratio's fraction, modulo 1. The first n sessions get phases whose gaps are below
  // golden^2 / n = 2.62 / n (the three-gap theorem), so a fleet created at once steps spread
  // evenly over the period whatever its size.
  static double phase_of(std::uint64_t k);

  long steps_total() const { return steps_total_.total(); }
  double steps_per_second() const { return steps_per_second_.load(); }

 private:
  void on_state_change(std::string_view id, api::SessionState state,
                       const std::shared_ptr<const std::string>& state_message,
                       std::shared_ptr<const EndedRun> ended) override;
  void on_steps(long count) override { steps_total_.add(count); }
  std::shared_ptr<TrackingSession> require(std::string_view id);
  void tick();

  boost::asio::io_context& io_;
  const Limits limits_;
  boost::asio::io_context fleet_io_{1};  // the fleet tick's, run by fleet_thread_
  boost::asio::executor_work_guard<boost::asio::io_context::executor_type> fleet_work_;
  boost::asio::steady_timer fleet_timer_;  // fleet_thread_ only
  FleetHub fleet_;

  std::mutex mutex_;
  std::vector<std::shared_ptr<TrackingSession>> sessions_;  // creation order
  // Transparent, so a lookup by string_view does not build a string.
  struct IdHash {
    using is_transparent = void;
    std::size_t operator()(std::string_view id) const { return std::hash<std::string_view>{}(id); }
  };
  std::unordered_map<std::string, std::shared_ptr<TrackingSession>, IdHash, std::equal_to<>> by_id_;
  std::mt19937_64 ids_;
  std::uint64_t created_ = 0;  // sessions created so far: the next one's phase
  PlantFactory plant_factory_;
  std::shared_ptr<SessionObserver> observer_;
  RunSink* run_sink_ = nullptr;
  std::function<boost::asio::io_context&()> context_source_;
  bool stopped_ = false;

  std::atomic<bool> estop_{false};
  ShardedCounter steps_total_;
  std::atomic<double> steps_per_second_{0.0};
  long last_steps_ = 0;
  std::uint64_t ticks_ = 0;   // fleet ticks made (fleet_thread_ only)
  std::int64_t epoch_ = 0;    // [ms since the Unix epoch] tick 0's time, set by start()
  std::thread fleet_thread_;  // last: joined before the members it uses go
};

}  // namespace ddrive::server
