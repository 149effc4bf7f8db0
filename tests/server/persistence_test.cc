#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <random>
#include <string>

#include "ddrive/persistence/store.h"

namespace ddrive::persistence {
namespace {

namespace fs = std::filesystem;

class PersistenceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::random_device random;
    dir_ = fs::temp_directory_path() /
           ("ddrive-persistence-" + std::to_string(::getpid()) + "-" + std::to_string(random()));
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

CalibrationResult sample_calibration(double scale) {
  CalibrationResult r;
  DirectionCalibration* all[] = {&r.left.forward, &r.left.reverse, &r.right.forward,
                                 &r.right.reverse};
  for (int i = 0; i < 4; ++i) {
    all[i]->slope = 12.0 + scale + 0.1 * i;
    all[i]->deadband = 90.0 + i + scale;
    all[i]->omega_255 = (255.0 - all[i]->deadband) / all[i]->slope;
    all[i]->intercept = all[i]->deadband + 0.3;
    all[i]->residual = 0.01 * (i + 1) / 3.0;  // not representable in few digits
    all[i]->samples = 8;
  }
  return r;
}

void expect_same(const CalibrationResult& a, const CalibrationResult& b) {
  const DirectionCalibration* x[] = {&a.left.forward, &a.left.reverse, &a.right.forward,
                                     &a.right.reverse};
  const DirectionCalibration* y[] = {&b.left.forward, &b.left.reverse, &b.right.forward,
                                     &b.right.reverse};
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(x[i]->slope, y[i]->slope);  // bit for bit: JSON keeps 17 significant digits
    EXPECT_EQ(x[i]->deadband, y[i]->deadband);
    EXPECT_EQ(x[i]->omega_255, y[i]->omega_255);
    EXPECT_EQ(x[i]->intercept, y[i]->intercept);
    EXPECT_EQ(x[i]->residual, y[i]->residual);
    EXPECT_EQ(x[i]->samples, y[i]->samples);
  }
}

std::string pragma(const fs::path& file, const char* sql) {
  sqlite3* db = nullptr;
  sqlite3_open(file.c_str(), &db);
  sqlite3_stmt* stmt = nullptr;
  sqlite3_prepare_v2(db, sql, -1, &stmt, nullptr);
  std::string out;
  if (sqlite3_step(stmt) == SQLITE_ROW) {
    out = reinterpret_cast<const char*>(sqlite3_column_text(stmt, 0));
  }
  sqlite3_finalize(stmt);
  sqlite3_close(db);
  return out;
}

TEST_F(PersistenceTest, CreatesAVersionedWalDatabase) {
  Store store(dir_);
  EXPECT_EQ(store.schema_version(), Store::latest_schema_version());
  EXPECT_EQ(store.integrity_check(), "ok");
  EXPECT_EQ(pragma(Store::database_path(dir_), "PRAGMA journal_mode"), "wal");
}

TEST_F(PersistenceTest, RobotsUpsertAndDeleteWithTheirCalibrations) {
  Store store(dir_);
  store.upsert_robot({"bot-1", "tcp", 1440, 0.0325, 0.063, 1000, 1000});
  store.upsert_robot({"bot-0", "serial", 360, std::nullopt, std::nullopt, 5, 6});
  store.upsert_robot({"bot-1", "tcp", 1440, 0.0325, 0.063, 9999, 2000});  // seen again
  auto robots = store.robots();
  ASSERT_EQ(robots.size(), 2u);
  EXPECT_EQ(robots[0].id, "bot-0");
  EXPECT_FALSE(robots[0].wheel_radius.has_value());
  EXPECT_EQ(robots[1].first_seen_ms, 1000);  // kept from the first sighting
  EXPECT_EQ(robots[1].last_seen_ms, 2000);
  store.add_calibration("bot-1", sample_calibration(0), 1);
  EXPECT_TRUE(store.delete_robot("bot-1"));
  EXPECT_FALSE(store.delete_robot("bot-1"));
  EXPECT_EQ(store.robots().size(), 1u);
  EXPECT_FALSE(store.latest_calibration("bot-1").has_value());
}

TEST_F(PersistenceTest, RobotKeysAreReplacedDeletedAndGoWithTheirRobot) {
  Store store(dir_);
  // A key before the robot ever connected: no robots row needed.
  store.set_robot_key({"new-1", std::string(64, 'a'), 10});
  store.set_robot_key({"bot-1", std::string(64, 'b'), 20});
  store.set_robot_key({"new-1", std::string(64, 'c'), 30});  // replaced
  auto keys = store.robot_keys();
  ASSERT_EQ(keys.size(), 2u);
  EXPECT_EQ(keys[0].robot_id, "bot-1");
  EXPECT_EQ(keys[1].key_hex, std::string(64, 'c'));
  EXPECT_EQ(keys[1].created_ms, 30);
  EXPECT_TRUE(store.delete_robot_key("new-1"));
  EXPECT_FALSE(store.delete_robot_key("new-1"));
  // Forgetting a robot forgets its key, with or without a robots row.
  store.upsert_robot({"bot-1", "tcp", 1440, std::nullopt, std::nullopt, 1, 1});
  EXPECT_TRUE(store.delete_robot("bot-1"));
  EXPECT_TRUE(store.robot_keys().empty());
  store.set_robot_key({"only-key", std::string(64, 'd'), 40});
  EXPECT_TRUE(store.delete_robot("only-key"));
  EXPECT_TRUE(store.robot_keys().empty());
}

// The database holds the keys: its files are the owner's only, whatever the umask, and one
// made readable by an older build is tightened when opened.
TEST_F(PersistenceTest, TheDatabaseFilesAreOwnerOnly) {
  const mode_t previous = ::umask(022);
  auto mode = [](const fs::path& file) {
    struct stat st {};
    return ::stat(file.c_str(), &st) == 0 ? (st.st_mode & 0777) : 01000;
  };
  const fs::path db = Store::database_path(dir_);
  {
    Store store(dir_);
    store.set_robot_key({"bot-1", std::string(64, 'a'), 1});  // the WAL exists from here
    EXPECT_EQ(mode(db), 0600u);
    EXPECT_EQ(mode(db.string() + "-wal"), 0600u);
    EXPECT_EQ(mode(db.string() + "-shm"), 0600u);
  }
  fs::remove_all(dir_);
  Store::migrate_for_test(dir_, 2);  // as a build before keys made it
  ::chmod(db.c_str(), 0644);
  EXPECT_EQ(mode(db), 0644u);
  {
    Store store(dir_);
    EXPECT_EQ(mode(db), 0600u);
    EXPECT_EQ(store.schema_version(), Store::latest_schema_version());
    EXPECT_TRUE(store.robot_keys().empty());
  }
  ::umask(previous);
}

TEST_F(PersistenceTest, CalibrationsKeepTheirHistory) {
  {
    Store store(dir_);
    EXPECT_FALSE(store.latest_calibration("bot").has_value());
    for (int i = 0; i < 3; ++i) {
      store.add_calibration("bot", sample_calibration(i), 100 + i,
                            "{\"run\":" + std::to_string(i) + "}");
    }
    store.add_calibration("other", sample_calibration(7), 5);
  }
  Store store(dir_);  // what a restart sees
  const auto latest = store.latest_calibration("bot");
  ASSERT_TRUE(latest.has_value());
  EXPECT_EQ(latest->created_ms, 102);
  EXPECT_EQ(latest->meta_json, "{\"run\":2}");
  expect_same(latest->result, sample_calibration(2));
  const auto history = store.calibrations("bot");
  ASSERT_EQ(history.size(), 3u);
  EXPECT_EQ(history[2].created_ms, 100);
  expect_same(history[2].result, sample_calibration(0));
}

TEST_F(PersistenceTest, SavedConfigs) {
  Store store(dir_);
  store.save_config("figure-8", "{\"mode\":\"trajectory\"}", 1);
  store.save_config("figure-8", "{\"mode\":\"path\"}", 2);
  store.save_config("a", "{}", 3);
  const auto c = store.config("figure-8");
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->config_json, "{\"mode\":\"path\"}");
  EXPECT_EQ(c->updated_ms, 2);
  EXPECT_EQ(store.configs().size(), 2u);
  EXPECT_TRUE(store.delete_config("a"));
  EXPECT_FALSE(store.config("a").has_value());
}

