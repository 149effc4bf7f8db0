#include "tracking_session.h"

#include <algorithm>
#include <bit>
#include <boost/asio/post.hpp>
#include <cmath>

#include "ddrive/api/config_json.h"
#include "ddrive/api/frame_codec.h"
#include "ddrive/api/handlers.h"
#include "ddrive/api/json_input.h"
#include "ddrive/api/problem.h"
#include "ddrive/api/stream_codec.h"
#include "ddrive/core/control_step.h"
#include "message_pool.h"

namespace ddrive::server {
namespace {

namespace asio = boost::asio;
using api::ApiError;
using api::SessionState;

// What Controller::update() met when faulted() turned true.
constexpr std::string_view kControllerFault = "the controller met a non-finite pose or command";
constexpr std::size_t kFrameMessageBytes = 800;  // a frame message: 480-770 characters
constexpr int kMaxBatch = 64;  // steps per turn at rate "max", so other sessions get theirs
// Timer deadlines at 1x..10x round up to this grid, so sessions' timers share wake-ups.
constexpr std::chrono::milliseconds kTimerGrid{2};
// How long a session at rate "max" waits for a backlogged recorder before stepping again.
constexpr std::chrono::milliseconds kRecordBackoff{2};
// How long a step whose session another thread holds waits before it tries again (after one
// try behind the handlers already ready on the thread): below the timer grid.
constexpr std::chrono::microseconds kBusyRetry{500};

// The session's plant as core's control step reads and drives it.
struct ControlledSessionPlant {
  Plant& plant;

