// What ddrive keeps across restarts, in one SQLite database (WAL) in the data directory:
// robots, their keys, calibrations and identifications with their history, saved configurations,
// and run records with frames.
//
// The database holds the robots' keys, so its files are the owner's only (0600, set on open
// whatever the umask, and tightened on a database made before keys were kept).
//
// Thread-safe: every call takes the store's lock. Calibrations, identifications and key
// changes are committed
// with synchronous=FULL before the call returns, so a caller acknowledges only what is on disk;
// the rest uses synchronous=NORMAL (durable across a crash of the process, WAL's default
// trade-off for a power loss).
//
// Runs recorded as they go (the run recorder) write through a second connection with its own
// lock: commit_batch() syncs its WAL (synchronous=FULL, one fsync a batch) while readers on the
// first connection go on reading the last committed state (WAL's snapshot isolation), so a
// listing never waits for a recording's fsync.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "ddrive/core/calibration.h"
#include "ddrive/core/frame.h"
#include "ddrive/persistence/sqlite.h"

struct ZSTD_CCtx_s;  // <zstd.h>

namespace ddrive::persistence {

struct RobotRecord {
  std::string id;
  std::string transport;  // "tcp" or "serial"
  std::int64_t ticks_per_rev = 0;
  std::optional<double> wheel_radius;  // [m], as the robot announced it
  std::optional<double> half_track;    // [m]
  std::int64_t first_seen_ms = 0;      // [ms since the Unix epoch]
  std::int64_t last_seen_ms = 0;       // [ms since the Unix epoch]
};

// A robot's enrollment key, as the challenge uses it (robot/challenge.h).
struct RobotKey {
  std::string robot_id;
  std::string key_hex;          // lower-case hex
  std::int64_t created_ms = 0;  // [ms since the Unix epoch]
};

struct StoredCalibration {
  std::int64_t id = 0;
  std::string robot_id;
  std::int64_t created_ms = 0;  // [ms since the Unix epoch]
  CalibrationResult result;
  std::string meta_json;  // options and figures of the run, as JSON text
};

// An identification as GET /api/v1/robots/{id}/identification answers it (the document's
// JSON text, api::identification_to_json), with what the job drove and recorded.
struct StoredIdentification {
  std::int64_t id = 0;
  std::string robot_id;
  std::int64_t created_ms = 0;  // [ms since the Unix epoch]
  std::string document_json;
  std::string meta_json;  // the excitation's options and the record's line counts
};

struct SavedConfig {
  std::string name;
  std::string config_json;
  std::int64_t updated_ms = 0;  // [ms since the Unix epoch]
};

struct RunRecord {
  std::int64_t id = 0;
  std::string session_id;
  std::optional<std::string> robot_id;
  std::string config_json;
  std::string state;         // the session's last state
  std::string metrics_json;  // "{}" until the run ends
  std::int64_t started_ms = 0;
  std::optional<std::int64_t> ended_ms;
  std::int64_t frame_count = 0;
  std::string plant;       // "ideal", "constrained", "realistic", "robot": as the session named it
  std::int64_t bytes = 0;  // [B] the frames as stored (compressed)
  // Why frames are missing from the record (a failed write, a full queue); none when the
  // record holds every frame the run made.
  std::optional<std::string> incomplete;
};

// Frames [first_step, first_step + count) of one run: what the run recorder writes in one row,
// so that a frame costs a copy rather than a row. The recorder gives the frames themselves,
// stored as columns (frame_columns.h, codec 2); `lines` is the older form, the frames' JSON
// objects one a line (stored as one zstd frame, codec 1), used when `frames` is empty.
struct RunChunk {
  std::int64_t run_id = 0;
  std::int64_t first_step = 0;
  std::int64_t count = 0;
  std::string lines;          // `count` frame objects, each followed by '\n'
  std::vector<Frame> frames;  // `count` frames, or none
};

// What a recorded run's row becomes in a batch (each given field is set).
struct RunUpdate {
  std::int64_t run_id = 0;
  std::optional<std::string> metrics_json;  // the metrics at the last frame of the batch
  std::optional<std::string> state;         // the run's state once it ended
  std::optional<std::int64_t> ended_ms;
  std::optional<std::string> incomplete;  // why frames are missing (kept once set)
};

// One recorder batch: committed in one transaction, whole or not at all.
struct RunBatch {
  std::vector<RunChunk> chunks;
  std::vector<RunUpdate> updates;
  std::int64_t now_ms = 0;  // [ms since the Unix epoch] the batch's time, kept as `updated`
  // Runs being recorded, in this batch or not: the page cache keeps the last leaves of each
  // (a batch that holds some of them reads none back); 0: the runs in this batch.
  std::int64_t recording_runs = 0;
};

// How much of the data directory the run records may hold; the oldest ended runs go first.
struct RunRetention {
  std::int64_t max_runs = 0;   // 0: no limit
  std::int64_t max_bytes = 0;  // [B] of frames as stored, 0: no limit
};

// Which runs runs() lists: each given field must match (mode as the config says).
struct RunFilter {
  std::optional<std::string> mode;
  std::optional<std::string> plant;
  std::optional<std::string> robot;
  int limit = 100;  // the newest this many
};

struct RunFrame {
  std::int64_t step = 0;
  std::string frame_json;
};

class Store {
 public:
  // The schema this build writes; older databases are migrated forward on open.
  static int latest_schema_version();

