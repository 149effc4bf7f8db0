#include "ddrive/persistence/store.h"

#include <fcntl.h>
#include <sqlite3.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zstd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string_view>
#include <vector>

#include "ddrive/api/calibration_json.h"
#include "ddrive/api/frame_codec.h"
#include "ddrive/persistence/frame_columns.h"
#include "ddrive/persistence/wal_write_buffer.h"

namespace ddrive::persistence {
namespace {

// Each migration moves the schema from version i to i + 1; never edit one once released.
// The schema whose chunks are in the order they were written (migration 8).
constexpr int kChunksInWrittenOrder = 8;

constexpr std::array<std::string_view, 8> kMigrations = {
    // 1: the first schema.
    R"sql(
      CREATE TABLE robots (
        id TEXT PRIMARY KEY,
        transport TEXT NOT NULL,
        ticks_per_rev INTEGER NOT NULL,
        wheel_radius REAL,
        half_track REAL,
        first_seen_ms INTEGER NOT NULL,
        last_seen_ms INTEGER NOT NULL
      );
      CREATE TABLE calibrations (
        id INTEGER PRIMARY KEY AUTOINCREMENT,
        robot_id TEXT NOT NULL,
        created_ms INTEGER NOT NULL,
        result_json TEXT NOT NULL
      );
      CREATE INDEX calibrations_by_robot ON calibrations (robot_id, id);
      CREATE TABLE configs (
        name TEXT PRIMARY KEY,
        config_json TEXT NOT NULL,
        updated_ms INTEGER NOT NULL
      );
      CREATE TABLE runs (
        id INTEGER PRIMARY KEY AUTOINCREMENT,
        session_id TEXT NOT NULL,
        robot_id TEXT,
        config_json TEXT NOT NULL,
        state TEXT NOT NULL,
        metrics_json TEXT NOT NULL DEFAULT '{}',
        started_ms INTEGER NOT NULL,
        ended_ms INTEGER
      );
      CREATE TABLE run_frames (
        run_id INTEGER NOT NULL REFERENCES runs (id) ON DELETE CASCADE,
        step INTEGER NOT NULL,
        frame_json TEXT NOT NULL,
        PRIMARY KEY (run_id, step)
      ) WITHOUT ROWID;
    )sql",
    // 2: what the calibration run measured and with which options, beside its result.
    R"sql(
      ALTER TABLE calibrations ADD COLUMN meta_json TEXT NOT NULL DEFAULT '{}';
      CREATE INDEX runs_by_session ON runs (session_id);
    )sql",
    // 3: the plant each run ran on, as its session named it; older runs get what their config
    // and robot say (a plant object is the realistic plant; '' where the config is not JSON).
    R"sql(
      ALTER TABLE runs ADD COLUMN plant TEXT NOT NULL DEFAULT '';
      UPDATE runs SET plant = CASE
        WHEN robot_id IS NOT NULL THEN 'robot'
        WHEN NOT json_valid(config_json) THEN ''
        WHEN json_type(config_json, '$.plant') = 'object' THEN 'realistic'
        WHEN json_extract(config_json, '$.constraints.enabled') = 1 THEN 'constrained'
        ELSE 'ideal' END;
    )sql",
    // 4: enrollment keys, apart from the robots table: a robot may be enrolled before it
    // first connects.
    R"sql(
      CREATE TABLE robot_keys (
        robot_id TEXT PRIMARY KEY,
        key_hex TEXT NOT NULL,
        created_ms INTEGER NOT NULL
      );
    )sql",
    // 5: runs recorded as they go, a chunk of frames a row; each run keeps its frame count and
    // bytes (for the list and the retention), why it is incomplete, and its last batch's time.
    R"sql(
      CREATE TABLE run_chunks (
        run_id INTEGER NOT NULL REFERENCES runs (id) ON DELETE CASCADE,
        first_step INTEGER NOT NULL,
        count INTEGER NOT NULL,
        lines TEXT NOT NULL,
        PRIMARY KEY (run_id, first_step)
      ) WITHOUT ROWID;
      ALTER TABLE runs ADD COLUMN frames INTEGER NOT NULL DEFAULT 0;
      ALTER TABLE runs ADD COLUMN bytes INTEGER NOT NULL DEFAULT 0;
      ALTER TABLE runs ADD COLUMN incomplete TEXT;
      ALTER TABLE runs ADD COLUMN updated_ms INTEGER;
      UPDATE runs SET
        frames = (SELECT COUNT(*) FROM run_frames f WHERE f.run_id = runs.id),
        bytes = (SELECT COALESCE(SUM(LENGTH(frame_json)), 0) FROM run_frames f
                 WHERE f.run_id = runs.id);
      CREATE INDEX runs_by_state ON runs (state);
    )sql",
    // 6: identifications with their history, as calibrations.
    R"sql(
      CREATE TABLE identifications (
        id INTEGER PRIMARY KEY AUTOINCREMENT,
        robot_id TEXT NOT NULL,
        created_ms INTEGER NOT NULL,
        document_json TEXT NOT NULL,
        meta_json TEXT NOT NULL DEFAULT '{}'
      );
      CREATE INDEX identifications_by_robot ON identifications (robot_id, id);
    )sql",
    // 7: a chunk's frames may be stored as one zstd frame of its lines (codec 1); 0 is the text.
    R"sql(
      ALTER TABLE run_chunks ADD COLUMN codec INTEGER NOT NULL DEFAULT 0;
    )sql",
    // 8: chunks in the order they were written (a rowid), found by run through an index. Keyed
    // by run, each batch inserted its runs' chunks into as many leaves, one page written (to the
    // WAL, and again by the checkpoint) for each chunk of about 1 KiB. In rowid order a batch's
    // chunks fill the table's last pages, and only the index's small entries go by run:
    // RecordPaced 0.33 of the CPU with runs of 120 s (tests/bench/RESULTS.md). The chunks of
    // schema 7 are moved first, a run a transaction (move_chunks_in_written_order); this is
    // the last step, in the migration's transaction.
    R"sql(
      DROP TABLE run_chunks;
      ALTER TABLE run_chunks_in_order RENAME TO run_chunks;
      CREATE UNIQUE INDEX run_chunks_by_run ON run_chunks (run_id, first_step);
    )sql",
};