  PlantReading reading() const {
    return PlantReading{plant.pose(), plant.true_pose(), plant.wheel_speeds()};
  }
  void apply(const Frame& frame, const RunConfig& config) { plant.apply(frame, config); }
};

void check_steps(const RunConfig& config, long max_steps) {
  const double steps = std::round(config.duration / config.dt);
  if (steps > static_cast<double>(max_steps)) {
    throw ApiError(422,
                   "duration / dt is above the server's limit of " + std::to_string(max_steps) +
                       " steps per session",
                   "/duration");
  }
}

}  // namespace

TrackingSession::TrackingSession(asio::io_context& io, std::string id, const RunConfig& config,
                                 std::unique_ptr<Plant> plant, SessionEvents& events,
                                 long max_steps, RunSink* sink, long window_steps, double phase)
    : io_(io),
      executor_(io.get_executor()),
      timer_(executor_),
      id_(std::move(id)),
      events_(events),
      max_steps_(max_steps),
      phase_(phase - std::floor(phase)),
      config_(config),
      plant_(std::move(plant)),
      sink_(sink),
      window_steps_(sink ? window_steps : 0) {
  check_steps(config_, max_steps_);
  set_config_json_locked();
  rebuild_locked();
}

void TrackingSession::set_config_json_locked() {
  config_json_ = std::make_shared<const std::string>(api::dump(api::encode_config(config_)));
  feasibility_json_ = std::make_shared<const std::string>(
      api::dump(api::feasibility_to_json(check_feasibility(config_))));
}

void TrackingSession::rebuild_locked() {
  controller_ = std::make_unique<Controller>(config_);
  plant_->reset(config_);
  rebuild_twin_locked();
  frames_.clear();
  frames_.shrink_to_fit();
  first_step_ = 0;
  tape_.reset();
  latest_.reset();
  metrics_.reset();
  metrics_step_ = -1;
  fault_.reset();
  saturated_steps_ = 0;
  recent_bits_ = 0;
}

void TrackingSession::rebuild_twin_locked() {
  twin_.reset();
  if (!config_.twin || !plant_->robot_id()) return;
  try {
    twin_ = std::make_unique<Twin>(Twin::plant_config(config_, plant_->identified_motor()),
                                   config_.twin->window);
  } catch (const ConfigError&) {  // an identified map the config rules refuse: no twin
  }
}

RunMetrics TrackingSession::run_metrics_locked() const {
  RunMetrics metrics = controller_->metrics();
  if (twin_ && twin_->steps() > 0) {
    metrics.twin_error_mean = twin_->error_mean();
    metrics.twin_error_max = twin_->error_max();
  }
  return metrics;
}

TrackingSession::Clock::duration TrackingSession::period_locked() const {
  const double seconds = config_.dt / static_cast<double>(std::max(rate_.factor, 1));
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
}

std::shared_ptr<const std::string> TrackingSession::metrics_locked() {
  const long step = steps_locked();
  if (!metrics_ || metrics_step_ != step) {
    RunMetrics metrics = run_metrics_locked();
    if (fault_) metrics.stop_reason = StopReason::kFault;
    nlohmann::json json = api::metrics_to_json(metrics);
    if (fault_) json["fault"] = *fault_;
    metrics_ = std::make_shared<const std::string>(api::dump(json));
    metrics_step_ = step;
  }
  return metrics_;
}

api::SessionSnapshot TrackingSession::snapshot_locked(bool with_metrics) {
  api::SessionSnapshot out;
  out.id = id_;
  out.state = state_;
  out.rate = rate_;
  out.mode = config_.mode;
  out.plant = plant_->kind();
  out.robot = plant_->robot_id();
  out.step = steps_locked();
  out.total_steps = controller_->total_steps();
  out.stop_reason = fault_ ? StopReason::kFault : controller_->stop_reason();
  out.fault = fault_;
  if (out.step > 0) {
    const long recent = std::min<long>(out.step, api::kRecentSteps);
    out.saturated_fraction = static_cast<double>(saturated_steps_) / static_cast<double>(out.step);
    out.saturated_recent =
        static_cast<double>(std::popcount(recent_bits_)) / static_cast<double>(recent);
  }
  out.link = plant_->link();
  out.config_json = config_json_;
  out.feasibility_json = feasibility_json_;
  if (latest_) {
    out.frame_holder = latest_;
    out.frame_json = api::frame_in_message(*latest_);
    if (!frames_.empty()) {  // latest_ is made from frames_.back()
      const Frame& frame = frames_.back();
      std::optional<double> twin_error;
      if (frame.twin) twin_error = frame.twin->error;
      out.latest =
          api::LatestPose{frame.t, Pose{frame.x, frame.y, frame.theta}, frame.error, twin_error};
    }
  }
  if (with_metrics) out.metrics_json = metrics_locked();
  return out;
}

RunConfig TrackingSession::config() {
  std::lock_guard lock(mutex_);
  return config_;
}

api::SessionSnapshot TrackingSession::snapshot(bool with_metrics) {
  std::lock_guard lock(mutex_);
  return snapshot_locked(with_metrics);
}

void TrackingSession::broadcast_locked(const std::shared_ptr<const std::string>& message,
                                       bool droppable) {
  for (const auto& subscriber : subscribers_) subscriber->deliver(message, droppable);
}

void TrackingSession::set_state_locked(SessionState state) {
  state_ = state;
  const bool ended = api::is_terminal(state);
  std::shared_ptr<EndedRun> run;
  if (ended) {
    run = std::make_shared<EndedRun>();
    run->snapshot = snapshot_locked(true);
  }
  std::string message;
  api::append_state_message(message, ended ? run->snapshot : snapshot_locked(false));
  auto shared = std::make_shared<const std::string>(std::move(message));
  broadcast_locked(shared, false);
  events_.on_state_change(id_, state, shared, std::move(run));
}

void TrackingSession::end_run_locked(SessionState state) {
  ++generation_;
  metrics_.reset();  // the stop reason changes without a step
  plant_->halt();
  set_state_locked(state);
  end_tape_locked(api::state_name(state), false);
}

void TrackingSession::begin_tape_locked() {
  if (!sink_ || tape_) return;
  RunStart start;
  start.session_id = id_;
  start.robot_id = plant_->robot_id();
  start.plant = std::string(plant_->kind());
  start.config_json = config_json_;
  start.started_ms = std::chrono::duration_cast<std::chrono::milliseconds>(
                         std::chrono::system_clock::now().time_since_epoch())
                         .count();
  try {
    tape_ = sink_->begin(std::move(start));
  } catch (...) {  // out of memory: the run goes on unrecorded, every frame kept
  }
}

void TrackingSession::end_tape_locked(std::string_view state, bool server_stopped) {
  if (!tape_) return;
  tape_->end(state, metrics_locked(), steps_locked(), server_stopped);
}

void TrackingSession::trim_locked() {
  if (!tape_ || window_steps_ <= 0) return;
  const long settled = tape_->settled_steps();
  while (static_cast<long>(frames_.size()) > window_steps_ && first_step_ < settled) {
    frames_.pop_front();
    ++first_step_;
  }
}

void TrackingSession::fault_locked(std::string reason) {
  fault_ = std::move(reason);
  end_run_locked(SessionState::kFaulted);
}

api::SessionSnapshot TrackingSession::patch(const nlohmann::json& patch) {
  std::lock_guard lock(mutex_);
  if (closed_) throw ApiError(404, "no such session");
  if (state_ != SessionState::kCreated && state_ != SessionState::kPaused) {
    throw ApiError(409, std::string("the config can change only while created or paused, not ") +
                            std::string(api::state_name(state_)));
  }
  if (state_ == SessionState::kPaused && patch.is_object()) {
    // Mid-run, only what does not rewrite the recorded history may change.
    for (const auto& [key, value] : patch.items()) {
      if (key != "lqr" && key != "constraints" && key != "tolerance") {
        throw ApiError(409, "only lqr, constraints and tolerance can change while paused",
                       "/" + key);
      }
    }
  }
  // "control": {"model": "robot"}: the bound robot's identified model. Throws, leaving
  // config_ untouched.
  RunConfig next = api::patch_config(config_, patch, {plant_->robot_id(), std::nullopt});
  check_steps(next, max_steps_);
  auto controller = std::make_unique<Controller>(next);
  if (state_ == SessionState::kPaused) {
    // Replay the measured poses so the new controller stands where the old one stopped
    // (step, waypoint, metrics); the new weights apply from the next step. The frames before
    // the window come back from the record.
    if (first_step_ > 0) {
      if (!tape_) throw ApiError(409, "the run's older frames are not recorded");
      long expected = 0;
      tape_->visit(0, first_step_, [&](long step, std::string_view json) {
        const std::optional<Frame> frame = api::decode_frame_json(json);
        if (!frame || step != expected) return false;
        controller->update(Pose{frame->x, frame->y, frame->theta}, frame->true_pose);
        ++expected;
        return true;
      });
      if (expected != first_step_) {
        throw ApiError(409, "the record lacks frames of this run: its config cannot change");
      }
    }
    for (const Frame& frame : frames_) {
      controller->update(Pose{frame.x, frame.y, frame.theta}, frame.true_pose);
    }
  }
  config_ = std::move(next);
  set_config_json_locked();
  if (state_ == SessionState::kCreated) {
    rebuild_locked();
  } else {
    controller_ = std::move(controller);
    metrics_.reset();
  }
  std::string message;
  api::append_config_message(message, *config_json_);
  broadcast_locked(std::make_shared<const std::string>(std::move(message)), false);
  return snapshot_locked(true);
}

api::SessionSnapshot TrackingSession::control(api::Command command, api::Rate rate,
                                              bool estop_engaged) {
  std::lock_guard lock(mutex_);
  if (closed_) throw ApiError(404, "no such session");
  const std::string state(api::state_name(state_));
  switch (command) {
    case api::Command::kStart:
      if (estop_engaged) throw ApiError(409, "the software stop is engaged");
      if (api::is_terminal(state_))
        throw ApiError(409, "the run has ended (" + state + "): reset it first");
      if (plant_->real_time() && rate.factor != 1)
        throw ApiError(422, "a robot runs in real time: the rate must be 1", "/rate");
      rate_ = rate;
      begin_tape_locked();
      if (state_ != SessionState::kRunning) set_state_locked(SessionState::kRunning);
      start_loop_locked();
      break;
    case api::Command::kPause:
      if (state_ != SessionState::kRunning)
        throw ApiError(409, "only a running session can pause, this one is " + state);
      ++generation_;
      plant_->halt();  // a robot stands still while paused
      set_state_locked(SessionState::kPaused);
      // The frames so far go to disk with the next batch, though no step follows to ask.
      if (tape_) tape_->set_metrics(run_metrics_locked(), steps_locked());
      break;
    case api::Command::kStop:
      if (api::is_terminal(state_))
        throw ApiError(409, "the run has already ended (" + state + ")");
      end_run_locked(SessionState::kStopped);
      break;
    case api::Command::kReset: {
      ++generation_;
      if (state_ == SessionState::kRunning || state_ == SessionState::kPaused) {
        plant_->halt();
        end_tape_locked("stopped", false);
      }
      rebuild_locked();
      state_ = SessionState::kCreated;
      broadcast_locked(hello_locked(), false);
      set_state_locked(SessionState::kCreated);
      break;
    }
  }
  return snapshot_locked(false);
}

api::SessionSnapshot TrackingSession::bind(std::unique_ptr<Plant> plant) {
  std::lock_guard lock(mutex_);
  if (closed_) throw ApiError(404, "no such session");
  if (state_ != SessionState::kCreated)
    throw ApiError(409, "a session can be bound only while created");
  plant_ = std::move(plant);
  plant_->reset(config_);
  rebuild_twin_locked();
  return snapshot_locked(false);
}

std::vector<Frame> TrackingSession::frames(long from, long to) {
  std::vector<Frame> out;
  std::shared_ptr<RunTape> tape;
  long first = 0;
  {
    std::lock_guard lock(mutex_);
    const long size = steps_locked();
    from = std::clamp(from, 0L, size);
    to = std::clamp(to, from, size);
    first = first_step_;
    const long begin = std::max(from, first) - first;
    const long end = std::max(to, first) - first;
    if (from >= first) return {frames_.begin() + begin, frames_.begin() + end};
    out.assign(frames_.begin() + begin, frames_.begin() + end);
    tape = tape_;
  }
  // Older than the window: from the record, outside the session's lock.
  std::vector<Frame> older;
  if (tape) {
    older.reserve(static_cast<std::size_t>(std::min(to, first) - from));
    tape->visit(from, std::min(to, first), [&older](long, std::string_view json) {
      if (std::optional<Frame> frame = api::decode_frame_json(json)) older.push_back(*frame);
      return true;
    });
  }
  older.insert(older.end(), out.begin(), out.end());
  return older;
}

long TrackingSession::frames_in_memory() {
  std::lock_guard lock(mutex_);
  return static_cast<long>(frames_.size());
}

std::shared_ptr<const std::string> TrackingSession::hello_locked() {
  std::string message;
  message.reserve(1024 + frames_.size() * 420);
  api::append_hello_message(message, snapshot_locked(false), frames_);
  return std::make_shared<const std::string>(std::move(message));
}

void TrackingSession::subscribe(const std::shared_ptr<StreamSubscriber>& subscriber) {
  std::lock_guard lock(mutex_);
  if (closed_) {
    subscriber->close(1000);
    return;
  }
  subscriber->deliver(hello_locked(), false);
  subscribers_.push_back(subscriber);
}

void TrackingSession::unsubscribe(const StreamSubscriber* subscriber) {
  std::lock_guard lock(mutex_);
  std::erase_if(subscribers_, [subscriber](const auto& s) { return s.get() == subscriber; });
}

bool TrackingSession::emergency_stop() {
  std::lock_guard lock(mutex_);
  if (closed_ || api::is_terminal(state_)) return false;
  end_run_locked(SessionState::kStopped);
  return true;
}

void TrackingSession::shutdown(std::uint16_t close_code, bool deleted) {
  std::vector<std::shared_ptr<StreamSubscriber>> subscribers;
  {
    std::lock_guard lock(mutex_);
    if (closed_) return;
    if (!api::is_terminal(state_)) {
      ++generation_;
      plant_->halt();
      if (state_ != SessionState::kCreated) end_tape_locked("stopped", !deleted);
      state_ = SessionState::kStopped;
    }
    closed_ = true;
    if (deleted) {
      std::string message;
      api::append_deleted_message(message, id_);
      broadcast_locked(std::make_shared<const std::string>(std::move(message)), false);
    }
    subscribers.swap(subscribers_);
  }
  for (const auto& subscriber : subscribers) subscriber->close(close_code);
  asio::post(executor_, [self = shared_from_this()] { self->timer_.cancel(); });
}

void TrackingSession::start_loop_locked() {
  ++generation_;
  const Clock::time_point now = Clock::now();
  anchor_time_ = now;
  anchor_step_ = steps_locked();
  const Clock::duration period = period_locked();
  if (!rate_.is_max() && period > Clock::duration::zero()) {
    // The first step waits for the session's phase (at most one period): sessions started
    // together, by a script or a fleet, then step spread over the period, not in a burst
    // that makes the last of them late by the burst's length.
    const auto offset =
        std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(period) * phase_);
    anchor_time_ =
        Clock::time_point(((now.time_since_epoch() - offset) / period) * period + offset);
    if (anchor_time_ < now) anchor_time_ += period;
  }
  asio::post(executor_, [self = shared_from_this(), generation = generation_.load()] {
    self->run(generation);
  });
}