TEST_F(PersistenceTest, RunRecordsWithFrames) {
  std::int64_t id = 0;
  {
    Store store(dir_);
    id = store.begin_run("s-1", std::string("bot-1"), "{\"dt\":0.05}", 10);
    std::vector<RunFrame> frames;
    for (int step = 0; step < 100; ++step) {
      frames.push_back({step, "{\"step\":" + std::to_string(step) + "}"});
    }
    store.append_frames(id, frames);
    store.finish_run(id, "finished", "{\"steps\":100}", 20);
    RunRecord whole;
    whole.session_id = "s-2";
    whole.config_json = "{}";
    whole.state = "stopped";
    whole.metrics_json = "{\"steps\":2}";
    whole.started_ms = 30;
    store.record_run(whole, {{0, "{}"}, {1, "{}"}});
  }
  Store store(dir_);
  const auto runs = store.runs();
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(runs[0].session_id, "s-2");
  EXPECT_FALSE(runs[0].robot_id.has_value());
  EXPECT_FALSE(runs[0].ended_ms.has_value());
  EXPECT_EQ(runs[0].frame_count, 2);
  EXPECT_EQ(runs[0].state, "stopped");
  const auto run = store.run(id);
  ASSERT_TRUE(run.has_value());
  EXPECT_EQ(run->state, "finished");
  EXPECT_EQ(run->frame_count, 100);
  EXPECT_EQ(run->ended_ms, 20);
  const auto some = store.run_frames(id, 10, 19);
  ASSERT_EQ(some.size(), 10u);
  EXPECT_EQ(some.front().frame_json, "{\"step\":10}");
}