// The codecs of run_chunks.lines (the column has no schema of its own: a chunk says how it is
// stored, so the chunks of older builds read beside the new ones).
constexpr std::int64_t kChunkText = 0;  // the frames' JSON, one a line
constexpr std::int64_t kChunkZstd = 1;  // the same text as one zstd frame
// The frames as columns (frame_columns.h), one zstd frame.
constexpr std::int64_t kChunkColumns = 2;
// zstd's fastest level: frames of one run repeat their keys, so even it stores them in about a
// sixth of their text, and it costs less CPU than writing the pages it saves. The columns'
// planes are mostly runs of zeros, which every level finds.
constexpr int kChunkZstdLevel = 1;
// The columns' chunks at level -1 (zstd's first "fast" level): chunks of a run's last 0.75 s
// (2 to 6 KiB of columns) compressed to the same size as at level 1 and 2.9 times as fast
// (`zstd -b -B3248` on chunks of a recorded run: 14,207 B of 37,144 at both, 241 against
// 700 MB/s); level 1's matchfinder costs more than it finds in planes of XORed bits.
constexpr int kColumnsZstdLevel = -1;

// A new database's page size [B]. With the chunks keyed by run (schema 7), a chunk of a run at
// 20 Hz (1 to 1.6 KiB) was above the most a 4 KiB page's index B-tree keeps in its leaf (about
// 1,000 B), so each went with an overflow page of its own: RecordPaced 0.71 to 0.72 of the CPU
// at 4 KiB. In written order (schema 8) 8 KiB is still 0.83 to 0.98 of 4 KiB's CPU, for 8 KiB
// more RSS a session at 2,000 (tests/bench/RESULTS.md). A database made with other pages keeps
// them (WAL mode cannot change them), and works as before.
constexpr int kNewDatabasePageSize = 8192;

// The recording connection's page cache: 128 pages (1 MiB at kNewDatabasePageSize) and 2 a
// run recording (the index leaf with its last chunk's entry, and its row's leaf of runs). A
// third page a run took 3 KiB more of RSS a session at 2,000 runs and no CPU off RecordPaced;
// one page a run took 8 KiB less and cost 1.41x the CPU once the runs were 5 minutes long
// (their index entries past a leaf each).
constexpr std::int64_t kRecordingCachePages = 128;
constexpr std::int64_t kCachePagesPerRun = 2;

void free_compressor(ZSTD_CCtx* context) { ZSTD_freeCCtx(context); }

// `lines` as one zstd frame, in `out` (reused); the view is into `out`.
std::string_view compress_chunk(ZSTD_CCtx* context, std::string_view lines, std::string& out,
                                int level = kChunkZstdLevel) {
  out.resize(ZSTD_compressBound(lines.size()));
  const std::size_t size =
      ZSTD_compressCCtx(context, out.data(), out.size(), lines.data(), lines.size(), level);
  if (ZSTD_isError(size)) {
    throw std::runtime_error(std::string("compressing a chunk of frames: ") +
                             ZSTD_getErrorName(size));
  }
  return std::string_view(out.data(), size);
}

// A stored zstd chunk's lines, in `out` (reused); the view is into `out`.
std::string_view decompress_chunk(std::string_view stored, std::string& out) {
  const unsigned long long size = ZSTD_getFrameContentSize(stored.data(), stored.size());
  if (size == ZSTD_CONTENTSIZE_ERROR || size == ZSTD_CONTENTSIZE_UNKNOWN) {
    throw std::runtime_error("a stored chunk of frames is not a zstd frame");
  }
  out.resize(static_cast<std::size_t>(size));
  const std::size_t got = ZSTD_decompress(out.data(), out.size(), stored.data(), stored.size());
  if (ZSTD_isError(got) || got != out.size()) {
    throw std::runtime_error("a stored chunk of frames does not decompress");
  }
  return std::string_view(out);
}

// The database and its WAL and shared-memory files, created 0600 or tightened to it. SQLite
// creates the WAL and -shm files with the database file's mode, so the database is made first.
void restrict_to_owner(const std::filesystem::path& database) {
  const int fd = ::open(database.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, S_IRUSR | S_IWUSR);
  if (fd < 0) {
    throw std::runtime_error("open " + database.string() + ": " + std::strerror(errno));
  }
  const int rc = ::fchmod(fd, S_IRUSR | S_IWUSR);
  const int error = errno;
  ::close(fd);
  if (rc != 0) {
    throw std::runtime_error("chmod " + database.string() + ": " + std::strerror(error));
  }
  for (const char* suffix : {"-wal", "-shm"}) {
    const std::string side = database.string() + suffix;
    ::chmod(side.c_str(), S_IRUSR | S_IWUSR);  // absent until SQLite makes them: fine
  }
}

// synchronous=FULL for one transaction: it syncs the WAL at the commit, so what the caller
// acknowledges survives a power loss. NORMAL again afterwards.
class FullSync {
 public:
  explicit FullSync(Database& db) : db_(db) { db_.exec("PRAGMA synchronous=FULL"); }
  ~FullSync() {
    try {
      db_.exec("PRAGMA synchronous=NORMAL");
    } catch (...) {  // the next FULL transaction sets it again
    }
  }
  FullSync(const FullSync&) = delete;
  FullSync& operator=(const FullSync&) = delete;

 private:
  Database& db_;
};

int user_version(Database& db) {
  auto s = db.prepare("PRAGMA user_version");
  return s.step() ? static_cast<int>(s.column_int(0)) : 0;
}