  // Opens (creating when absent) `data_dir`/ddrive.sqlite3, owner-only, and migrates it.
  // @throws SqliteError when SQLite fails.
  // @throws std::runtime_error for a database newer than this build, or one whose file mode
  //         cannot be set.
  explicit Store(const std::filesystem::path& data_dir);

  static std::filesystem::path database_path(const std::filesystem::path& data_dir);
  int schema_version();
  // "ok", or what PRAGMA integrity_check found.
  std::string integrity_check();

  // Robots.
  void upsert_robot(const RobotRecord& robot);
  std::vector<RobotRecord> robots();
  // With its calibrations, identifications and key.
  bool delete_robot(const std::string& id);

  // Keys, one per robot id (a robot may be enrolled before it ever connected). Committed
  // (synchronous=FULL) before the call returns.
  void set_robot_key(const RobotKey& key);  // replaces the id's key
  bool delete_robot_key(const std::string& robot_id);
  std::vector<RobotKey> robot_keys();  // by id

  // Calibrations: returns the new calibration's id once it is committed (synchronous=FULL).
  std::int64_t add_calibration(const std::string& robot_id, const CalibrationResult& result,
                               std::int64_t created_ms, const std::string& meta_json = "{}");
  std::optional<StoredCalibration> latest_calibration(const std::string& robot_id);
  // Newest first.
  std::vector<StoredCalibration> calibrations(const std::string& robot_id, int limit = 100);

  // Identifications, as calibrations: returns the new one's id once it is committed
  // (synchronous=FULL).
  std::int64_t add_identification(const std::string& robot_id, const std::string& document_json,
                                  std::int64_t created_ms, const std::string& meta_json = "{}");
  std::optional<StoredIdentification> latest_identification(const std::string& robot_id);
  // Newest first.
  std::vector<StoredIdentification> identifications(const std::string& robot_id, int limit = 100);

  // Saved configurations, by name.
  void save_config(const std::string& name, const std::string& config_json, std::int64_t now_ms);
  std::optional<SavedConfig> config(const std::string& name);
  std::vector<SavedConfig> configs();
  bool delete_config(const std::string& name);

