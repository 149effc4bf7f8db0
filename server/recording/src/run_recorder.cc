#include "ddrive/recording/run_recorder.h"

#include <pthread.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <optional>
#include <utility>

#include "ddrive/api/frame_codec.h"
#include "ddrive/threads/priority.h"

namespace ddrive::recording {
namespace {

std::int64_t unix_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// Consecutive frames.
struct Segment {
  long first_step = 0;
  long count = 0;
  std::vector<Frame> frames;
};

// Runs begun one after the other share their batches by blocks of this many (run_recorder.h).
constexpr std::uint64_t kStaggerGroup = 64;

// [B] a queued frame holds.
constexpr std::size_t kFrameBytes = sizeof(Frame);

// The metrics with stop_reason "server_stopped": the server ended the run, not its config.
std::string server_stopped(const std::string& metrics_json) {
  nlohmann::json metrics = nlohmann::json::parse(metrics_json, nullptr, false);
  if (!metrics.is_object()) metrics = nlohmann::json::object();
  metrics["stop_reason"] = "server_stopped";
  return metrics.dump();
}

using Clock = std::chrono::steady_clock;

// When a batch takes a tape (run_recorder.h): the batch's time, the period and max_loss, and
// the time a batch takes as estimated.
struct Plan {
  Clock::time_point now;
  Clock::duration period{};
  Clock::duration max_loss{};  // zero: every tape in every batch
  Clock::duration batch{};
  bool all = false;  // flush(), or the queue half full: every tape now
};

}  // namespace

// One run's record: what the session appended and the writer has not taken yet.
class Tape final : public server::RunTape {
 public:
  // `stagger` puts the first cut earlier: the tapes begun together go in different batches.
  Tape(RunRecorder& recorder, server::RunStart start, Clock::duration stagger)
      : recorder_(recorder), start_(std::move(start)), committed_cut_(Clock::now() - stagger) {}

  void append(long step, const Frame& frame) noexcept override {
    const std::size_t bytes = kFrameBytes;
    bool wake = false;
    {
      std::lock_guard lock(mutex_);
      if (recorder_.queued_bytes_.load(std::memory_order_relaxed) + bytes >
          recorder_.options_.queue_bytes) {
        drop_locked(1, "the recording queue was full");
        return;
      }
      try {
        if (open_.count > 0 && step != open_.first_step + open_.count) close_open_locked();
        if (open_.count == 0) open_.first_step = step;
        if (open_.frames.size() == open_.frames.capacity()) grow_open_locked();
        open_.frames.push_back(frame);  // into a reused buffer: no allocation once warm
        ++open_.count;
      } catch (...) {  // out of memory: this frame is lost, the run goes on
        drop_locked(1, "out of memory");
        return;
      }
      const std::size_t before = queued_;
      queued_ += bytes;
      wake =
          before < recorder_.options_.backlog_bytes && queued_ >= recorder_.options_.backlog_bytes;
      backlogged_.store(queued_ >= recorder_.options_.backlog_bytes, std::memory_order_relaxed);
    }
    recorder_.queued_bytes_.fetch_add(bytes, std::memory_order_relaxed);
    if (wake) recorder_.wake();
  }

  bool wants_metrics() const noexcept override {
    return want_metrics_.load(std::memory_order_relaxed);
  }

  void set_metrics(const RunMetrics& metrics, long steps) noexcept override {
    bool wake = false;
    {
      std::lock_guard lock(mutex_);
      if (ended_) return;
      close_open_locked();
      covered_ = closed_.size();
      covered_cut_ = requested_at_;  // every frame appended before it is covered now
      answered_ = true;
      metrics_ = metrics;
      ++metrics_version_;
      steps_ = steps;
      want_metrics_.store(false, std::memory_order_relaxed);
      // A backlogged session (rate max) waits for this tape's batch, and the batch its backlog
      // woke found nothing covered yet: the frames now covered go at once, not a period later
      // (else a session at rate max ran at one backlog a period, 5,700 frames/s, for stretches).
      wake = queued_ >= recorder_.options_.backlog_bytes;
    }
    if (wake) recorder_.wake();
  }