TEST_F(PersistenceTest, KeepsOnlyTheNewestRunsWithTheirFrames) {
  Store store(dir_);
  std::vector<std::int64_t> ids;
  for (int i = 0; i < 5; ++i) {
    RunRecord run;
    run.session_id = "s-" + std::to_string(i);
    run.config_json = "{}";
    run.state = "finished";
    run.started_ms = i;
    ids.push_back(store.record_run(run, {{0, "{}"}, {1, "{}"}, {2, "{}"}}, 3));
  }
  // Five runs recorded with keep = 3: s-2, s-3 and s-4 stay, newest first.
  const auto runs = store.runs();
  ASSERT_EQ(runs.size(), 3u);
  EXPECT_EQ(runs[0].session_id, "s-4");
  EXPECT_EQ(runs[2].session_id, "s-2");
  EXPECT_EQ(runs[2].frame_count, 3);
  // The two oldest are gone with their frames.
  EXPECT_FALSE(store.run(ids[0]).has_value());
  EXPECT_FALSE(store.run(ids[1]).has_value());
  EXPECT_TRUE(store.run_frames(ids[0]).empty());
  EXPECT_TRUE(store.run_frames(ids[1]).empty());
}

// --- runs recorded as they go --------------------------------------------------------------

// `count` frames from `first`, one a line, as the recorder writes a chunk.
RunChunk chunk(std::int64_t run, std::int64_t first, std::int64_t count) {
  RunChunk c{run, first, count, {}};
  for (std::int64_t step = first; step < first + count; ++step) {
    c.lines += "{\"step\":" + std::to_string(step) + "}\n";
  }
  return c;
}

RunRecord recorded(const std::string& session) {
  RunRecord r;
  r.session_id = session;
  r.config_json = "{\"mode\":\"trajectory\"}";
  r.plant = "ideal";
  r.started_ms = 1000;
  return r;
}