  // Run records.
  std::int64_t begin_run(const std::string& session_id, const std::optional<std::string>& robot_id,
                         const std::string& config_json, std::int64_t started_ms);
  void append_frames(std::int64_t run_id, const std::vector<RunFrame>& frames);
  void finish_run(std::int64_t run_id, const std::string& state, const std::string& metrics_json,
                  std::int64_t ended_ms);
  // A whole run at once, in one transaction: readers see it complete or not at all. With
  // `keep` > 0, the same transaction deletes all but the `keep` newest runs (and their frames),
  // so that the data directory does not grow without bound.
  std::int64_t record_run(const RunRecord& run, const std::vector<RunFrame>& frames,
                          std::int64_t keep = 0);
  std::vector<RunRecord> runs(const RunFilter& filter = {});  // newest first
  std::optional<RunRecord> run(std::int64_t run_id);
  // Frames with from_step <= step <= to_step, by step; a run recorded as it went is read from
  // its chunks, so this holds every frame committed so far.
  std::vector<RunFrame> run_frames(std::int64_t run_id, std::int64_t from_step = 0,
                                   std::int64_t to_step = INT64_MAX);
  // The same frames one at a time, without holding them all: `visit` returns false to stop.
  // The store's lock is held meanwhile: `visit` must not call the store.
  void visit_frames(std::int64_t run_id, std::int64_t from_step, std::int64_t to_step,
                    const std::function<bool(std::int64_t step, std::string_view json)>& visit);

  // Recording as it goes, on the recording connection (see above). A run opened here is
  // "running" until a batch ends it.
  std::int64_t open_run(const RunRecord& run);
  // The same for several runs in one transaction (one fsync); their ids in order.
  std::vector<std::int64_t> open_runs(const std::vector<RunRecord>& runs);
  // One transaction with synchronous=FULL: the chunks, the counts and bytes they add to their
  // runs, the updates, then the retention. @throws SqliteError (the transaction rolled back:
  // nothing of the batch is in the record).
  void commit_batch(const RunBatch& batch, const RunRetention& retention = {});
  // At start: runs still "running" were cut by a crash or a kill. Each becomes "stopped" with
  // stop_reason "server_stopped" in its metrics (the metrics of its last committed frame), and
  // ends at its last batch's time. Returns how many.
  int close_interrupted_runs();
  // [B] the frame text of every run.
  std::int64_t recorded_bytes();
  // The pages the recording connection has written to the WAL since it opened (SQLite's
  // SQLITE_DBSTATUS_CACHE_WRITE; the checkpoints' copies not counted): what a layout costs the
  // disk, for the recording benchmark.
  std::int64_t recording_pages_written();
  // Makes the recording connection's writes fail as on a full disk once the file holds
  // `pages` pages (SQLite's max_page_count); 0 lifts it. For tests of a failed write.
  void limit_pages_for_test(std::int64_t pages);

  // Applies the migrations up to `version` only; for tests of the migration path.
  static void migrate_for_test(const std::filesystem::path& data_dir, int version);

 private:
  static void migrate(Database& db, int target);
  RunRecord read_run(Statement& s);
  // Sets `runs` and `bytes` [B] to every run's, this batch's `batch_bytes` included, under
  // recording_mutex_ and in the batch's transaction; returns the data_version they are of.
  std::int64_t recorded_totals(std::int64_t batch_bytes, std::int64_t& runs, std::int64_t& bytes);

  std::mutex mutex_;
  Database db_;
  std::mutex recording_mutex_;  // taken without mutex_, never with it
  Database recording_db_;
  // The batches' zstd context, columns and output, reused under recording_mutex_ (a context
  // costs more to make than to compress a chunk with).
  std::unique_ptr<ZSTD_CCtx_s, void (*)(ZSTD_CCtx_s*)> compressor_;
  std::string columns_;
  std::string compressed_;
  // The runs' count and bytes as of the recording connection's last commit, for the
  // retention; valid while no other connection has committed (its data_version unchanged).
  struct RunTotals {
    std::int64_t data_version = 0;
    std::int64_t runs = 0;
    std::int64_t bytes = 0;  // [B]
  };
  std::optional<RunTotals> totals_;
  std::int64_t recording_cache_pages_ = 0;  // the recording connection's cache_size
  // The batches' statements, prepared on the first batch (under recording_mutex_).
  std::optional<Statement> insert_chunk_statement_;
  std::optional<Statement> update_run_statement_;
  std::optional<Statement> data_version_statement_;
};

}  // namespace ddrive::persistence