  void end(std::string_view state, std::shared_ptr<const std::string> metrics_json, long steps,
           bool server_stopped) noexcept override {
    {
      std::lock_guard lock(mutex_);
      if (ended_) return;
      close_open_locked();
      open_.frames = std::vector<Frame>();  // no more frames: the buffers go
      spares_ = std::vector<std::vector<Frame>>();
      covered_ = closed_.size();
      end_metrics_ = std::move(metrics_json);
      steps_ = steps;
      ended_ = true;
      end_state_ = state;
      server_stopped_ = server_stopped;
      ended_ms_ = unix_ms();
      want_metrics_.store(false, std::memory_order_relaxed);
    }
    recorder_.wake();
  }

  long settled_steps() const noexcept override { return settled_.load(std::memory_order_acquire); }

  bool backlogged() const noexcept override {
    return backlogged_.load(std::memory_order_relaxed) ||
           recorder_.queued_bytes_.load(std::memory_order_relaxed) * 2 >
               recorder_.options_.queue_bytes;
  }

  void visit(long from, long to,
             const std::function<bool(long step, std::string_view json)>& visit) override {
    const std::int64_t id = run_id_.load(std::memory_order_acquire);
    if (id == 0 || to <= from) return;
    recorder_.store_.visit_frames(id, from, to - 1,
                                  [&visit](std::int64_t step, std::string_view json) {
                                    return visit(static_cast<long>(step), json);
                                  });
  }

  // --- the writer's side --------------------------------------------------------------

  struct Taken {
    std::vector<Segment> segments;
    std::size_t bytes = 0;
    std::optional<RunMetrics> metrics;  // new since the last batch
    std::uint64_t metrics_version = 0;
    std::shared_ptr<const std::string> end_metrics;  // with `end`
    long steps = 0;
    bool end = false;
    std::optional<std::string> incomplete;
    // Every frame appended before it is in `segments` or an earlier batch (when the metrics
    // answered a request since the last batch).
    std::optional<Clock::time_point> cut;
  };

  // What the batch `plan` makes writes of this tape (the segments its latest metrics cover), or
  // nothing when the tape can wait for a later batch.
  std::optional<Taken> take(const Plan& plan) {
    std::lock_guard lock(mutex_);
    const bool unwritten_reason = reason_ && !reason_written_;
    if (queued_ == 0 && !ended_ && !unwritten_reason && metrics_version_ == written_version_) {
      // Nothing to write: every frame before now is settled (the batches before this one are).
      committed_cut_ = plan.now;
      if (plan.all) request_locked(plan.now);
      return std::nullopt;
    }
    const bool forced = plan.all || plan.max_loss == Clock::duration::zero() || ended_ ||
                        unwritten_reason || queued_ >= recorder_.options_.backlog_bytes;
    const Clock::time_point deadline = committed_cut_ + plan.max_loss;
    if (!forced && plan.now + plan.period + plan.batch <= deadline) {
      // The next batch is soon enough. Ask for metrics a batch ahead of the one that takes it.
      if (plan.now + 2 * plan.period + plan.batch > deadline) request_locked(plan.now);
      return std::nullopt;
    }
    Taken out;
    out.segments.reserve(covered_);
    for (std::size_t i = 0; i < covered_; ++i) {
      out.bytes += closed_[i].frames.size() * kFrameBytes;
      out.segments.push_back(std::move(closed_[i]));
    }
    closed_.erase(closed_.begin(), closed_.begin() + static_cast<std::ptrdiff_t>(covered_));
    covered_ = 0;
    queued_ -= out.bytes;
    backlogged_.store(queued_ >= recorder_.options_.backlog_bytes, std::memory_order_relaxed);
    if (metrics_version_ != written_version_) {
      out.metrics = metrics_;
      out.metrics_version = metrics_version_;
    }
    out.steps = steps_;
    out.end = ended_ && !end_written_;
    if (out.end) out.end_metrics = end_metrics_;
    if (unwritten_reason) out.incomplete = reason_;
    if (answered_) out.cut = covered_cut_;
    answered_ = false;
    // A forced batch asks again at once (a session at rate max goes on as its batch is taken);
    // so does one that found the request of a batch ago not answered.
    if (!ended_ && (forced || !out.cut)) request_locked(plan.now);
    return out;
  }

