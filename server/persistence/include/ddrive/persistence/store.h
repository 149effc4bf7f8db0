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
#pragma once

#include <cstdint>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "ddrive/core/calibration.h"
#include "ddrive/persistence/sqlite.h"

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
  std::string plant;  // "ideal", "constrained", "realistic", "robot": as the session named it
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
  std::vector<RunFrame> run_frames(std::int64_t run_id, std::int64_t from_step = 0,
                                   std::int64_t to_step = INT64_MAX);

  // Applies the migrations up to `version` only; for tests of the migration path.
  static void migrate_for_test(const std::filesystem::path& data_dir, int version);

 private:
  static void migrate(Database& db, int target);
  RunRecord read_run(Statement& s);

  std::mutex mutex_;
  Database db_;
};

}  // namespace ddrive::persistence