void TrackingSession::step_locked() {
  if (std::optional<std::string> fault = plant_->fault()) {
    fault_locked(std::move(*fault));
    return;
  }
  if (controller_->faulted()) {
    fault_locked(std::string(kControllerFault));
    return;
  }
  if (controller_->stop_reason() != StopReason::kNone) {
    end_run_locked(SessionState::kFinished);
    return;
  }
  ControlledSessionPlant plant{*plant_};
  std::optional<Frame> stepped = control_step(*controller_, plant, config_);
  if (!stepped) {  // not stopped (checked above): the controller faulted
    fault_locked(std::string(kControllerFault));
    return;
  }
  Frame& frame = *stepped;
  if (twin_) {
    // The twin's prediction of this step, from the commands before it (then re-anchored on
    // the measured pose, the frame's, when its window is up); then the command just sent.
    frame.twin = twin_->observe(Pose{frame.x, frame.y, frame.theta});
    twin_->apply(frame);
  }
  const long step = steps_locked();
  frames_.push_back(frame);
  constexpr std::uint32_t kRecentMask = (std::uint32_t{1} << api::kRecentSteps) - 1;
  recent_bits_ = ((recent_bits_ << 1) | (frame.saturated ? 1U : 0U)) & kRecentMask;
  if (frame.saturated) ++saturated_steps_;
  // The last frame's message goes first: when no write still holds it, the pool hands its
  // string, still warm from the release, straight back for this one.
  latest_.reset();
  std::shared_ptr<std::string> message = make_message(kFrameMessageBytes);
  api::append_frame_message(*message, frame);
  latest_ = std::move(message);
  if (tape_) {
    tape_->append(step, frame);
    if (tape_->wants_metrics()) tape_->set_metrics(run_metrics_locked(), step + 1);
    trim_locked();
  }
  broadcast_locked(latest_, true);
  events_.on_steps(1);
  // A faulted controller has returned above, so a stop here is the duration or the goal.
  if (controller_->stop_reason() != StopReason::kNone) end_run_locked(SessionState::kFinished);
}