  // The batch with `taken` committed (or failed with `error`).
  void settle(const Taken& taken, const std::string* error) {
    long settled = settled_.load(std::memory_order_relaxed);
    long frames = 0;
    for (const Segment& segment : taken.segments) {
      settled = std::max(settled, segment.first_step + segment.count);
      frames += segment.count;
    }
    std::lock_guard lock(mutex_);
    if (error) {
      // Those frames are lost for good; the reason goes with the next batch that commits.
      if (frames > 0) drop_locked(frames, "a write failed: " + *error);
    } else {
      if (taken.metrics) written_version_ = std::max(written_version_, taken.metrics_version);
      if (taken.cut) committed_cut_ = std::max(committed_cut_, *taken.cut);
      if (taken.incomplete) reason_written_ = true;
      if (taken.end) {
        end_written_ = true;
        settled = std::max(settled, steps_);
      }
    }
    if (ended_ && closed_.empty() && open_.count == 0) settled = std::max(settled, steps_);
    settled_.store(settled, std::memory_order_release);
  }

  bool done() {
    std::lock_guard lock(mutex_);
    return end_written_;
  }
  bool ended_server_stopped() {
    std::lock_guard lock(mutex_);
    return server_stopped_;
  }
  std::string end_state() {
    std::lock_guard lock(mutex_);
    return end_state_;
  }
  std::int64_t ended_ms() {
    std::lock_guard lock(mutex_);
    return ended_ms_;
  }

  // A segment's buffer back from the writer once its batch is done: the next segment fills it
  // rather than growing a new one. Up to kSpares are kept (the largest): at rate max a segment
  // fills while the one before waits for the batch after the one being written, and with one
  // spare the third buffer was freed and grown again from nothing a batch in three, 11
  // reallocations of up to 736 KiB each time (heaptrack: 970 over a 6 h run), whose freed
  // blocks of every size the allocator kept as RSS.
  // An ended run's tape keeps none: a finished session may stay for long.
  void recycle(std::vector<Frame>&& frames) {
    std::lock_guard lock(mutex_);
    if (ended_ || frames.capacity() == 0) return;
    frames.clear();
    if (spares_.size() < kSpares) {
      spares_.push_back(std::move(frames));
    } else {
      auto smallest = std::min_element(
          spares_.begin(), spares_.end(),
          [](const auto& a, const auto& b) { return a.capacity() < b.capacity(); });
      if (frames.capacity() > smallest->capacity()) *smallest = std::move(frames);
    }
  }

  const server::RunStart& start() const { return start_; }
  std::int64_t run_id() const { return run_id_.load(std::memory_order_acquire); }
  void set_run_id(std::int64_t id) { run_id_.store(id, std::memory_order_release); }

 private:
  void request_locked(Clock::time_point now) {
    requested_at_ = now;
    want_metrics_.store(true, std::memory_order_relaxed);
  }
  void close_open_locked() {
    if (open_.count == 0) return;
    closed_.push_back(std::move(open_));
    open_ = Segment{};
    if (spares_.empty()) return;
    auto largest =
        std::max_element(spares_.begin(), spares_.end(),
                         [](const auto& a, const auto& b) { return a.capacity() < b.capacity(); });
    open_.frames = std::move(*largest);
    spares_.erase(largest);
  }
  // The open segment's buffer full: it doubles as a vector does, except that the step that
  // would pass the backlog (the most a session at rate max queues before it waits) grows it to
  // the backlog exactly, so the buffers at rate max are all of one size (1,425 frames, 512 KiB)
  // rather than 2,048 frames (736 KiB) and whatever a regrowth reached.
  void grow_open_locked() {
    const std::size_t capacity = open_.frames.capacity();
    const std::size_t backlog = (recorder_.options_.backlog_bytes + kFrameBytes - 1) / kFrameBytes;
    if (capacity < backlog && capacity * 2 > backlog) open_.frames.reserve(backlog);
  }
  void drop_locked(long frames, std::string reason) {
    close_open_locked();  // the next frame starts a segment after the gap
    recorder_.dropped_.fetch_add(static_cast<std::uint64_t>(frames), std::memory_order_relaxed);
    if (!reason_) {
      reason_ = std::move(reason);
      recorder_.note_incomplete();
    }
  }

  RunRecorder& recorder_;
  const server::RunStart start_;
  std::atomic<std::int64_t> run_id_{0};
  std::atomic<long> settled_{0};
  std::atomic<bool> want_metrics_{true};  // the first batch asks too
  std::atomic<bool> backlogged_{false};