TEST_F(PersistenceTest, ChunkedRunsReadBackFrameByFrameAcrossChunks) {
  Store store(dir_);
  const std::int64_t id = store.open_run(recorded("s-1"));
  EXPECT_EQ(store.run(id)->state, "running");
  RunBatch batch;
  batch.now_ms = 2000;
  batch.chunks = {chunk(id, 0, 5), chunk(id, 5, 3), chunk(id, 10, 2)};  // 8, 9 lost
  batch.updates = {{id, std::string("{\"steps\":12}"), std::nullopt, std::nullopt,
                    std::string("a write failed")}};
  store.commit_batch(batch);
  const auto run = store.run(id);
  ASSERT_TRUE(run);
  EXPECT_EQ(run->frame_count, 10);  // 5 + 3 + 2
  EXPECT_EQ(run->incomplete, "a write failed");
  EXPECT_EQ(run->metrics_json, "{\"steps\":12}");
  // Steps 4..10: across three chunks and the gap.
  const auto some = store.run_frames(id, 4, 10);
  std::vector<std::int64_t> steps;
  for (const auto& f : some) {
    steps.push_back(f.step);
    EXPECT_EQ(f.frame_json, "{\"step\":" + std::to_string(f.step) + "}");
  }
  EXPECT_EQ(steps, (std::vector<std::int64_t>{4, 5, 6, 7, 10}));
  EXPECT_EQ(store.run_frames(id).size(), 10u);
  // A reason once given is kept; a later batch ends the run.
  RunBatch end;
  end.now_ms = 3000;
  end.updates = {{id, std::string("{\"steps\":12,\"stop_reason\":\"duration\"}"),
                  std::string("finished"), 2990, std::string("another reason")}};
  store.commit_batch(end);
  EXPECT_EQ(store.run(id)->incomplete, "a write failed");
  EXPECT_EQ(store.run(id)->state, "finished");
  EXPECT_EQ(store.run(id)->ended_ms, 2990);
  EXPECT_EQ(store.integrity_check(), "ok");
}

TEST_F(PersistenceTest, RunsCutByACrashCloseAsServerStoppedWithTheirLastMetrics) {
  std::int64_t id = 0;
  {
    Store store(dir_);
    id = store.open_run(recorded("s-1"));
    RunBatch batch;
    batch.now_ms = 5000;
    batch.chunks = {chunk(id, 0, 40)};
    batch.updates = {{id, std::string("{\"steps\":40,\"stop_reason\":\"none\"}"), {}, {}, {}}};
    store.commit_batch(batch);
  }  // the process "dies": the run is still running
  Store store(dir_);
  EXPECT_EQ(store.close_interrupted_runs(), 1);
  EXPECT_EQ(store.close_interrupted_runs(), 0);
  const auto run = store.run(id);
  ASSERT_TRUE(run);
  EXPECT_EQ(run->state, "stopped");
  EXPECT_EQ(run->ended_ms, 5000);  // its last batch's time
  EXPECT_EQ(run->frame_count, 40);
  EXPECT_NE(run->metrics_json.find("\"stop_reason\":\"server_stopped\""), std::string::npos);
  EXPECT_NE(run->metrics_json.find("\"steps\":40"), std::string::npos);
}

TEST_F(PersistenceTest, RetentionDropsTheOldestEndedRunsByCountAndBytes) {
  Store store(dir_);
  std::vector<std::int64_t> ids;
  for (int i = 0; i < 6; ++i) {
    ids.push_back(store.open_run(recorded("s-" + std::to_string(i))));
    RunBatch batch;
    batch.chunks = {chunk(ids.back(), 0, 100)};
    // Run 0 keeps running: it is never deleted while recording.
    if (i > 0) batch.updates = {{ids.back(), std::string("{}"), std::string("finished"), 1, {}}};
    store.commit_batch(batch);
  }
  const std::int64_t per_run = store.run(ids[1])->bytes;
  // The bytes as stored: each run's chunk is the same text, "{"step":N}\n" for N = 0..99
  // (10 * 11 + 90 * 12 = 1190 B), compressed to a part of it.
  EXPECT_GT(per_run, 0);
  EXPECT_LT(per_run, 10 * 11 + 90 * 12);
  for (const std::int64_t id : ids) EXPECT_EQ(store.run(id)->bytes, per_run);
  // At most 4 runs: the oldest ended ones (1 and 2) go, the running one stays.
  store.commit_batch({}, {4, 0});
  std::vector<std::string> kept;
  for (const auto& r : store.runs()) kept.push_back(r.session_id);
  EXPECT_EQ(kept, (std::vector<std::string>{"s-5", "s-4", "s-3", "s-0"}));
  EXPECT_TRUE(store.run_frames(ids[1]).empty());
  // At most 2.5 runs' bytes: 3 and 4 go (s-0, running, and s-5 stay: 2 runs' bytes).
  store.commit_batch({}, {0, per_run * 5 / 2});
  kept.clear();
  for (const auto& r : store.runs()) kept.push_back(r.session_id);
  EXPECT_EQ(kept, (std::vector<std::string>{"s-5", "s-0"}));
  EXPECT_EQ(store.recorded_bytes(), 2 * per_run);
  EXPECT_EQ(store.integrity_check(), "ok");
}