void configure(Database& db) {
  // Before WAL mode: SQLite takes a page size only for a database without pages yet.
  db.exec("PRAGMA page_size=" + std::to_string(kNewDatabasePageSize));
  db.exec("PRAGMA journal_mode=WAL");
  db.exec("PRAGMA synchronous=NORMAL");
  db.exec("PRAGMA foreign_keys=ON");
}

StoredCalibration read_calibration(Statement& s) {
  StoredCalibration c;
  c.id = s.column_int(0);
  c.robot_id = s.column_text(1);
  c.created_ms = s.column_int(2);
  c.result = api::calibration_from_json(nlohmann::json::parse(s.column_text(3)));
  c.meta_json = s.column_text(4);
  return c;
}

}  // namespace

// Migration 8's move (kMigrations[7]): schema 7's chunks into a table in rowid order, run by
// run, so that an older run still reads from adjacent pages. A run a transaction, each moved
// whole and deleted from the old table in it: the WAL holds one run's pages at a time (not the
// whole file's), and the pages freed are the next run's. A move cut short (a kill) goes on
// from the runs left at the next start: the schema is still 7 until the last step. A chunk of
// no run (none is, with the foreign key) is not moved.
void move_chunks_in_written_order(Database& db) {
  db.exec(R"sql(
    CREATE TABLE IF NOT EXISTS run_chunks_in_order (
      id INTEGER PRIMARY KEY,
      run_id INTEGER NOT NULL REFERENCES runs (id) ON DELETE CASCADE,
      first_step INTEGER NOT NULL,
      count INTEGER NOT NULL,
      lines TEXT NOT NULL,
      codec INTEGER NOT NULL DEFAULT 0
    )
  )sql");
  for (;;) {
    auto next = db.prepare("SELECT MIN(run_id) FROM run_chunks");
    if (!next.step() || next.column_is_null(0)) break;
    const std::int64_t run_id = next.column_int(0);
    next.reset();
    Transaction transaction(db);
    db.prepare(
          "INSERT INTO run_chunks_in_order (run_id, first_step, count, lines, codec) "
          "SELECT run_id, first_step, count, lines, codec FROM run_chunks WHERE run_id = ?1 "
          "AND EXISTS (SELECT 1 FROM runs WHERE id = ?1) ORDER BY first_step")
        .bind(1, run_id)
        .run();
    db.prepare("DELETE FROM run_chunks WHERE run_id = ?1").bind(1, run_id).run();
    transaction.commit();
  }
}

int Store::latest_schema_version() { return static_cast<int>(kMigrations.size()); }

std::filesystem::path Store::database_path(const std::filesystem::path& data_dir) {
  return data_dir / "ddrive.sqlite3";
}

void Store::migrate(Database& db, int target) {
  const int current = user_version(db);
  if (current > latest_schema_version()) {
    throw std::runtime_error("database schema version " + std::to_string(current) +
                             " is newer than this build's " +
                             std::to_string(latest_schema_version()));
  }
  for (int version = current; version < target; ++version) {
    if (version + 1 == kChunksInWrittenOrder) move_chunks_in_written_order(db);
    Transaction transaction(db);
    db.exec(kMigrations[static_cast<std::size_t>(version)]);
    db.exec("PRAGMA user_version = " + std::to_string(version + 1));
    transaction.commit();
  }
}

void Store::migrate_for_test(const std::filesystem::path& data_dir, int version) {
  std::filesystem::create_directories(data_dir);
  Database db(database_path(data_dir));
  configure(db);
  migrate(db, version);
}

Store::Store(const std::filesystem::path& data_dir)
    : db_((std::filesystem::create_directories(data_dir),
           restrict_to_owner(database_path(data_dir)), database_path(data_dir))),
      // Its WAL writes gathered, a batch's frames in a few pwrites rather than two a page.
      recording_db_(database_path(data_dir), wal_write_buffer_vfs()),
      compressor_(ZSTD_createCCtx(), free_compressor) {
  if (!compressor_) throw std::runtime_error("out of memory for the recording's compressor");
  configure(db_);
  migrate(db_, latest_schema_version());
  configure(recording_db_);
  // Its own connection: every batch syncs the WAL at its commit, so a batch acknowledged is
  // on disk even through a power loss; one fsync a batch, whatever the frames in it.
  recording_db_.exec("PRAGMA synchronous=FULL");
  // A batch appends its chunks at the end of run_chunks, and for each run in it adds an entry
  // to the index's leaf of that run and updates its row of runs: those pages and the paths to
  // them are what it reads back. A cache below a batch's pages (256 KiB: 64 pages) reads them
  // back from the WAL again and again, a pread a page (43,000 for 200,000 frames at rate max,
  // 7,000 with 1 MiB, a third of the writer's CPU); more, for one run, would hold pages
  // written once. commit_batch() adds pages for each run recording.
  recording_db_.exec("PRAGMA cache_size=" + std::to_string(kRecordingCachePages));
  recording_cache_pages_ = kRecordingCachePages;
  // Every batch rewrites the index leaf of each run it records (the index is keyed by run): a
  // checkpoint every 1,000 pages (SQLite's default) copied each such leaf to the file about
  // once per batch at 2,000 runs; every 4,000 pages (32 MiB of WAL at 8 KiB) copies each once
  // per few batches (RecordPaced 0.94-0.97 of the CPU with 1,000).
  recording_db_.exec("PRAGMA wal_autocheckpoint=4000");
}

int Store::schema_version() {
  std::lock_guard lock(mutex_);
  return user_version(db_);
}

std::string Store::integrity_check() {
  std::lock_guard lock(mutex_);
  auto s = db_.prepare("PRAGMA integrity_check");
  std::string result;
  while (s.step()) {
    if (!result.empty()) result += "; ";
    result += s.column_text(0);
  }
  return result;
}