  std::mutex mutex_;
  Segment open_;
  std::vector<Segment> closed_;
  static constexpr std::size_t kSpares = 2;
  std::vector<std::vector<Frame>> spares_;  // buffers for the next segments, empty
  std::size_t covered_ = 0;                 // closed_[0, covered_) are covered by metrics_
  std::size_t queued_ = 0;                  // [B] in open_ and closed_
  RunMetrics metrics_;
  std::uint64_t metrics_version_ = 0;  // bumps with each set_metrics()
  std::uint64_t written_version_ = 0;  // the last committed
  std::shared_ptr<const std::string> end_metrics_;
  long steps_ = 0;  // the frames metrics_ covers
  bool ended_ = false;
  bool end_written_ = false;
  bool server_stopped_ = false;
  std::string end_state_;
  std::int64_t ended_ms_ = 0;
  std::optional<std::string> reason_;  // why frames are missing
  bool reason_written_ = false;
  // The plan's (run_recorder.h): every frame appended before committed_cut_ is on disk (or lost
  // for good); the last request for metrics was made at requested_at_, and the metrics that
  // answered it (answered_ since the last take) cover every frame appended before covered_cut_.
  Clock::time_point committed_cut_;
  Clock::time_point requested_at_ = Clock::now();  // the first batch asks too
  Clock::time_point covered_cut_;
  bool answered_ = false;
};

struct RunRecorder::Batch {
  persistence::RunBatch store;
  std::vector<Tape*> chunk_tapes;  // store.chunks[i] is chunk_tapes[i]'s
  std::vector<std::pair<Tape*, Tape::Taken>> taken;
};

RunRecorder::RunRecorder(persistence::Store& store, RunRecorderOptions options)
    : store_(store), options_(options) {}

RunRecorder::~RunRecorder() { stop(); }

int RunRecorder::start() {
  const int closed = store_.close_interrupted_runs();
  std::lock_guard lock(mutex_);
  if (!writer_.joinable() && !stopping_) {
    writer_ = std::thread([this] {
      // Niced, as the fleet's tick: a batch's burst (10 ms of a core
      // at 2,000 sessions) then yields the cores to the control steps and the streams rather
      // than delaying them; its deadline is the loss bound, hundreds of milliseconds away, and
      // the plan counts a batch that ran late. Not allowed (a sandbox): it runs unniced.
      static_cast<void>(threads::lower_this_threads_priority());
      run();
    });
    // Named, so that top -H and /proc/PID/task/*/comm tell the writer's CPU from the I/O's.
    ::pthread_setname_np(writer_.native_handle(), "ddrive-record");
  }
  return closed;
}

void RunRecorder::stop() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  if (writer_.joinable()) writer_.join();
  flush();  // what the sessions' shutdown ended after the writer's last batch
}

std::shared_ptr<server::RunTape> RunRecorder::begin(server::RunStart start) {
  std::uint64_t k = 0;
  {
    std::lock_guard lock(mutex_);
    k = begun_++;
  }
  // The k-th tape's first cut b x 0.618... (modulo 1) of the span between its takes earlier,
  // b = k / 64 its block: blocks of runs begun together then go in different batches, each
  // batch about as many (an earlier cut only makes its first batch come sooner, within the
  // bound). A block's runs have neighbouring ids, so a batch's runs share the pages of their
  // rows and of their index entries: spread run by run (b = k), a batch touched most pages of
  // both for every fifth of the runs it took (RecordPaced 2,000 x 20 Hz, 120 s: 1.47 WAL pages
  // a chunk and 2.85 us a frame, against 0.68 and 2.38 by blocks).
  const auto span = std::max(Clock::duration::zero(), Clock::duration(options_.max_loss) -
                                                          2 * Clock::duration(options_.period));
  const double share = std::fmod(static_cast<double>(k / kStaggerGroup) * 0.6180339887498949, 1.0);
  const auto stagger = std::chrono::duration_cast<Clock::duration>(span * share);
  auto tape = std::make_shared<Tape>(*this, std::move(start), stagger);
  {
    std::lock_guard lock(mutex_);
    tapes_.push_back(tape);
  }
  return tape;
}

void RunRecorder::wake() {
  urgent_.store(true, std::memory_order_relaxed);
  wake_.notify_one();
}

void RunRecorder::note_incomplete() { incomplete_runs_.fetch_add(1, std::memory_order_relaxed); }