TEST_F(PersistenceTest, AFullDatabaseFailsTheWholeBatchAndKeepsTheRecordConsistent) {
  Store store(dir_);
  const std::int64_t id = store.open_run(recorded("s-1"));
  RunBatch first;
  first.chunks = {chunk(id, 0, 10)};
  store.commit_batch(first);
  store.limit_pages_for_test(1);  // SQLite's own "database or disk is full"
  RunBatch big;
  big.chunks = {chunk(id, 10, 20000)};  // far more than a page
  try {
    store.commit_batch(big);
    ADD_FAILURE() << "the batch fit";
  } catch (const SqliteError& e) {
    EXPECT_EQ(e.code() & 0xff, SQLITE_FULL) << e.what();
  }
  // Nothing of the failed batch: the count and the frames agree.
  EXPECT_EQ(store.run(id)->frame_count, 10);
  EXPECT_EQ(store.run_frames(id).size(), 10u);
  store.limit_pages_for_test(0);
  store.commit_batch(big);
  EXPECT_EQ(store.run(id)->frame_count, 20010);
  EXPECT_EQ(store.integrity_check(), "ok");
}

TEST_F(PersistenceTest, RunsAreFilteredByModePlantAndRobotNewestFirst) {
  Store store(dir_);
  struct Row {
    const char* mode;
    const char* plant;
    std::optional<std::string> robot;
  };
  const Row rows[] = {{"trajectory", "ideal", std::nullopt},
                      {"path", "constrained", std::nullopt},
                      {"path", "robot", std::string("bot-1")},
                      {"trajectory", "robot", std::string("bot-2")},
                      {"trajectory", "ideal", std::nullopt}};
  for (int i = 0; i < 5; ++i) {
    RunRecord run;
    run.session_id = "s-" + std::to_string(i);
    run.robot_id = rows[i].robot;
    run.config_json = std::string("{\"mode\":\"") + rows[i].mode + "\"}";
    run.state = "finished";
    run.plant = rows[i].plant;
    store.record_run(run, {});
  }
  const auto ids = [&](const RunFilter& filter) {
    std::vector<std::string> out;
    for (const auto& run : store.runs(filter)) out.push_back(run.session_id);
    return out;
  };
  using Ids = std::vector<std::string>;
  using Text = std::optional<std::string>;
  const auto by = [](Text mode, Text plant, Text robot, int limit = 100) {
    RunFilter filter;
    filter.mode = std::move(mode);
    filter.plant = std::move(plant);
    filter.robot = std::move(robot);
    filter.limit = limit;
    return filter;
  };
  const Text any;
  EXPECT_EQ(ids(by(any, any, any)), (Ids{"s-4", "s-3", "s-2", "s-1", "s-0"}));
  EXPECT_EQ(ids(by("trajectory", any, any)), (Ids{"s-4", "s-3", "s-0"}));
  EXPECT_EQ(ids(by("path", "robot", any)), (Ids{"s-2"}));
  EXPECT_EQ(ids(by(any, "robot", any)), (Ids{"s-3", "s-2"}));
  EXPECT_EQ(ids(by(any, any, "bot-2")), (Ids{"s-3"}));
  EXPECT_EQ(ids(by("path", any, "bot-2")), Ids{});
  EXPECT_EQ(ids(by(any, any, any, 2)), (Ids{"s-4", "s-3"}));
  EXPECT_EQ(store.runs(by(any, "constrained", any)).at(0).plant, "constrained");
}