// --- robots ------------------------------------------------------------------------------

void Store::upsert_robot(const RobotRecord& r) {
  std::lock_guard lock(mutex_);
  auto s = db_.prepare(
      "INSERT INTO robots (id, transport, ticks_per_rev, wheel_radius, half_track, first_seen_ms, "
      "last_seen_ms) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7) ON CONFLICT (id) DO UPDATE SET "
      "transport = ?2, ticks_per_rev = ?3, wheel_radius = ?4, half_track = ?5, last_seen_ms = ?7");
  s.bind(1, std::string_view(r.id)).bind(2, std::string_view(r.transport)).bind(3, r.ticks_per_rev);
  r.wheel_radius ? s.bind(4, *r.wheel_radius) : s.bind_null(4);
  r.half_track ? s.bind(5, *r.half_track) : s.bind_null(5);
  s.bind(6, r.first_seen_ms).bind(7, r.last_seen_ms);
  s.run();
}

std::vector<RobotRecord> Store::robots() {
  std::lock_guard lock(mutex_);
  auto s = db_.prepare(
      "SELECT id, transport, ticks_per_rev, wheel_radius, half_track, first_seen_ms, last_seen_ms "
      "FROM robots ORDER BY id");
  std::vector<RobotRecord> out;
  while (s.step()) {
    RobotRecord r;
    r.id = s.column_text(0);
    r.transport = s.column_text(1);
    r.ticks_per_rev = s.column_int(2);
    if (!s.column_is_null(3)) r.wheel_radius = s.column_double(3);
    if (!s.column_is_null(4)) r.half_track = s.column_double(4);
    r.first_seen_ms = s.column_int(5);
    r.last_seen_ms = s.column_int(6);
    out.push_back(std::move(r));
  }
  return out;
}

bool Store::delete_robot(const std::string& id) {
  std::lock_guard lock(mutex_);
  Transaction transaction(db_);
  db_.prepare("DELETE FROM calibrations WHERE robot_id = ?1").bind(1, std::string_view(id)).run();
  db_.prepare("DELETE FROM identifications WHERE robot_id = ?1")
      .bind(1, std::string_view(id))
      .run();
  db_.prepare("DELETE FROM robot_keys WHERE robot_id = ?1").bind(1, std::string_view(id)).run();
  const bool had_key = db_.changes() > 0;
  db_.prepare("DELETE FROM robots WHERE id = ?1").bind(1, std::string_view(id)).run();
  const bool deleted = db_.changes() > 0 || had_key;
  transaction.commit();
  return deleted;
}

// --- keys --------------------------------------------------------------------------------

void Store::set_robot_key(const RobotKey& key) {
  std::lock_guard lock(mutex_);
  FullSync full(db_);
  db_.prepare(
         "INSERT INTO robot_keys (robot_id, key_hex, created_ms) VALUES (?1, ?2, ?3) "
         "ON CONFLICT (robot_id) DO UPDATE SET key_hex = ?2, created_ms = ?3")
      .bind(1, std::string_view(key.robot_id))
      .bind(2, std::string_view(key.key_hex))
      .bind(3, key.created_ms)
      .run();
}

bool Store::delete_robot_key(const std::string& robot_id) {
  std::lock_guard lock(mutex_);
  FullSync full(db_);
  db_.prepare("DELETE FROM robot_keys WHERE robot_id = ?1")
      .bind(1, std::string_view(robot_id))
      .run();
  return db_.changes() > 0;
}

std::vector<RobotKey> Store::robot_keys() {
  std::lock_guard lock(mutex_);
  auto s = db_.prepare("SELECT robot_id, key_hex, created_ms FROM robot_keys ORDER BY robot_id");
  std::vector<RobotKey> out;
  while (s.step()) out.push_back({s.column_text(0), s.column_text(1), s.column_int(2)});
  return out;
}

// --- calibrations ------------------------------------------------------------------------

std::int64_t Store::add_calibration(const std::string& robot_id, const CalibrationResult& result,
                                    std::int64_t created_ms, const std::string& meta_json) {
  const std::string result_json = api::calibration_to_json(result).dump();
  std::lock_guard lock(mutex_);
  FullSync full(db_);  // an acknowledged calibration survives a power loss
  Transaction transaction(db_);
  db_.prepare(
         "INSERT INTO calibrations (robot_id, created_ms, result_json, meta_json) "
         "VALUES (?1, ?2, ?3, ?4)")
      .bind(1, std::string_view(robot_id))
      .bind(2, created_ms)
      .bind(3, std::string_view(result_json))
      .bind(4, std::string_view(meta_json))
      .run();
  const std::int64_t id = db_.last_insert_rowid();
  transaction.commit();
  return id;
}

std::optional<StoredCalibration> Store::latest_calibration(const std::string& robot_id) {
  auto all = calibrations(robot_id, 1);
  if (all.empty()) return std::nullopt;
  return std::move(all.front());
}

std::vector<StoredCalibration> Store::calibrations(const std::string& robot_id, int limit) {
  std::lock_guard lock(mutex_);
  auto s = db_.prepare(
      "SELECT id, robot_id, created_ms, result_json, meta_json FROM calibrations "
      "WHERE robot_id = ?1 ORDER BY id DESC LIMIT ?2");
  s.bind(1, std::string_view(robot_id)).bind(2, limit);
  std::vector<StoredCalibration> out;
  while (s.step()) out.push_back(read_calibration(s));
  return out;
}

// --- identifications ---------------------------------------------------------------------

