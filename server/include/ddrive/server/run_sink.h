// Where a session records its run while it runs (the run recorder, server/recording, implements
// it). The session hands each frame to its tape on the control step's thread; the
// recorder's own thread writes the tapes to disk in batches. Without a sink a session keeps its
// whole run in memory.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "ddrive/core/controller.h"

namespace ddrive::server {

struct RunStart {
  std::string session_id;
  std::optional<std::string> robot_id;
  std::string plant;  // as the session names it
  std::shared_ptr<const std::string> config_json;
  std::int64_t started_ms = 0;  // [ms since the Unix epoch]
};

// One run's record. append(), set_metrics() and end() are called on the session's thread with
// the session's lock held: each copies and returns, never blocks, never throws.
class RunTape {
 public:
  virtual ~RunTape() = default;

  // The frame of step `step` (0, 1, 2, ... in order), a copy. A frame the queue has no room for
  // is dropped, and the record is marked incomplete.
  virtual void append(long step, const Frame& frame) noexcept = 0;
  // Whether the recorder asks for the run's metrics (a batch before the one that takes the
  // run): a batch commits the frames that its metrics cover, so a record cut by a crash holds
  // the metrics of its last frame.
  virtual bool wants_metrics() const noexcept = 0;
  // The metrics after the first `steps` frames: those appended so far. A copy: the recorder's
  // thread makes their JSON.
  virtual void set_metrics(const RunMetrics& metrics, long steps) noexcept = 0;
  // The run ended in `state` ("finished", "stopped", "faulted") after `steps` frames with
  // `metrics_json`; `server_stopped` when the server stopped it (its stop_reason then says so).
  virtual void end(std::string_view state, std::shared_ptr<const std::string> metrics_json,
                   long steps, bool server_stopped) noexcept = 0;

  // Every frame before this step is on disk or lost for good: the session may forget it.
  virtual long settled_steps() const noexcept = 0;
  // More is queued than the recorder writes in a batch: a session at rate "max" (not bound to
  // real time) waits for the writer rather than growing the queue.
  virtual bool backlogged() const noexcept = 0;

  // The committed frames with from <= step < to, by step, as JSON text (append_frame_json()'s,
  // the same text as the streams sent of them); `visit` returns false
  // to stop. Runs on the caller's thread (a REST worker), never under the session's lock.
  // @throws std::exception when the record cannot be read.
  virtual void visit(long from, long to,
                     const std::function<bool(long step, std::string_view json)>& visit) = 0;
};

class RunSink {
 public:
  virtual ~RunSink() = default;
  // A run begins: its tape, never null. Does not block: the record's row is made by the
  // recorder's thread with the first batch.
  virtual std::shared_ptr<RunTape> begin(RunStart start) = 0;
};

}  // namespace ddrive::server