void RunRecorder::log_failure(const std::string& what) {
  // The first failure at once, then at most one line every 10 s with the count.
  const auto now = std::chrono::steady_clock::now();
  std::lock_guard lock(mutex_);
  ++unlogged_failures_;
  if (last_log_ != std::chrono::steady_clock::time_point{} &&
      now - last_log_ < std::chrono::seconds(10)) {
    return;
  }
  spdlog::error(
      "recording: a batch of frames could not be written ({} failed since the last line): {}; "
      "the runs go on, their records are marked incomplete",
      unlogged_failures_, what);
  unlogged_failures_ = 0;
  last_log_ = now;
}

void RunRecorder::run() {
  std::unique_lock lock(mutex_);
  while (!stopping_) {
    wake_.wait_for(lock, options_.period,
                   [this] { return stopping_ || urgent_.load(std::memory_order_relaxed); });
    if (stopping_) break;
    urgent_.store(false, std::memory_order_relaxed);
    lock.unlock();
    batch(false);
    lock.lock();
  }
}

void RunRecorder::flush() { batch(true); }

void RunRecorder::batch(bool all) {
  std::lock_guard flushing(flush_mutex_);
  std::vector<std::shared_ptr<Tape>> tapes;
  {
    std::lock_guard lock(mutex_);
    tapes = tapes_;
  }
  if (tapes.empty()) return;
  const auto started = std::chrono::steady_clock::now();
  const std::optional<std::string> open_error = open_new_runs(tapes);
  Batch taken = take_batch(tapes, all);
  std::optional<std::string> batch_error;
  if (!taken.store.chunks.empty() || !taken.store.updates.empty()) {
    try {
      store_.commit_batch(taken.store,
                          {static_cast<std::int64_t>(options_.max_runs), options_.max_bytes});
    } catch (const std::exception& e) {
      batch_error = e.what();
    }
  }
  settle_batch(taken, open_error, batch_error, started);
  const double seconds = std::chrono::duration<double>(Clock::now() - started).count();
  batch_estimate_ = std::max(seconds, batch_estimate_ * 0.875);
}

std::optional<std::string> RunRecorder::open_new_runs(
    const std::vector<std::shared_ptr<Tape>>& tapes) {
  // The rows of the runs begun since the last batch, in one transaction: sessions created
  // together (2,000 of them) made as many commits and fsyncs before this batch's.
  std::vector<Tape*> opening;
  std::vector<persistence::RunRecord> records;
  for (const auto& tape : tapes) {
    if (tape->run_id() != 0) continue;
    persistence::RunRecord record;
    const server::RunStart& start = tape->start();
    record.session_id = start.session_id;
    record.robot_id = start.robot_id;
    record.config_json = start.config_json ? *start.config_json : "{}";
    record.plant = start.plant;
    record.started_ms = start.started_ms;
    records.push_back(std::move(record));
    opening.push_back(tape.get());
  }
  try {
    const std::vector<std::int64_t> ids = store_.open_runs(records);
    for (std::size_t i = 0; i < opening.size() && i < ids.size(); ++i) {
      opening[i]->set_run_id(ids[i]);
    }
  } catch (const std::exception& e) {
    return e.what();
  }
  return std::nullopt;
}

RunRecorder::Batch RunRecorder::take_batch(const std::vector<std::shared_ptr<Tape>>& tapes,
                                           bool all) {
  Batch batch;
  batch.store.now_ms = unix_ms();
  batch.store.recording_runs = static_cast<std::int64_t>(tapes.size());
  Plan plan;
  plan.now = Clock::now();
  plan.period = options_.period;
  plan.max_loss = options_.max_loss;
  plan.batch =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(batch_estimate_));
  plan.all = all || queued_bytes_.load(std::memory_order_relaxed) * 2 > options_.queue_bytes;
  for (const auto& tape : tapes) {
    std::optional<Tape::Taken> taken = tape->take(plan);
    if (!taken) continue;
    Tape::Taken& t = *taken;
    const std::int64_t id = tape->run_id();
    if (id != 0) {
      for (Segment& segment : t.segments) {
        persistence::RunChunk chunk;
        chunk.run_id = id;
        chunk.first_step = segment.first_step;
        chunk.count = segment.count;
        chunk.frames = std::move(segment.frames);
        batch.store.chunks.push_back(std::move(chunk));
        batch.chunk_tapes.push_back(tape.get());
      }
      persistence::RunUpdate update;
      update.run_id = id;
      if (t.end && t.end_metrics) {
        update.metrics_json =
            tape->ended_server_stopped() ? server_stopped(*t.end_metrics) : *t.end_metrics;
      } else if (t.metrics) {
        // Written directly: each run's take makes one, and nlohmann's object of it (a node and
        // a string a field) was 4 % of the writer's CPU.
        std::string& json = update.metrics_json.emplace();
        api::append_metrics_json(json, *t.metrics);
      }
      if (t.end) {
        update.state = tape->end_state();
        update.ended_ms = tape->ended_ms();
      }
      update.incomplete = t.incomplete;
      if (update.metrics_json || update.state || update.incomplete)
        batch.store.updates.push_back(std::move(update));
    }
    batch.taken.emplace_back(tape.get(), std::move(t));
  }
  return batch;
}