std::int64_t Store::add_identification(const std::string& robot_id,
                                       const std::string& document_json, std::int64_t created_ms,
                                       const std::string& meta_json) {
  std::lock_guard lock(mutex_);
  FullSync full(db_);  // an acknowledged identification survives a power loss
  Transaction transaction(db_);
  db_.prepare(
         "INSERT INTO identifications (robot_id, created_ms, document_json, meta_json) "
         "VALUES (?1, ?2, ?3, ?4)")
      .bind(1, std::string_view(robot_id))
      .bind(2, created_ms)
      .bind(3, std::string_view(document_json))
      .bind(4, std::string_view(meta_json))
      .run();
  const std::int64_t id = db_.last_insert_rowid();
  transaction.commit();
  return id;
}

std::optional<StoredIdentification> Store::latest_identification(const std::string& robot_id) {
  auto all = identifications(robot_id, 1);
  if (all.empty()) return std::nullopt;
  return std::move(all.front());
}

std::vector<StoredIdentification> Store::identifications(const std::string& robot_id, int limit) {
  std::lock_guard lock(mutex_);
  auto s = db_.prepare(
      "SELECT id, robot_id, created_ms, document_json, meta_json FROM identifications "
      "WHERE robot_id = ?1 ORDER BY id DESC LIMIT ?2");
  s.bind(1, std::string_view(robot_id)).bind(2, limit);
  std::vector<StoredIdentification> out;
  while (s.step()) {
    out.push_back(
        {s.column_int(0), s.column_text(1), s.column_int(2), s.column_text(3), s.column_text(4)});
  }
  return out;
}

// --- configs -----------------------------------------------------------------------------

void Store::save_config(const std::string& name, const std::string& config_json,
                        std::int64_t now_ms) {
  std::lock_guard lock(mutex_);
  db_.prepare(
         "INSERT INTO configs (name, config_json, updated_ms) VALUES (?1, ?2, ?3) "
         "ON CONFLICT (name) DO UPDATE SET config_json = ?2, updated_ms = ?3")
      .bind(1, std::string_view(name))
      .bind(2, std::string_view(config_json))
      .bind(3, now_ms)
      .run();
}

std::optional<SavedConfig> Store::config(const std::string& name) {
  std::lock_guard lock(mutex_);
  auto s = db_.prepare("SELECT name, config_json, updated_ms FROM configs WHERE name = ?1");
  s.bind(1, std::string_view(name));
  if (!s.step()) return std::nullopt;
  return SavedConfig{s.column_text(0), s.column_text(1), s.column_int(2)};
}

std::vector<SavedConfig> Store::configs() {
  std::lock_guard lock(mutex_);
  auto s = db_.prepare("SELECT name, config_json, updated_ms FROM configs ORDER BY name");
  std::vector<SavedConfig> out;
  while (s.step()) out.push_back({s.column_text(0), s.column_text(1), s.column_int(2)});
  return out;
}

bool Store::delete_config(const std::string& name) {
  std::lock_guard lock(mutex_);
  db_.prepare("DELETE FROM configs WHERE name = ?1").bind(1, std::string_view(name)).run();
  return db_.changes() > 0;
}

// --- runs --------------------------------------------------------------------------------

std::int64_t Store::begin_run(const std::string& session_id,
                              const std::optional<std::string>& robot_id,
                              const std::string& config_json, std::int64_t started_ms) {
  std::lock_guard lock(mutex_);
  db_.prepare(
         "INSERT INTO runs (session_id, robot_id, config_json, state, started_ms) "
         "VALUES (?1, ?2, ?3, 'running', ?4)")
      .bind(1, std::string_view(session_id))
      .bind(2, robot_id)
      .bind(3, std::string_view(config_json))
      .bind(4, started_ms)
      .run();
  return db_.last_insert_rowid();
}

void Store::append_frames(std::int64_t run_id, const std::vector<RunFrame>& frames) {
  if (frames.empty()) return;
  std::lock_guard lock(mutex_);
  Transaction transaction(db_);
  auto s = db_.prepare(
      "INSERT OR REPLACE INTO run_frames (run_id, step, frame_json) VALUES (?1, ?2, ?3)");
  for (const RunFrame& frame : frames) {
    s.bind(1, run_id).bind(2, frame.step).bind(3, std::string_view(frame.frame_json));
    s.run();
  }
  db_.prepare(
         "UPDATE runs SET frames = (SELECT COUNT(*) FROM run_frames WHERE run_id = ?1), "
         "bytes = (SELECT COALESCE(SUM(LENGTH(frame_json)), 0) FROM run_frames WHERE run_id = ?1) "
         "WHERE id = ?1")
      .bind(1, run_id)
      .run();
  transaction.commit();
}

void Store::finish_run(std::int64_t run_id, const std::string& state,
                       const std::string& metrics_json, std::int64_t ended_ms) {
  std::lock_guard lock(mutex_);
  db_.prepare("UPDATE runs SET state = ?2, metrics_json = ?3, ended_ms = ?4 WHERE id = ?1")
      .bind(1, run_id)
      .bind(2, std::string_view(state))
      .bind(3, std::string_view(metrics_json))
      .bind(4, ended_ms)
      .run();
}

std::int64_t Store::record_run(const RunRecord& run, const std::vector<RunFrame>& frames,
                               std::int64_t keep) {
  std::lock_guard lock(mutex_);
  Transaction transaction(db_);
  auto insert = db_.prepare(
      "INSERT INTO runs (session_id, robot_id, config_json, state, metrics_json, started_ms, "
      "ended_ms, plant, frames, bytes) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10)");
  insert.bind(1, std::string_view(run.session_id))
      .bind(2, run.robot_id)
      .bind(3, std::string_view(run.config_json))
      .bind(4, std::string_view(run.state))
      .bind(5, std::string_view(run.metrics_json))
      .bind(6, run.started_ms);
  run.ended_ms ? insert.bind(7, *run.ended_ms) : insert.bind_null(7);
  insert.bind(8, std::string_view(run.plant));
  std::int64_t bytes = 0;
  for (const RunFrame& frame : frames) bytes += static_cast<std::int64_t>(frame.frame_json.size());
  insert.bind(9, static_cast<std::int64_t>(frames.size())).bind(10, bytes);
  insert.run();
  const std::int64_t id = db_.last_insert_rowid();
  auto s = db_.prepare("INSERT INTO run_frames (run_id, step, frame_json) VALUES (?1, ?2, ?3)");
  for (const RunFrame& frame : frames) {
    s.bind(1, id).bind(2, frame.step).bind(3, std::string_view(frame.frame_json));
    s.run();
  }
  if (keep > 0) {
    // Ids only grow (AUTOINCREMENT), so the newest runs have the largest; the frames of the
    // runs deleted go by the foreign key's ON DELETE CASCADE.
    db_.prepare("DELETE FROM runs WHERE id NOT IN (SELECT id FROM runs ORDER BY id DESC LIMIT ?1)")
        .bind(1, keep)
        .run();
  }
  transaction.commit();
  return id;
}