TEST_F(PersistenceTest, MigratingToVersion3NamesTheOlderRunsPlants) {
  Store::migrate_for_test(dir_, 2);
  {
    Database db(Store::database_path(dir_));
    db.exec(
        "INSERT INTO runs (session_id, robot_id, config_json, state, started_ms) VALUES "
        "('on-robot', 'bot-1', '{\"constraints\":{\"enabled\":true}}', 'finished', 1), "
        "('constrained', NULL, '{\"constraints\":{\"enabled\":true}}', 'finished', 2), "
        "('ideal', NULL, '{\"constraints\":{\"enabled\":false}}', 'finished', 3), "
        "('realistic', NULL, '{\"plant\":{\"motor_lag\":0.06}}', 'finished', 4), "
        "('not-json', NULL, 'oops', 'finished', 5)");
  }
  Store store(dir_);
  std::map<std::string, std::string> plants;
  for (const auto& run : store.runs()) plants[run.session_id] = run.plant;
  EXPECT_EQ(plants, (std::map<std::string, std::string>{{"constrained", "constrained"},
                                                        {"ideal", "ideal"},
                                                        {"not-json", ""},
                                                        {"on-robot", "robot"},
                                                        {"realistic", "realistic"}}));
}

TEST_F(PersistenceTest, MigratesAnOlderSchemaKeepingItsData) {
  Store::migrate_for_test(dir_, 1);
  {
    Database db(Store::database_path(dir_));
    db.exec(
        "INSERT INTO calibrations (robot_id, created_ms, result_json) VALUES ('old', 7, "
        "'{\"left\":{\"forward\":{\"slope\":13,\"deadband\":100},\"reverse\":{\"slope\":13,"
        "\"deadband\":100}},\"right\":{\"forward\":{\"slope\":14,\"deadband\":90},\"reverse\":"
        "{\"slope\":13,\"deadband\":100}}}')");
  }
  EXPECT_EQ(pragma(Store::database_path(dir_), "PRAGMA user_version"), "1");
  Store store(dir_);
  EXPECT_EQ(store.schema_version(), Store::latest_schema_version());
  const auto old = store.latest_calibration("old");
  ASSERT_TRUE(old.has_value());
  EXPECT_EQ(old->meta_json, "{}");
  EXPECT_EQ(old->result.right.forward.slope, 14.0);
  EXPECT_NEAR(old->result.right.forward.omega_255, (255.0 - 90.0) / 14.0, 1e-12);
}

TEST_F(PersistenceTest, RefusesADatabaseFromANewerBuild) {
  { Store store(dir_); }
  {
    Database db(Store::database_path(dir_));
    db.exec("PRAGMA user_version = 999");
  }
  EXPECT_THROW(Store store(dir_), std::runtime_error);
}

// A writer process acknowledges each calibration on a pipe right after add_calibration()
// returns, while a second thread of work (frames) keeps the WAL busy; it is killed with -9
// at a random moment. Everything acknowledged must be there, and the database intact.
TEST_F(PersistenceTest, AcknowledgedCalibrationsSurviveKill9) {
  { Store store(dir_); }
  int pipe_fds[2];
  ASSERT_EQ(::pipe(pipe_fds), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(pipe_fds[0]);
    Store store(dir_);
    const auto run = store.begin_run("s", std::nullopt, "{}", 0);
    for (int i = 0;; ++i) {
      std::vector<RunFrame> frames;
      for (int k = 0; k < 50; ++k) frames.push_back({i * 50 + k, std::string(200, 'f')});
      store.append_frames(run, frames);
      store.add_calibration("bot", sample_calibration(i % 10), i);
      const auto written = ::write(pipe_fds[1], &i, sizeof i);
      if (written != sizeof i) ::_exit(3);
    }
  }
  ::close(pipe_fds[1]);
  int last_ack = -1;
  for (int acks = 0; acks < 25; ++acks) {
    int i = 0;
    ASSERT_EQ(::read(pipe_fds[0], &i, sizeof i), static_cast<ssize_t>(sizeof i));
    last_ack = i;
  }
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  ::close(pipe_fds[0]);

  Store store(dir_);
  EXPECT_EQ(store.integrity_check(), "ok");
  const auto history = store.calibrations("bot", 100000);
  ASSERT_GE(static_cast<int>(history.size()), last_ack + 1);
  for (const auto& c : history) {
    if (c.created_ms <= last_ack)
      expect_same(c.result, sample_calibration(static_cast<int>(c.created_ms % 10)));
  }
}

}  // namespace
}  // namespace ddrive::persistence

