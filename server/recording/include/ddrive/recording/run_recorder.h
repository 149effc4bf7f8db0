// The run recorder: every session's run written to the store while it runs.
//
// A session hands each frame to its tape (ddrive/server/run_sink.h): a copy into the tape's open
// segment (a buffer the writer hands back after its batch) under the tape's own lock, nothing
// else on the control step's thread. The recorder's writer thread makes a batch each `period`
// (125 ms) and commits it in one transaction with synchronous=FULL (Store::commit_batch): one
// fsync a batch, a chunk row a segment, its frames as columns (persistence/frame_columns.h). A
// batch commits the frames that the metrics beside it cover, so a record cut by a kill -9 or a
// power loss ends at a frame with its metrics.
//
// A batch takes a run only when it must (`max_loss`): when the batch after it would put on disk
// too late the run's oldest frame not yet there. Each run then costs a chunk row, a rewritten
// run_chunks index entry and its `runs` row about every 0.625 s, not every batch. With L =
// max_loss, P = period and D the time a batch takes (the longest of late, decaying), a run whose
// frames up to time c are on disk is taken by the batch at t when t + P + D > c + L, and is asked
// for its metrics a batch earlier (when t + 2P + D > c + L), so that batch's cut is the request's
// time, t - P at the earliest. A kill -9 at k then loses k - c <= t + D - c <= L + (D - the D
// estimated). At P = 125 ms a run goes every 5 batches (0.625 s: j batches apart for the least
// j with (j + 2) P + D > L), and a kill loses at most 6 P + D = 0.75 s + D. The default
// L = 800 ms leaves 0.2 s of the 1 s bound to a batch slower than the slowest of late and to a
// writer thread that a loaded machine runs late (L = 900 ms writes 20 % less but leaves 0.1 s;
// the recording benchmark measures 700, 800, 900 and 0). The runs begun together are spread over
// those batches by blocks of 64 neighbours (a block's first cut taken earlier by a golden-ratio
// share), so each batch holds about a fifth of them, and the runs it holds have neighbouring ids:
// their rows and index entries share pages.
//
// The queue is bounded (`queue_bytes` over every tape): a frame that finds it full is dropped,
// and so are the frames of a batch whose write fails (a full disk, a read-only file); the run
// goes on, its record is marked incomplete with the reason, /metrics counts them and the log
// says why. A session at rate "max" waits for a backlogged writer instead (RunTape::backlogged).
//
// Retention after every batch: at most `max_runs` runs and `max_bytes` of frame text; the
// oldest ended runs go first.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "ddrive/persistence/store.h"
#include "ddrive/server/run_sink.h"

namespace ddrive::recording {

struct RunRecorderOptions {
  unsigned max_runs = 1000;                         // runs kept (0: every one)
  std::int64_t max_bytes = std::int64_t{8} << 30;   // [B] of frame text kept (0: no limit)
  std::size_t queue_bytes = std::size_t{64} << 20;  // [B] queued over every tape
  std::chrono::milliseconds period{125};            // between batches
  // The most of a run's recent frames a kill -9 may lose (see above); 0: every run in every
  // batch.
  std::chrono::milliseconds max_loss{800};
  std::size_t backlog_bytes = std::size_t{512} << 10;  // [B] queued by one tape: "backlogged"

  // Adds --max-runs, --max-record-bytes and --record-queue-bytes to a CLI11 app.
  template <class App>
  void add_flags(App& app) {
    app.add_option("--max-runs", max_runs, "Run records kept, the oldest go first (0: all)")
        ->capture_default_str();
    app.add_option("--max-record-bytes", max_bytes,
                   "Bytes of recorded frames kept as stored (compressed), the oldest runs go first "
                   "(0: no limit)")
        ->capture_default_str();
    app.add_option("--record-queue-bytes", queue_bytes,
                   "Bytes of frames queued for the disk over every session; beyond, frames "
                   "are dropped and their runs marked incomplete")
        ->capture_default_str();
  }
};

// What /metrics shows of the recorder.
struct RecorderCounters {
  std::uint64_t frames = 0;          // committed
  std::uint64_t dropped = 0;         // lost: the queue full, or their batch failed
  std::uint64_t batches = 0;         // committed
  std::uint64_t chunks = 0;          // committed: a run's segment a row
  std::uint64_t write_failures = 0;  // batches that failed
  std::uint64_t incomplete_runs = 0;
  std::uint64_t queued_bytes = 0;   // [B] now
  double last_batch_seconds = 0.0;  // [s] the last commit's wall time
};

class Tape;

class RunRecorder final : public server::RunSink {
 public:
  RunRecorder(persistence::Store& store, RunRecorderOptions options);
  ~RunRecorder() override;
  RunRecorder(const RunRecorder&) = delete;
  RunRecorder& operator=(const RunRecorder&) = delete;

  // Closes the runs a crash left "running" (server_stopped) and starts the writer thread.
  // Returns how many runs it closed. @throws persistence::SqliteError.
  int start();
  // Writes what is queued (the runs the sessions' shutdown ended among it), then the writer
  // thread ends. Idempotent.
  void stop();

  std::shared_ptr<server::RunTape> begin(server::RunStart start) override;

  RecorderCounters counters() const;
  // The counters as Prometheus text (ddrive_record_*).
  std::string metrics_text() const;

  // One batch now, on the caller's thread (tests, and stop()).
  void flush();

 private:
  friend class Tape;
  // One batch as flush() takes it from the tapes: the store's part, and what each tape gave.
  struct Batch;
  // flush()'s steps: the rows of the runs begun since the last batch (the error when they
  // could not be made); what each tape has for the batch; then each tape's frames settled
  // (committed, or lost with the error), their buffers handed back and the counters kept.
  // A batch of the tapes that must go now (`all`: every one, as flush() takes them).
  void batch(bool all);
  std::optional<std::string> open_new_runs(const std::vector<std::shared_ptr<Tape>>& tapes);
  Batch take_batch(const std::vector<std::shared_ptr<Tape>>& tapes, bool all);
  void settle_batch(Batch& batch, const std::optional<std::string>& open_error,
                    const std::optional<std::string>& batch_error,
                    std::chrono::steady_clock::time_point started);
  void run();
  void wake();
  void note_incomplete();
  void log_failure(const std::string& what);

  persistence::Store& store_;
  const RunRecorderOptions options_;
  std::atomic<std::size_t> queued_bytes_{0};
  std::atomic<std::uint64_t> dropped_{0};
  std::atomic<std::uint64_t> incomplete_runs_{0};
  std::atomic<bool> urgent_{false};

  std::mutex flush_mutex_;  // one batch at a time
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::vector<std::shared_ptr<Tape>> tapes_;  // recording, or their end not yet written
  bool stopping_ = false;
  std::thread writer_;
  RecorderCounters written_;  // frames, batches, failures, last_batch_seconds (under mutex_)
  std::chrono::steady_clock::time_point last_log_{};
  std::uint64_t unlogged_failures_ = 0;
  // [s] a batch's time as the plan counts it: the longest of late, decaying by 1/8 a batch
  // (under flush_mutex_).
  double batch_estimate_ = 0.0;
  std::uint64_t begun_ = 0;  // tapes begun, for their stagger (under mutex_)
};

}  // namespace ddrive::recording