RunRecord Store::read_run(Statement& s) {
  RunRecord r;
  r.id = s.column_int(0);
  r.session_id = s.column_text(1);
  if (!s.column_is_null(2)) r.robot_id = s.column_text(2);
  r.config_json = s.column_text(3);
  r.state = s.column_text(4);
  r.metrics_json = s.column_text(5);
  r.started_ms = s.column_int(6);
  if (!s.column_is_null(7)) r.ended_ms = s.column_int(7);
  r.frame_count = s.column_int(8);
  r.plant = s.column_text(9);
  r.bytes = s.column_int(10);
  if (!s.column_is_null(11)) r.incomplete = s.column_text(11);
  return r;
}

namespace {
constexpr std::string_view kRunColumns =
    "SELECT id, session_id, robot_id, config_json, state, metrics_json, started_ms, ended_ms, "
    "frames, plant, bytes, incomplete FROM runs ";
}

std::vector<RunRecord> Store::runs(const RunFilter& filter) {
  std::lock_guard lock(mutex_);
  // A NULL parameter matches every run.
  auto s = db_.prepare(std::string(kRunColumns) +
                       "WHERE (?1 IS NULL OR CASE WHEN json_valid(config_json) THEN "
                       "json_extract(config_json, '$.mode') END = ?1) "
                       "AND (?2 IS NULL OR plant = ?2) AND (?3 IS NULL OR robot_id = ?3) "
                       "ORDER BY id DESC LIMIT ?4");
  s.bind(1, filter.mode).bind(2, filter.plant).bind(3, filter.robot).bind(4, filter.limit);
  std::vector<RunRecord> out;
  while (s.step()) out.push_back(read_run(s));
  return out;
}

std::optional<RunRecord> Store::run(std::int64_t run_id) {
  std::lock_guard lock(mutex_);
  auto s = db_.prepare(std::string(kRunColumns) + "WHERE id = ?1");
  s.bind(1, run_id);
  if (!s.step()) return std::nullopt;
  return read_run(s);
}

std::vector<RunFrame> Store::run_frames(std::int64_t run_id, std::int64_t from_step,
                                        std::int64_t to_step) {
  std::vector<RunFrame> out;
  visit_frames(run_id, from_step, to_step, [&out](std::int64_t step, std::string_view json) {
    out.push_back({step, std::string(json)});
    return true;
  });
  return out;
}

void Store::visit_frames(
    std::int64_t run_id, std::int64_t from_step, std::int64_t to_step,
    const std::function<bool(std::int64_t step, std::string_view json)>& visit) {
  std::lock_guard lock(mutex_);
  // A run has frames a row (recorded at its end) or chunks (recorded as it went).
  auto rows = db_.prepare(
      "SELECT step, frame_json FROM run_frames WHERE run_id = ?1 AND step >= ?2 AND step <= ?3 "
      "ORDER BY step");
  rows.bind(1, run_id).bind(2, from_step).bind(3, to_step);
  while (rows.step()) {
    if (!visit(rows.column_int(0), rows.column_text(1))) return;
  }
  // From the chunk holding from_step (the last to start at or before it, found backwards on
  // the key) on: a range of a long run reads the chunks it needs, not those before.
  auto chunks = db_.prepare(
      "SELECT first_step, count, lines, codec FROM run_chunks WHERE run_id = ?1 AND first_step >= "
      "COALESCE((SELECT MAX(first_step) FROM run_chunks WHERE run_id = ?1 AND first_step <= ?2), "
      "0) AND first_step <= ?3 ORDER BY first_step");
  chunks.bind(1, run_id).bind(2, from_step).bind(3, to_step);
  std::string text;            // a compressed chunk's lines, reused from chunk to chunk
  std::vector<Frame> decoded;  // a chunk's frames, from its columns
  std::string json;            // one of them as JSON
  while (chunks.step()) {
    std::int64_t step = chunks.column_int(0);
    std::string_view lines = chunks.column_blob(2);
    const std::int64_t codec = chunks.column_int(3);
    if (codec == kChunkColumns) {
      decode_frame_columns(decompress_chunk(lines, text), step, decoded);
      for (const Frame& frame : decoded) {
        if (step > to_step) break;
        if (step >= from_step) {
          json.clear();
          api::append_frame_json(json, frame);
          if (!visit(step, json)) return;
        }
        ++step;
      }
      continue;
    }
    if (codec == kChunkZstd) {
      lines = decompress_chunk(lines, text);
    } else if (codec != kChunkText) {
      throw std::runtime_error("a stored chunk of frames has codec " + std::to_string(codec) +
                               ", unknown to this build");
    }
    std::size_t at = 0;
    while (at < lines.size() && step <= to_step) {
      std::size_t end = lines.find('\n', at);
      if (end == std::string::npos) end = lines.size();
      if (step >= from_step && !visit(step, lines.substr(at, end - at))) {
        return;
      }
      at = end + 1;
      ++step;
    }
  }
}