void TrackingSession::run(std::uint64_t generation) {
  std::unique_lock lock(mutex_, std::try_to_lock);
  if (!lock.owns_lock()) {
    retry_busy(generation);
    return;
  }
  busy_retries_ = 0;
  if (generation != generation_ || state_ != SessionState::kRunning) return;
  if (rate_.is_max()) {
    if (tape_ && tape_->backlogged()) {
      // As fast as the recording goes: the writer catches up before more frames queue. It
      // writes the frames that metrics cover: answer its request now, not at the next step.
      if (tape_->wants_metrics()) tape_->set_metrics(run_metrics_locked(), steps_locked());
      lock.unlock();
      timer_.expires_after(kRecordBackoff);
      timer_.async_wait(
          [self = shared_from_this(), generation](const boost::system::error_code& ec) {
            if (!ec) self->on_timer(generation);
          });
      return;
    }
    for (int i = 0; i < kMaxBatch && generation == generation_; ++i) step_locked();
    if (generation == generation_) {
      asio::post(executor_, [self = shared_from_this(), generation] { self->run(generation); });
    }
    return;
  }
  // The first step waits for the anchor (the session's phase); a timer never fires early.
  if (steps_locked() > anchor_step_ || Clock::now() >= anchor_time_) {
    step_locked();
    if (generation != generation_) return;
  }
  const Clock::time_point deadline = deadline_locked(steps_locked() - anchor_step_);
  lock.unlock();
  timer_.expires_at(deadline);
  timer_.async_wait([self = shared_from_this(), generation](const boost::system::error_code& ec) {
    if (!ec) self->on_timer(generation);
  });
}

