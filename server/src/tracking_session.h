// One tracking session: a controller, its plant, the recorded frames, the run loop and the
// stream clients. The run loop is a steady timer at Ts / rate on the session's context (one
// thread); REST handlers and the run loop meet under the session's mutex, so every public method is
// thread-safe and a request sees the session either before or after a step, never inside one.
#pragma once

#include <atomic>
#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "ddrive/api/registry.h"
#include "ddrive/core/controller.h"
#include "ddrive/core/twin.h"
#include "ddrive/server/plant.h"
#include "ddrive/server/run_sink.h"
#include "session_observer.h"
#include "stream_subscriber.h"

namespace ddrive::server {

// What the session reports to its owner (the session manager): state changes for the fleet
// stream and step counts for /metrics. Called with the session's lock held: must not call
// back into the session.
class SessionEvents {
 public:
  virtual ~SessionEvents() = default;
  // The session `id` entered `state`; `state_message` is its state message for the streams;
  // `ended` the run, when `state` ends it (else null).
  virtual void on_state_change(std::string_view id, api::SessionState state,
                               const std::shared_ptr<const std::string>& state_message,
                               std::shared_ptr<const EndedRun> ended) = 0;
  virtual void on_steps(long count) = 0;
};

class TrackingSession : public std::enable_shared_from_this<TrackingSession> {
 public:
  // @throws ConfigError for a config the controller rejects.
  // With a `sink`, each run is recorded as it goes and the session keeps at least its last
  // `window_steps` frames in memory (those not yet on disk too); older frames are read back
  // from the record. Without one (or with window_steps 0) it keeps every frame.
  // `phase` in [0, 1): where in each period (Ts / rate) the run loop steps, as a fraction of
  // the period from the steady clock's epoch. Sessions given spread phases step spread over
  // the period instead of in one burst (SessionManager hands them out).
  TrackingSession(boost::asio::io_context& io, std::string id, const RunConfig& config,
                  std::unique_ptr<Plant> plant, SessionEvents& events, long max_steps,
                  RunSink* sink = nullptr, long window_steps = 0, double phase = 0.0);

  const std::string& id() const { return id_; }
  // The context the run loop runs on: a stream client does best on the same one.
  boost::asio::io_context& context() const { return io_; }
  // The executor the run loop runs on. A plain stream client's socket uses it too, so a frame
  // reaches the client's write queue inline (dispatch) instead of as a posted handler.
  boost::asio::io_context::executor_type executor() const { return executor_; }

  api::SessionSnapshot snapshot(bool with_metrics);
  RunConfig config();
  // @throws ApiError 409 in a state that allows no patch; ConfigError for a bad patch.
  api::SessionSnapshot patch(const nlohmann::json& patch);
  // @throws ApiError 409 for a command the state does not allow (or a start under e-stop).
  api::SessionSnapshot control(api::Command command, api::Rate rate, bool estop_engaged);
  // Replaces the plant (a robot binding); only while created. @throws ApiError 409.
  api::SessionSnapshot bind(std::unique_ptr<Plant> plant);
  // Frames with from <= step < to: the window's from memory, older ones from the record.
  // @throws std::exception when the record cannot be read.
  std::vector<Frame> frames(long from, long to);
  // Frames held in memory (the window), for tests and /metrics.
  long frames_in_memory();
  // When the run loop takes its next step (at a rate other than "max"; while running).
  std::chrono::steady_clock::time_point next_step_at();

  // Adds a stream client and queues its hello (config and every frame so far) atomically
  // with respect to steps: the client sees every step exactly once.
  void subscribe(const std::shared_ptr<StreamSubscriber>& subscriber);
  void unsubscribe(const StreamSubscriber* subscriber);

  // Stops a created, running or paused session (e-stop); returns whether it did.
  bool emergency_stop();
  // Stops the run and closes every stream with `close_code` (after a "deleted" message when
  // `deleted`). The session does nothing afterwards.
  void shutdown(std::uint16_t close_code, bool deleted);

 private:
  using Clock = std::chrono::steady_clock;