// --- recording as it goes ----------------------------------------------------------------

std::int64_t Store::open_run(const RunRecord& run) { return open_runs({run}).front(); }

std::vector<std::int64_t> Store::open_runs(const std::vector<RunRecord>& runs) {
  std::vector<std::int64_t> ids;
  if (runs.empty()) return ids;
  std::lock_guard lock(recording_mutex_);
  // One transaction (one fsync) for all: 2,000 sessions created together made 2,000 commits,
  // seconds of fsyncs before the writer's first batch.
  Transaction transaction(recording_db_);
  auto s = recording_db_.prepare(
      "INSERT INTO runs (session_id, robot_id, config_json, state, metrics_json, started_ms, "
      "plant, updated_ms) VALUES (?1, ?2, ?3, 'running', '{}', ?4, ?5, ?4)");
  for (const RunRecord& run : runs) {
    s.bind(1, std::string_view(run.session_id))
        .bind(2, run.robot_id)
        .bind(3, std::string_view(run.config_json))
        .bind(4, run.started_ms)
        .bind(5, std::string_view(run.plant));
    s.run();
    ids.push_back(recording_db_.last_insert_rowid());
  }
  transaction.commit();
  if (totals_) totals_->runs += static_cast<std::int64_t>(ids.size());
  return ids;
}

namespace {

// What one batch adds to a run's row: the frames and bytes of its chunks, and the update (if
// any) that gives its fields.
struct RunDelta {
  std::int64_t frames = 0;
  std::int64_t bytes = 0;  // [B]
  const RunUpdate* update = nullptr;
};
using RunDeltas = std::map<std::int64_t, RunDelta>;

// The runs a batch has chunks of (its chunks come run by run).
std::int64_t runs_in(const RunBatch& batch) {
  std::int64_t runs = 0;
  for (std::size_t i = 0; i < batch.chunks.size(); ++i) {
    if (i == 0 || batch.chunks[i].run_id != batch.chunks[i - 1].run_id) ++runs;
  }
  return runs;
}

// Inserts the batch's chunks, each encoded and compressed into `columns` and `compressed`
// with `compressor`, and returns what they add to each run.
// @throws std::invalid_argument for a chunk whose count is not its frames'.
RunDeltas insert_chunks(Statement& chunk, const RunBatch& batch, ZSTD_CCtx* compressor,
                        std::string& columns, std::string& compressed) {
  chunk.reset();  // a batch before may have failed mid-way
  RunDeltas deltas;
  for (const RunChunk& c : batch.chunks) {
    if (c.count <= 0) continue;
    std::string_view stored;
    std::int64_t codec = kChunkZstd;
    if (!c.frames.empty()) {
      if (static_cast<std::int64_t>(c.frames.size()) != c.count) {
        throw std::invalid_argument("a chunk's count is not its frames'");
      }
      encode_frame_columns(c.frames, c.first_step, columns);
      stored = compress_chunk(compressor, columns, compressed, kColumnsZstdLevel);
      codec = kChunkColumns;
    } else {
      stored = compress_chunk(compressor, c.lines, compressed);
    }
    chunk.bind(1, c.run_id).bind(2, c.first_step).bind(3, c.count);
    chunk.bind_blob(4, stored).bind(5, codec);
    chunk.run();
    RunDelta& delta = deltas[c.run_id];
    delta.frames += c.count;
    delta.bytes += static_cast<std::int64_t>(stored.size());
  }
  return deltas;
}

// One UPDATE a run and batch: the frames and bytes its chunks add, and each field its update
// gives (COALESCE keeps the others, and a reason once given).
void update_runs(Statement& update, const RunDeltas& deltas, std::int64_t now_ms) {
  update.reset();  // a batch before may have failed mid-way
  for (const auto& [id, delta] : deltas) {
    update.bind(1, id).bind(2, delta.frames).bind(3, delta.bytes);
    const RunUpdate* u = delta.update;
    if (u) {
      update.bind(4, u->metrics_json).bind(5, u->state);
      u->ended_ms ? update.bind(6, *u->ended_ms) : update.bind_null(6);
      update.bind(7, u->incomplete);
    } else {
      update.bind_null(4).bind_null(5).bind_null(6).bind_null(7);
    }
    update.bind(8, now_ms);
    update.run();
  }
}

// Deletes the oldest ended runs (ids only grow; a run still recording stays) until `runs` and
// `bytes` [B], which it keeps up to date, are within the retention. Their chunks go by the
// foreign key's ON DELETE CASCADE.
void delete_oldest_runs(Database& db, const RunRetention& retention, std::int64_t& runs,
                        std::int64_t& bytes) {
  // Deletes `sql` (bound to `bound`), returning the rows' bytes.
  const auto delete_runs = [&db, &runs, &bytes](const char* sql, std::int64_t bound) {
    auto s = db.prepare(sql);
    s.bind(1, bound);
    while (s.step()) {
      --runs;
      bytes -= s.column_int(0);
    }
    s.reset();
  };
  if (retention.max_runs > 0 && runs > retention.max_runs) {
    delete_runs(
        "DELETE FROM runs WHERE id IN (SELECT id FROM runs WHERE state != 'running' "
        "ORDER BY id LIMIT ?1) RETURNING bytes",
        runs - retention.max_runs);
  }
  if (retention.max_bytes > 0 && bytes > retention.max_bytes) {
    std::int64_t last = 0;  // the newest id that goes
    std::int64_t left = bytes;
    auto oldest = db.prepare("SELECT id, bytes FROM runs WHERE state != 'running' ORDER BY id");
    while (left > retention.max_bytes && oldest.step()) {
      last = oldest.column_int(0);
      left -= oldest.column_int(1);
    }
    oldest.reset();
    if (last > 0) {
      delete_runs("DELETE FROM runs WHERE id <= ?1 AND state != 'running' RETURNING bytes", last);
    }
  }
}

}  // namespace