void TrackingSession::on_timer(std::uint64_t generation) { run(generation); }

void TrackingSession::retry_busy(std::uint64_t generation) {
  // A run that has since stopped or restarted must not re-arm the timer its successor uses.
  if (generation != generation_.load(std::memory_order_relaxed)) return;
  if (busy_retries_++ == 0) {
    // Most holders (a snapshot for REST or the fleet summary) are done by the time the
    // handlers already ready on this thread have run.
    asio::post(executor_, [self = shared_from_this(), generation] { self->run(generation); });
    return;
  }
  timer_.expires_after(kBusyRetry);
  timer_.async_wait([self = shared_from_this(), generation](const boost::system::error_code& ec) {
    if (!ec) self->on_timer(generation);
  });
}

TrackingSession::Clock::time_point TrackingSession::deadline_locked(long next) const {
  const Clock::duration period = period_locked();
  auto deadline = anchor_time_ + next * period;
  if (period >= 5 * kTimerGrid) {
    // On a grid, the timers of many sessions expire together and one wake-up of the thread
    // serves them all; a step is then up to one grid late, never early, and never drifts.
    const auto ticks = (deadline.time_since_epoch() + kTimerGrid - Clock::duration(1)) / kTimerGrid;
    deadline = Clock::time_point(ticks * std::chrono::duration_cast<Clock::duration>(kTimerGrid));
  }
  return deadline;
}

std::chrono::steady_clock::time_point TrackingSession::next_step_at() {
  std::lock_guard lock(mutex_);
  return deadline_locked(steps_locked() - anchor_step_);
}

}  // namespace ddrive::server