void RunRecorder::settle_batch(Batch& batch, const std::optional<std::string>& open_error,
                               const std::optional<std::string>& batch_error,
                               std::chrono::steady_clock::time_point started) {
  for (std::size_t i = 0; i < batch.store.chunks.size(); ++i) {
    batch.chunk_tapes[i]->recycle(std::move(batch.store.chunks[i].frames));
  }
  const std::optional<std::string>& error = batch_error ? batch_error : open_error;
  std::size_t bytes = 0;
  std::uint64_t frames = 0;
  for (auto& entry : batch.taken) {
    Tape* tape = entry.first;
    const Tape::Taken& t = entry.second;
    // A tape whose row could not be made loses what it took, as a failed batch does.
    const std::string* reason = tape->run_id() == 0 ? (open_error ? &*open_error : nullptr)
                                                    : (batch_error ? &*batch_error : nullptr);
    tape->settle(t, reason);
    bytes += t.bytes;
    if (reason == nullptr) {
      for (const Segment& segment : t.segments) frames += static_cast<std::uint64_t>(segment.count);
    }
  }
  queued_bytes_.fetch_sub(bytes, std::memory_order_relaxed);
  {
    std::lock_guard lock(mutex_);
    std::erase_if(tapes_, [](const std::shared_ptr<Tape>& tape) { return tape->done(); });
    if (error) {
      ++written_.write_failures;
    } else {
      ++written_.batches;
      written_.frames += frames;
      written_.chunks += batch.store.chunks.size();
    }
    written_.last_batch_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  }
  if (error) log_failure(*error);
}

RecorderCounters RunRecorder::counters() const {
  RecorderCounters out;
  {
    std::lock_guard lock(mutex_);
    out = written_;
  }
  out.dropped = dropped_.load(std::memory_order_relaxed);
  out.incomplete_runs = incomplete_runs_.load(std::memory_order_relaxed);
  out.queued_bytes = queued_bytes_.load(std::memory_order_relaxed);
  return out;
}

std::string RunRecorder::metrics_text() const {
  const RecorderCounters c = counters();
  std::string out;
  const auto line = [&out](std::string_view name, std::string_view type, std::string_view help,
                           const std::string& value) {
    out += "# HELP ";
    out += name;
    out += ' ';
    out += help;
    out += "\n# TYPE ";
    out += name;
    out += ' ';
    out += type;
    out += '\n';
    out += name;
    out += ' ';
    out += value;
    out += '\n';
  };
  line("ddrive_record_frames_total", "counter", "Frames committed to the run records.",
       std::to_string(c.frames));
  line("ddrive_record_dropped_frames_total", "counter",
       "Frames lost to the records: the recording queue full, or their batch's write failed.",
       std::to_string(c.dropped));
  line("ddrive_record_batches_total", "counter", "Batches of frames committed.",
       std::to_string(c.batches));
  line("ddrive_record_chunks_total", "counter",
       "Chunks of frames committed: a run's frames a row, each run about every 0.625 s.",
       std::to_string(c.chunks));
  line("ddrive_record_write_failures_total", "counter",
       "Batches whose write failed (a full disk, a read-only database).",
       std::to_string(c.write_failures));
  line("ddrive_record_incomplete_runs_total", "counter",
       "Runs whose record misses frames (marked incomplete).", std::to_string(c.incomplete_runs));
  line("ddrive_record_queued_bytes", "gauge", "Bytes of frames waiting for the disk.",
       std::to_string(c.queued_bytes));
  line("ddrive_record_last_batch_seconds", "gauge", "Wall time of the last batch's commit.",
       std::to_string(c.last_batch_seconds));
  return out;
}

}  // namespace ddrive::recording