// The count and bytes of every run are kept from batch to batch rather than counted and summed
// over the runs table each time (that scan read the table's pages back from the file, about
// 120 preads a batch at 1,000 runs); they are counted again when another connection has
// committed since (data_version).
std::int64_t Store::recorded_totals(std::int64_t batch_bytes, std::int64_t& runs,
                                    std::int64_t& bytes) {
  if (!data_version_statement_) {
    data_version_statement_.emplace(recording_db_.prepare("PRAGMA data_version"));
  }
  Statement& version = *data_version_statement_;
  version.reset();
  const std::int64_t seen = version.step() ? version.column_int(0) : 0;
  version.reset();
  if (!totals_ || seen != totals_->data_version) {
    auto count = recording_db_.prepare("SELECT COUNT(*), COALESCE(SUM(bytes), 0) FROM runs");
    if (count.step()) {
      runs = count.column_int(0);
      bytes = count.column_int(1);
    }
    count.reset();  // after the batch's UPDATE: its bytes are in the sum
  } else {
    runs = totals_->runs;
    bytes = totals_->bytes + batch_bytes;
  }
  return seen;
}

void Store::commit_batch(const RunBatch& batch, const RunRetention& retention) {
  std::lock_guard lock(recording_mutex_);
  Database& db = recording_db_;
  // The cache holds the index leaf and the runs leaf of each run in the batch, so that a batch
  // reads none back: runs' entries are apart in the index's order, and a cache below the
  // batch's leaves read each of them back and wrote some twice (a spill mid-transaction), a
  // pread and a pwrite a run per batch. It grows with the runs
  // recorded and shrinks again when they end: every run recording counts, as a batch holds a
  // share of them (the recorder's plan), and a cache sized to that share read each run's leaf
  // back when its turn came, 2 preads a chunk.
  const std::int64_t cache_pages =
      kRecordingCachePages + kCachePagesPerRun * std::max(runs_in(batch), batch.recording_runs);
  if (cache_pages > recording_cache_pages_ || cache_pages * 2 < recording_cache_pages_) {
    db.exec("PRAGMA cache_size=" + std::to_string(cache_pages));
    recording_cache_pages_ = cache_pages;
  }
  Transaction transaction(db);
  // Prepared once: parsing them a batch was 2 % of the writer's CPU at 2,000 runs.
  if (!insert_chunk_statement_) {
    // A plain INSERT: a tape's steps only grow, so a chunk never meets its key again. OR
    // REPLACE made every insert a statement that may delete (REPLACE) and abort (the foreign
    // key), which SQLite guards with a statement journal: a temporary file written a page at a
    // time, about 18 pages a batch at 1,000 tapes.
    insert_chunk_statement_.emplace(
        db.prepare("INSERT INTO run_chunks (run_id, first_step, count, lines, codec) "
                   "VALUES (?1, ?2, ?3, ?4, ?5)"));
    update_run_statement_.emplace(
        db.prepare("UPDATE runs SET frames = frames + ?2, bytes = bytes + ?3, "
                   "metrics_json = COALESCE(?4, metrics_json), state = COALESCE(?5, state), "
                   "ended_ms = COALESCE(?6, ended_ms), incomplete = COALESCE(incomplete, ?7), "
                   "updated_ms = ?8 WHERE id = ?1"));
  }
  RunDeltas deltas =
      insert_chunks(*insert_chunk_statement_, batch, compressor_.get(), columns_, compressed_);
  for (const RunUpdate& u : batch.updates) deltas[u.run_id].update = &u;
  update_runs(*update_run_statement_, deltas, batch.now_ms);
  const bool retain = retention.max_runs > 0 || retention.max_bytes > 0;
  std::int64_t seen = 0;  // data_version
  std::int64_t runs = 0;
  std::int64_t bytes = 0;  // [B]
  if (retain) {
    std::int64_t batch_bytes = 0;
    for (const auto& entry : deltas) batch_bytes += entry.second.bytes;
    seen = recorded_totals(batch_bytes, runs, bytes);
    delete_oldest_runs(db, retention, runs, bytes);
  }
  try {
    transaction.commit();
  } catch (...) {
    totals_.reset();  // counted again by the next batch
    throw;
  }
  if (retain) totals_ = RunTotals{seen, runs, bytes};
}

int Store::close_interrupted_runs() {
  std::lock_guard lock(recording_mutex_);
  recording_db_
      .prepare(
          "UPDATE runs SET state = 'stopped', ended_ms = COALESCE(updated_ms, started_ms), "
          "metrics_json = json_set(CASE WHEN json_valid(metrics_json) THEN metrics_json "
          "ELSE '{}' END, '$.stop_reason', 'server_stopped') WHERE state = 'running'")
      .run();
  return recording_db_.changes();
}

std::int64_t Store::recorded_bytes() {
  std::lock_guard lock(mutex_);
  auto s = db_.prepare("SELECT COALESCE(SUM(bytes), 0) FROM runs");
  return s.step() ? s.column_int(0) : 0;
}

std::int64_t Store::recording_pages_written() {
  std::lock_guard lock(recording_mutex_);
  int current = 0;
  int highwater = 0;
  sqlite3_db_status(recording_db_.handle(), SQLITE_DBSTATUS_CACHE_WRITE, &current, &highwater, 0);
  return current;
}

void Store::limit_pages_for_test(std::int64_t pages) {
  std::lock_guard lock(recording_mutex_);
  if (pages <= 0) {
    recording_db_.exec("PRAGMA max_page_count = 1073741823");
    return;
  }
  auto count = recording_db_.prepare("PRAGMA page_count");
  const std::int64_t now = count.step() ? count.column_int(0) : 0;
  count.reset();
  recording_db_.exec("PRAGMA max_page_count = " + std::to_string(now + pages));
}

}  // namespace ddrive::persistence