  // All *_locked() run with mutex_ held.
  api::SessionSnapshot snapshot_locked(bool with_metrics);
  void set_state_locked(api::SessionState state);
  void end_run_locked(api::SessionState state);
  // Ends the run as faulted, keeping `reason` for the snapshot, state message and metrics.
  void fault_locked(std::string reason);
  void rebuild_locked();          // new controller and plant state for config_, no frames
  void set_config_json_locked();  // config_json_ and feasibility_json_ for config_
  void step_locked();
  // The robot's twin for config_ and plant_, or none.
  void rebuild_twin_locked();
  // The controller's metrics, with the twin's figures.
  RunMetrics run_metrics_locked() const;
  long steps_locked() const { return first_step_ + static_cast<long>(frames_.size()); }
  // Forgets the frames beyond the window that the record holds.
  void trim_locked();
  void begin_tape_locked();
  void end_tape_locked(std::string_view state, bool server_stopped);
  void start_loop_locked();
  void broadcast_locked(const std::shared_ptr<const std::string>& message, bool droppable);
  std::shared_ptr<const std::string> hello_locked();
  std::shared_ptr<const std::string> metrics_locked();
  Clock::duration period_locked() const;
  // The deadline of the step `next` steps after the anchor's.
  Clock::time_point deadline_locked(long next) const;

  // On the session's context (its one thread). A step never waits for the session's lock:
  // while another thread holds it, waiting would stall every session of the thread, and
  // the holder may be a thread the scheduler has set aside (the fleet summary's, at nice 10,
  // preempted inside a snapshot). The step tries again instead (retry_busy).
  void run(std::uint64_t generation);
  void on_timer(std::uint64_t generation);
  void retry_busy(std::uint64_t generation);

  boost::asio::io_context& io_;
  // The context's own executor, no strand: IoPool runs each context on one thread, which
  // serializes the session's handlers as a strand would, without a strand's queue, lock and
  // second scheduling of every completion.
  boost::asio::io_context::executor_type executor_;
  boost::asio::steady_timer timer_;  // the context's thread only
  const std::string id_;
  SessionEvents& events_;
  const long max_steps_;
  const double phase_;  // of the period, [0, 1)

  std::mutex mutex_;
  RunConfig config_;
  std::shared_ptr<const std::string> config_json_;
  std::shared_ptr<const std::string> feasibility_json_;  // of config_, made with config_json_
  std::unique_ptr<Controller> controller_;
  std::unique_ptr<Plant> plant_;
  // A robot-bound session's twin when config_.twin asks for one (core/twin.h), else null.
  std::unique_ptr<Twin> twin_;
  // A deque, not a vector: a vector doubling copies the whole history in one step, and the
  // sessions started together all double at the same step (a lateness spike at step 512).
  // Its blocks stay small (two frames): with blocks of 128 frames the sessions started
  // together allocate theirs at the same step too (p99 at 2,000 sessions 28-31 ms against
  // 8-14 ms, measured).
  std::deque<Frame> frames_;
  long first_step_ = 0;  // the step of frames_.front(): those before are in the record only
  RunSink* const sink_;
  const long window_steps_;
  std::shared_ptr<RunTape> tape_;  // the run's record, from its first start until a reset
  std::shared_ptr<const std::string> latest_;  // {"type":"frame","frame":{...}}
  std::shared_ptr<const std::string> metrics_;
  long metrics_step_ = -1;         // frames_.size() when metrics_ was made
  long saturated_steps_ = 0;       // frames with a capped wheel command
  std::uint32_t recent_bits_ = 0;  // their flags over the last kRecentSteps frames, newest in bit 0
  // What faulted the run (the plant's fault or the controller's); cleared by a rebuild. The
  // controller knows nothing of the plant's faults, so the session holds their reason.
  std::optional<std::string> fault_;
  api::SessionState state_ = api::SessionState::kCreated;
  api::Rate rate_;
  // Bumps on every start, pause, stop, reset: old timers quit. Changed under mutex_; read
  // without it only by retry_busy().
  std::atomic<std::uint64_t> generation_{0};
  int busy_retries_ = 0;  // the context's thread only: tries in a row that found the lock held
  Clock::time_point anchor_time_;
  long anchor_step_ = 0;
  bool closed_ = false;
  std::vector<std::shared_ptr<StreamSubscriber>> subscribers_;
};

}  // namespace ddrive::server