namespace ddrive::persistence {
namespace {

TEST(PersistenceIdentifications, KeepTheirHistoryNewestFirstAndGoWithTheirRobot) {
  const fs::path dir =
      fs::temp_directory_path() / ("ddrive-identifications-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  {
    Store store(dir);
    EXPECT_FALSE(store.latest_identification("bot-1").has_value());
    store.upsert_robot({"bot-1", "tcp", 1440, std::nullopt, std::nullopt, 1, 1});
    const std::int64_t first = store.add_identification("bot-1", R"({"latency":0.1})", 10);
    const std::int64_t second =
        store.add_identification("bot-1", R"({"latency":0.12})", 20, R"({"commands":410})");
    store.add_identification("bot-2", R"({"latency":0.3})", 30);
    EXPECT_GT(second, first);
    const auto latest = store.latest_identification("bot-1");
    ASSERT_TRUE(latest.has_value());
    EXPECT_EQ(latest->id, second);
    EXPECT_EQ(latest->created_ms, 20);
    EXPECT_EQ(latest->document_json, R"({"latency":0.12})");
    EXPECT_EQ(latest->meta_json, R"({"commands":410})");
    const auto history = store.identifications("bot-1");
    ASSERT_EQ(history.size(), 2u);
    EXPECT_EQ(history[1].id, first);
    EXPECT_EQ(history[1].meta_json, "{}");
  }
  {
    Store store(dir);  // reopened: committed before add_identification returned
    EXPECT_EQ(store.identifications("bot-1").size(), 2u);
    EXPECT_TRUE(store.delete_robot("bot-1"));
    EXPECT_TRUE(store.identifications("bot-1").empty());
    EXPECT_EQ(store.identifications("bot-2").size(), 1u);
  }
  fs::remove_all(dir);
}

// A chunk written by a build before compression (schema 6: the lines as text) reads back after
// the migration beside the chunks written compressed since, in one run.
TEST_F(PersistenceTest, TextChunksOfAnOlderBuildReadBesideCompressedOnes) {
  Store::migrate_for_test(dir_, 6);
  {
    Database db(Store::database_path(dir_));
    db.exec(
        "INSERT INTO runs (id, session_id, config_json, state, started_ms, frames, bytes) "
        "VALUES (7, 'old', '{}', 'running', 1, 2, 22)");
    db.exec(
        "INSERT INTO run_chunks (run_id, first_step, count, lines) VALUES "
        "(7, 0, 2, '{\"step\":0}\n{\"step\":1}\n')");
  }
  Store store(dir_);
  RunBatch batch;
  batch.now_ms = 2;
  batch.chunks = {chunk(7, 2, 400)};
  store.commit_batch(batch);
  const auto frames = store.run_frames(7);
  ASSERT_EQ(frames.size(), 402u);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(frames[i].frame_json, "{\"step\":" + std::to_string(i) + "}");
  }
  // The new frames' text, `{"step":N}` and a newline each: 8 * 11 (N = 2..9) + 90 * 12
  // (10..99) + 302 * 13 (100..401) = 5094 bytes of repeated keys, stored in a small part of it.
  const std::int64_t text_bytes = static_cast<std::int64_t>(chunk(7, 2, 400).lines.size());
  EXPECT_EQ(text_bytes, 5094);
  const std::int64_t stored = store.run(7)->bytes - 22;
  EXPECT_GT(stored, 0);
  EXPECT_LT(stored * 3, text_bytes);
  EXPECT_EQ(pragma(Store::database_path(dir_), "SELECT codec FROM run_chunks WHERE first_step = 2"),
            "1");
  EXPECT_EQ(pragma(Store::database_path(dir_), "SELECT codec FROM run_chunks WHERE first_step = 0"),
            "0");
}

}  // namespace
}  // namespace ddrive::persistence
