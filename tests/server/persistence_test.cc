#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <bit>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <span>
#include <string>

#include "ddrive/api/config_json.h"
#include "ddrive/api/frame_codec.h"
#include "ddrive/core/simulation.h"
#include "ddrive/persistence/frame_columns.h"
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
  RunChunk c{run, first, count, {}, {}};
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
  // Far more than the one page left, stored (checked below): a chunk that fits the table's
  // last leaf beside the first would need no page.
  big.chunks = {chunk(id, 10, 200000)};
  try {
    store.commit_batch(big);
    ADD_FAILURE() << "the batch fit";
  } catch (const SqliteError& e) {
    EXPECT_EQ(e.code() & 0xff, SQLITE_FULL) << e.what();
  }
  // Nothing of the failed batch: the count and the frames agree.
  EXPECT_EQ(store.run(id)->frame_count, 10);
  EXPECT_EQ(store.run_frames(id).size(), 10u);
  const std::int64_t first_bytes = store.run(id)->bytes;
  store.limit_pages_for_test(0);
  store.commit_batch(big);
  EXPECT_EQ(store.run(id)->frame_count, 200010);
  EXPECT_GT(store.run(id)->bytes - first_bytes, 4 * 8192);
  EXPECT_EQ(store.integrity_check(), "ok");
}

// The recording connection keeps the runs' count and bytes from batch to batch for the
// retention; runs the other connection adds or deletes, runs opened between batches and a
// batch that failed must all be in them, or the retention keeps too many or deletes too few.
TEST_F(PersistenceTest, RetentionCountsWhatEitherConnectionChangedBetweenBatches) {
  Store store(dir_);
  const auto ended = [&store](const std::string& session) {
    const std::int64_t id = store.open_run(recorded(session));
    RunBatch batch;
    batch.chunks = {chunk(id, 0, 100)};
    batch.updates = {{id, std::string("{}"), std::string("finished"), 1, {}}};
    store.commit_batch(batch, {3, 0});
    return id;
  };
  const auto kept = [&store] {
    std::vector<std::string> sessions;
    for (const auto& r : store.runs()) sessions.push_back(r.session_id);
    return sessions;
  };
  for (int i = 0; i < 3; ++i) ended("s-" + std::to_string(i));
  EXPECT_EQ(kept(), (std::vector<std::string>{"s-2", "s-1", "s-0"}));
  // A run recorded whole at its end, on the other connection: 4 runs, so the next batch's
  // retention (at most 3) deletes the oldest.
  RunRecord whole = recorded("whole");
  whole.state = "finished";
  whole.metrics_json = "{}";
  store.record_run(whole, {{0, "{\"step\":0}"}});
  store.commit_batch({}, {3, 0});
  EXPECT_EQ(kept(), (std::vector<std::string>{"whole", "s-2", "s-1"}));
  // A run opened on the recording connection between batches counts too: s-1 goes.
  ended("s-3");
  EXPECT_EQ(kept(), (std::vector<std::string>{"s-3", "whole", "s-2"}));
  // A batch that fails (the file full) changes nothing, the count and bytes included.
  const std::int64_t open = store.open_run(recorded("s-4"));
  store.limit_pages_for_test(1);
  RunBatch big;
  big.chunks = {chunk(open, 0, 200000)};  // far more than a page, stored
  EXPECT_THROW(store.commit_batch(big, {3, 0}), SqliteError);
  store.limit_pages_for_test(0);
  // 4 runs with s-4 (running, kept): one ended run goes, the oldest.
  store.commit_batch({}, {3, 0});
  EXPECT_EQ(kept(), (std::vector<std::string>{"s-4", "s-3", "whole"}));
  // The bytes: a limit one byte below what is stored deletes exactly the oldest ended run
  // ("whole", the other connection's, of its one frame's text).
  const std::int64_t before = store.recorded_bytes();
  const std::int64_t whole_bytes = store.runs().back().bytes;
  ASSERT_GT(whole_bytes, 0);
  store.commit_batch({}, {0, before - 1});
  EXPECT_EQ(kept(), (std::vector<std::string>{"s-4", "s-3"}));
  EXPECT_EQ(store.recorded_bytes(), before - whole_bytes);
  EXPECT_EQ(store.integrity_check(), "ok");
}

// Runs begun together get their rows in one transaction: all of them, in order, or none.
TEST_F(PersistenceTest, RunsOpenedTogetherAreAllListedOrNoneWhenTheWriteFails) {
  Store store(dir_);
  const std::vector<std::int64_t> ids =
      store.open_runs({recorded("a"), recorded("b"), recorded("c")});
  ASSERT_EQ(ids.size(), 3u);
  EXPECT_LT(ids[0], ids[1]);
  EXPECT_LT(ids[1], ids[2]);
  for (std::size_t i = 0; i < 3; ++i) {
    const auto run = store.run(ids[i]);
    ASSERT_TRUE(run);
    EXPECT_EQ(run->session_id, std::string(1, static_cast<char>('a' + i)));
    EXPECT_EQ(run->state, "running");
  }
  // Configs far larger than the page left: the second run's row does not fit, and the first
  // is not kept without it.
  std::vector<RunRecord> big(2, recorded("big"));
  for (RunRecord& r : big) r.config_json = "{\"pad\":\"" + std::string(40000, 'x') + "\"}";
  // 48 KiB more: room for one of the 40 KB configs, not both.
  const long page = std::stol(pragma(Store::database_path(dir_), "PRAGMA page_size"));
  store.limit_pages_for_test(48 * 1024 / page);
  EXPECT_THROW(store.open_runs(big), SqliteError);
  store.limit_pages_for_test(0);
  EXPECT_EQ(store.runs().size(), 3u);
  EXPECT_TRUE(store.open_runs({}).empty());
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

// --- chunks as columns (codec 2) -----------------------------------------------------------

// Real runs' frames of every shape a frame takes: the ideal plant's, the constrained plant's
// (saturated steps), the realistic plant's (a true pose), a path's (waypoint indexes), MPC's
// (iterations, fallback, a path ahead); the twin's part is set by hand on every third frame of
// the last run, as a session with a twin sets it, and some MPC frames carry no path.
std::vector<Frame> varied_frames() {
  const char* configs[] = {
      R"({"duration": 20, "trajectory": {"x": {"curve": "sin", "amplitude": 1, "frequency": 1},
          "y": {"curve": "sin", "amplitude": 0.5, "frequency": 2}}})",
      R"({"duration": 20, "constraints": {"enabled": true}})",
      R"({"duration": 20, "plant": {"motor_lag": 0.06, "latency": 0.05, "encoder_ticks": 1440,
          "pose_source": "external", "pose_noise": [0.002, 0.01]}})",
      R"({"mode": "path", "duration": 20, "path": {"waypoints": [[0, 0], [1, 0.5], [2, -0.5]],
          "speed": 0.3}, "plant": {"motor_lag": 0.06, "encoder_ticks": 1440}})",
      R"({"duration": 10, "control": {"law": "mpc"}})"};
  std::vector<Frame> frames;
  for (const char* text : configs) {
    Simulation simulation(api::decode_config(nlohmann::json::parse(text)));
    while (std::optional<Frame> frame = simulation.step()) frames.push_back(*frame);
  }
  const std::size_t mpc_from = frames.size() - 200;  // the MPC run's 200 frames (10 s at 0.05)
  for (std::size_t i = mpc_from; i < frames.size(); i += 3) {
    frames[i].twin = Frame::Twin{{frames[i].x + 1e-3, frames[i].y - 2e-3, -frames[i].theta}, 3e-3};
  }
  for (std::size_t i = mpc_from + 1; i < frames.size(); i += 7) {
    if (frames[i].mpc) frames[i].mpc->path_points = 0;
  }
  return frames;
}

std::string json_of(const Frame& frame) {
  std::string text;
  api::append_frame_json(text, frame);
  return text;
}

// Every field of `a` has the bits of `b`'s (doubles compared as bits: -0.0 and NaN included).
void expect_same_bits(const Frame& a, const Frame& b) {
  const auto same = [](double x, double y) {
    return std::bit_cast<std::uint64_t>(x) == std::bit_cast<std::uint64_t>(y);
  };
  EXPECT_EQ(a.step, b.step);
  const double da[] = {a.t,
                       a.x,
                       a.y,
                       a.theta,
                       a.x_ref,
                       a.y_ref,
                       a.theta_ref,
                       a.error,
                       a.v,
                       a.omega,
                       a.omega_left,
                       a.omega_right,
                       a.spectral_radius,
                       a.measured_left,
                       a.measured_right,
                       a.tau};
  const double db[] = {b.t,
                       b.x,
                       b.y,
                       b.theta,
                       b.x_ref,
                       b.y_ref,
                       b.theta_ref,
                       b.error,
                       b.v,
                       b.omega,
                       b.omega_left,
                       b.omega_right,
                       b.spectral_radius,
                       b.measured_left,
                       b.measured_right,
                       b.tau};
  for (std::size_t i = 0; i < std::size(da); ++i) EXPECT_TRUE(same(da[i], db[i])) << "double " << i;
  for (int i = 0; i < 6; ++i) EXPECT_TRUE(same(a.k(i / 3, i % 3), b.k(i / 3, i % 3)));
  EXPECT_EQ(a.cmd_left, b.cmd_left);
  EXPECT_EQ(a.cmd_right, b.cmd_right);
  EXPECT_EQ(a.saturated, b.saturated);
  EXPECT_EQ(a.waypoint, b.waypoint);
  ASSERT_EQ(a.true_pose.has_value(), b.true_pose.has_value());
  if (a.true_pose) {
    EXPECT_TRUE(same(a.true_pose->x, b.true_pose->x));
    EXPECT_TRUE(same(a.true_pose->y, b.true_pose->y));
    EXPECT_TRUE(same(a.true_pose->theta, b.true_pose->theta));
  }
  ASSERT_EQ(a.mpc.has_value(), b.mpc.has_value());
  if (a.mpc) {
    EXPECT_EQ(a.mpc->iterations, b.mpc->iterations);
    EXPECT_EQ(a.mpc->fallback, b.mpc->fallback);
    EXPECT_EQ(a.mpc->path_points, b.mpc->path_points);
    for (std::size_t p = 0; p < Frame::Mpc::kMaxPathPoints; ++p) {
      for (std::size_t c = 0; c < 2; ++c) {
        EXPECT_EQ(std::bit_cast<std::uint32_t>(a.mpc->path[p][c]),
                  std::bit_cast<std::uint32_t>(b.mpc->path[p][c]));
      }
    }
  }
  ASSERT_EQ(a.twin.has_value(), b.twin.has_value());
  if (a.twin) {
    EXPECT_TRUE(same(a.twin->pose.x, b.twin->pose.x));
    EXPECT_TRUE(same(a.twin->pose.y, b.twin->pose.y));
    EXPECT_TRUE(same(a.twin->pose.theta, b.twin->pose.theta));
    EXPECT_TRUE(same(a.twin->error, b.twin->error));
  }
}

TEST(FrameColumns, RoundTripIsExactForEveryShapeOfFrame) {
  std::vector<Frame> frames = varied_frames();
  std::size_t saturated = 0, true_pose = 0, waypoints = 0, mpc = 0, twin = 0;
  for (const Frame& f : frames) {
    saturated += f.saturated ? 1 : 0;
    true_pose += f.true_pose ? 1 : 0;
    waypoints += f.waypoint >= 0 ? 1 : 0;
    mpc += f.mpc && f.mpc->path_points > 0 ? 1 : 0;
    twin += f.twin ? 1 : 0;
  }
  // Each shape is there (the runs above make every one of them).
  EXPECT_GT(saturated, 0u);
  EXPECT_GT(true_pose, 0u);
  EXPECT_GT(waypoints, 0u);
  EXPECT_GT(mpc, 0u);
  EXPECT_GT(twin, 0u);
  // Values no run makes but a double may hold: the bits come back, whatever they are.
  frames[5].x = -0.0;
  frames[6].y = std::numeric_limits<double>::denorm_min();
  frames[7].theta = std::numeric_limits<double>::quiet_NaN();
  frames[8].v = -std::numeric_limits<double>::infinity();
  frames[9].cmd_left = -255;
  frames[10].step = 123456789;  // not the step it is recorded as: kept as it is
  std::string columns;
  encode_frame_columns(frames, 40, columns);
  // The header (count, words) and 8 bytes a word a frame.
  EXPECT_EQ(columns.size(), 8 + 8 * kFrameColumnWords * frames.size());
  std::vector<Frame> back;
  decode_frame_columns(columns, 40, back);
  ASSERT_EQ(back.size(), frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    SCOPED_TRACE(i);
    expect_same_bits(back[i], frames[i]);
  }
  // A cut or foreign blob is refused, not read as frames.
  EXPECT_THROW(
      decode_frame_columns(std::string_view(columns).substr(0, columns.size() - 1), 40, back),
      std::runtime_error);
  EXPECT_THROW(decode_frame_columns("{\"step\":0}\n", 0, back), std::runtime_error);
  std::string other_layout = columns;
  other_layout[4] = 44;  // a layout of 44 words a frame
  EXPECT_THROW(decode_frame_columns(other_layout, 40, back), std::runtime_error);
}

// The columns are written eight frames at a time, a word a plane; the layout must stay the
// one the header describes, byte for byte, so chunks of every build read alike. The reference
// here is that description: a chunk of one frame is its words as they are (the delta to zeros),
// byte b of word w at 8 + 8 w + b; in a chunk of n frames, byte b of word w of frame i is at
// 8 + 8 w n + b n + i, the XOR of frame i's and frame i - 1's words.
TEST(FrameColumns, WordAtATimeColumnsAreTheDescribedLayoutByteForByte) {
  const std::vector<Frame> all = varied_frames();
  for (const std::size_t n : {std::size_t{0}, std::size_t{1}, std::size_t{7}, std::size_t{8},
                              std::size_t{9}, std::size_t{16}, std::size_t{23}, all.size()}) {
    SCOPED_TRACE(n);
    ASSERT_LE(n, all.size());
    const std::int64_t first = 40;
    std::vector<std::string> single(n);
    for (std::size_t i = 0; i < n; ++i) {
      encode_frame_columns(std::span<const Frame>(&all[i], 1), first + static_cast<std::int64_t>(i),
                           single[i]);
      ASSERT_EQ(single[i].size(), 8 + 8 * kFrameColumnWords);
    }
    std::string expected(8 + 8 * kFrameColumnWords * n, '\0');
    expected[0] = static_cast<char>(n & 0xff);
    expected[1] = static_cast<char>((n >> 8) & 0xff);
    expected[4] = static_cast<char>(kFrameColumnWords);
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t w = 0; w < kFrameColumnWords; ++w) {
        for (std::size_t b = 0; b < 8; ++b) {
          const char now = single[i][8 + 8 * w + b];
          const char before = i == 0 ? '\0' : single[i - 1][8 + 8 * w + b];
          expected[8 + 8 * w * n + b * n + i] = static_cast<char>(now ^ before);
        }
      }
    }
    std::string columns = "left over from a larger chunk, to be overwritten";
    encode_frame_columns(std::span<const Frame>(all.data(), n), first, columns);
    EXPECT_EQ(columns, expected);
    std::vector<Frame> back;
    decode_frame_columns(columns, first, back);
    ASSERT_EQ(back.size(), n);
    for (std::size_t i = 0; i < n; ++i) expect_same_bits(back[i], all[i]);
  }
}

// A new database gets 8 KiB pages (a run's chunk at 20 Hz stays in its B-tree leaf); one made
// with 4 KiB pages (an older build's) keeps them, and records and reads runs as before.
TEST_F(PersistenceTest, ANewDatabaseHas8KiBPagesAndAnOlderOneKeeps4KiB) {
  { Store store(dir_); }
  EXPECT_EQ(pragma(Store::database_path(dir_), "PRAGMA page_size"), "8192");
  const fs::path older = dir_ / "older";
  fs::create_directories(older);
  {
    Database db(Store::database_path(older));
    db.exec("PRAGMA page_size=4096");
    db.exec("PRAGMA journal_mode=WAL");
    db.exec("CREATE TABLE placeholder (x INTEGER)");
  }
  Store store(older);
  EXPECT_EQ(pragma(Store::database_path(older), "PRAGMA page_size"), "4096");
  const std::vector<Frame> frames = varied_frames();
  std::vector<Frame> steps(frames.begin(), frames.begin() + 20);
  for (std::size_t i = 0; i < steps.size(); ++i) steps[i].step = static_cast<long>(i);
  const std::int64_t id = store.open_run(recorded("s"));
  RunBatch batch;
  RunChunk c{id, 0, 20, {}, {}};
  c.frames = steps;
  batch.chunks = {c};
  batch.updates = {{id, std::string("{\"steps\":20}"), std::string("finished"), 5, {}}};
  store.commit_batch(batch);
  const auto back = store.run_frames(id);
  ASSERT_EQ(back.size(), 20u);
  EXPECT_EQ(back.back().frame_json, json_of(steps.back()));
  EXPECT_EQ(store.run(id)->frame_count, 20);
  EXPECT_EQ(store.integrity_check(), "ok");
}

// Schema 7 kept the chunks keyed by run; 8 moves them to a table in the order they were
// written, found through an index by run. Two runs' chunks, written interleaved by the older
// build, read back whole and in order after the migration, beside a chunk written since.
TEST_F(PersistenceTest, ChunksKeyedByRunInAnOlderBuildReadBackFromTheTableInWrittenOrder) {
  Store::migrate_for_test(dir_, 7);
  {
    Database db(Store::database_path(dir_));
    db.exec(
        "INSERT INTO runs (id, session_id, config_json, state, started_ms, frames, bytes) VALUES "
        "(3, 'a', '{}', 'finished', 1, 4, 44), (4, 'b', '{}', 'running', 1, 4, 44)");
    auto insert = db.prepare(
        "INSERT INTO run_chunks (run_id, first_step, count, lines, codec) VALUES (?1, ?2, 2, ?3, "
        "0)");
    for (const std::int64_t first : {0, 2}) {
      for (const std::int64_t run : {4, 3}) {  // written interleaved, the later run first
        const std::string lines =
            "{\"run\":" + std::to_string(run) + ",\"step\":" + std::to_string(first) +
            "}\n{\"run\":" + std::to_string(run) + ",\"step\":" + std::to_string(first + 1) + "}\n";
        insert.bind(1, run).bind(2, first).bind(3, std::string_view(lines));
        insert.run();
        insert.reset();
      }
    }
  }
  Store store(dir_);
  EXPECT_EQ(store.schema_version(), 8);
  const fs::path file = Store::database_path(dir_);
  EXPECT_EQ(pragma(file, "SELECT COUNT(*) FROM run_chunks"), "4");
  EXPECT_EQ(pragma(file,
                   "SELECT sql IS NOT NULL FROM sqlite_master WHERE name = "
                   "'run_chunks_by_run'"),
            "1");
  // Copied run by run: run 3's chunks have the lower ids.
  EXPECT_EQ(pragma(file,
                   "SELECT group_concat(run_id) FROM (SELECT run_id FROM run_chunks "
                   "ORDER BY id)"),
            "3,3,4,4");
  RunBatch batch;
  batch.now_ms = 2;
  batch.chunks = {chunk(4, 4, 3)};
  store.commit_batch(batch);
  for (const std::int64_t run : {3, 4}) {
    const auto frames = store.run_frames(run);
    ASSERT_EQ(frames.size(), run == 3 ? 4u : 7u) << "run " << run;
    for (std::size_t i = 0; i < 4; ++i) {
      EXPECT_EQ(frames[i].frame_json,
                "{\"run\":" + std::to_string(run) + ",\"step\":" + std::to_string(i) + "}");
    }
  }
  EXPECT_EQ(store.run_frames(4).back().frame_json, "{\"step\":6}");
  // A chunk at a step a run already has is refused, as the old key refused it.
  RunBatch again;
  again.chunks = {chunk(4, 4, 1)};
  EXPECT_THROW(store.commit_batch(again), SqliteError);
  EXPECT_EQ(store.run(4)->frame_count, 7);
  EXPECT_EQ(pragma(file, "PRAGMA foreign_key_check"), "");
  EXPECT_EQ(store.integrity_check(), "ok");
}

// Migration 8 moves schema 7's chunks a run a transaction: a start killed after some runs
// moved goes on from the rest at the next, and no frame is lost or read twice.
TEST_F(PersistenceTest, AMoveOfChunksCutShortGoesOnAtTheNextStart) {
  Store::migrate_for_test(dir_, 7);
  {
    Database db(Store::database_path(dir_));
    db.exec(
        "INSERT INTO runs (id, session_id, config_json, state, started_ms, frames, bytes) VALUES "
        "(1, 'a', '{}', 'finished', 1, 2, 22), (2, 'b', '{}', 'finished', 1, 2, 22)");
    db.exec(
        "INSERT INTO run_chunks (run_id, first_step, count, lines) VALUES "
        "(1, 0, 2, '{\"step\":0}\n{\"step\":1}\n'), (2, 0, 1, '{\"step\":0}\n'), "
        "(2, 1, 1, '{\"step\":1}\n')");
    // As the move leaves it after run 1's transaction.
    db.exec(
        "CREATE TABLE run_chunks_in_order (id INTEGER PRIMARY KEY, run_id INTEGER NOT NULL "
        "REFERENCES runs (id) ON DELETE CASCADE, first_step INTEGER NOT NULL, count INTEGER NOT "
        "NULL, lines TEXT NOT NULL, codec INTEGER NOT NULL DEFAULT 0)");
    db.exec(
        "INSERT INTO run_chunks_in_order (run_id, first_step, count, lines, codec) SELECT "
        "run_id, first_step, count, lines, codec FROM run_chunks WHERE run_id = 1");
    db.exec("DELETE FROM run_chunks WHERE run_id = 1");
  }
  Store store(dir_);
  EXPECT_EQ(store.schema_version(), 8);
  for (const std::int64_t run : {1, 2}) {
    const auto frames = store.run_frames(run);
    ASSERT_EQ(frames.size(), 2u) << "run " << run;
    EXPECT_EQ(frames[0].frame_json, "{\"step\":0}");
    EXPECT_EQ(frames[1].frame_json, "{\"step\":1}");
  }
  EXPECT_EQ(pragma(Store::database_path(dir_),
                   "SELECT COUNT(*) FROM sqlite_master WHERE name = "
                   "'run_chunks_in_order'"),
            "0");
  EXPECT_EQ(store.integrity_check(), "ok");
}

// What the order buys: a batch of many runs' small chunks (20 Hz runs, each chunk about 0.6 s
// of frames) writes the table's last pages, not a page a run. 200 runs that each have more
// than a leaf's worth of chunks already: keyed by run, the batch rewrote each run's last leaf
// (670 pages to the WAL here, with the splits); in written order its chunks fill the table's
// last pages (200 chunks of about 1.8 KiB: 44 at 8 KiB), plus the index's and the runs' leaves
// (59 in all).
TEST_F(PersistenceTest, ABatchOfManyRunsWritesTheTablesLastPagesNotALeafARun) {
  const std::vector<Frame> frames = varied_frames();
  constexpr int kRuns = 200;
  constexpr std::int64_t kFramesPerChunk = 12;
  Store store(dir_);
  std::vector<std::int64_t> ids;
  for (int i = 0; i < kRuns; ++i) ids.push_back(store.open_run(recorded("s-" + std::to_string(i))));
  const auto batch_at = [&](int k) {
    RunBatch batch;
    batch.now_ms = k;
    for (const std::int64_t id : ids) {
      RunChunk c{id, k * kFramesPerChunk, kFramesPerChunk, {}, {}};
      for (std::int64_t j = 0; j < kFramesPerChunk; ++j) {
        Frame f = frames[static_cast<std::size_t>((id * 37 + k * kFramesPerChunk + j) %
                                                  static_cast<std::int64_t>(frames.size()))];
        f.step = static_cast<long>(k * kFramesPerChunk + j);
        c.frames.push_back(f);
      }
      batch.chunks.push_back(std::move(c));
    }
    return batch;
  };
  constexpr int kEarlier = 16;
  for (int k = 0; k < kEarlier; ++k) store.commit_batch(batch_at(k));
  const fs::path file = Store::database_path(dir_);
  const std::int64_t stored_before = store.recorded_bytes();
  // Each run has more than a leaf of chunks: the premise of the count below.
  ASSERT_GT(stored_before / kRuns, 8192);
  EXPECT_EQ(pragma(file, "PRAGMA wal_checkpoint(TRUNCATE)"), "0");  // the WAL emptied
  store.commit_batch(batch_at(kEarlier));
  const std::int64_t batch_bytes = store.recorded_bytes() - stored_before;
  const fs::path wal = file.string() + "-wal";
  const auto wal_size = static_cast<std::int64_t>(fs::file_size(wal));
  const std::int64_t pages_written = (wal_size - 32) / (8192 + 24);  // its header, its frames
  // The chunks' pages, and at most as many again for the index, the runs and the tree above.
  EXPECT_LT(pages_written, 2 * (batch_bytes / 8192 + 1) + 8)
      << pages_written << " pages for " << batch_bytes << " B of chunks of " << kRuns << " runs";
  EXPECT_LT(pages_written, kRuns / 2);
  EXPECT_EQ(store.run_frames(ids.back()).size(),
            static_cast<std::size_t>((kEarlier + 1) * kFramesPerChunk));
}

// One run with a chunk of each codec a build has written: the text of schema 6 (codec 0),
// the zstd text of schema 7's first builds (codec 1), the columns (codec 2). Every frame reads
// back as the JSON append_frame_json() makes of it, across the chunks' edges and within a
// columns chunk.
TEST_F(PersistenceTest, ColumnChunksReadBesideTheTextAndZstdChunksOfOlderBuilds) {
  const std::vector<Frame> frames = varied_frames();
  const std::size_t n = frames.size();
  ASSERT_GT(n, 1200u);
  // Steps 0-1 as text (codec 0), 2..601 as zstd text (codec 1), 602.. as columns (codec 2);
  // each frame renumbered to its step, as a run records them.
  std::vector<Frame> steps = frames;
  for (std::size_t i = 0; i < n; ++i) steps[i].step = static_cast<long>(i);
  std::vector<std::string> texts;
  for (const Frame& f : steps) texts.push_back(json_of(f));
  Store::migrate_for_test(dir_, 6);
  {
    Database db(Store::database_path(dir_));
    db.exec(
        "INSERT INTO runs (id, session_id, config_json, state, started_ms, frames, bytes) "
        "VALUES (7, 'old', '{}', 'running', 1, 2, 0)");
    auto insert = db.prepare(
        "INSERT INTO run_chunks (run_id, first_step, count, lines) VALUES (7, 0, 2, ?1)");
    const std::string lines = texts[0] + "\n" + texts[1] + "\n";
    insert.bind(1, std::string_view(lines));
    insert.run();
  }
  Store store(dir_);
  RunBatch text_batch;
  text_batch.now_ms = 2;
  RunChunk zstd_text{7, 2, 600, {}, {}};
  for (std::size_t i = 2; i < 602; ++i) zstd_text.lines += texts[i] + "\n";
  text_batch.chunks = {zstd_text};
  store.commit_batch(text_batch);
  const std::int64_t text_stored = store.run(7)->bytes;
  RunBatch column_batch;
  column_batch.now_ms = 3;
  RunChunk columns{7, 602, 600, {}, {}};
  columns.frames.assign(steps.begin() + 602, steps.begin() + 1202);
  RunChunk rest{7, 1202, static_cast<std::int64_t>(n - 1202), {}, {}};
  rest.frames.assign(steps.begin() + 1202, steps.end());
  column_batch.chunks = {columns, rest};
  store.commit_batch(column_batch);
  const std::int64_t column_stored = store.run(7)->bytes - text_stored;
  const auto codec_of = [this](int first) {
    const std::string sql =
        "SELECT codec FROM run_chunks WHERE first_step = " + std::to_string(first);
    return pragma(Store::database_path(dir_), sql.c_str());
  };
  EXPECT_EQ(codec_of(0), "0");
  EXPECT_EQ(codec_of(2), "1");
  EXPECT_EQ(codec_of(602), "2");
  EXPECT_EQ(codec_of(1202), "2");
  EXPECT_GT(text_stored, 0);
  EXPECT_GT(column_stored, 0);
  const auto all = store.run_frames(7);
  ASSERT_EQ(all.size(), n);
  for (std::size_t i = 0; i < n; ++i) {
    ASSERT_EQ(all[i].step, static_cast<std::int64_t>(i));
    ASSERT_EQ(all[i].frame_json, texts[i]) << "step " << i;
  }
  // A range starting and ending inside column chunks, and one across every codec's edge.
  const auto inner = store.run_frames(7, 700, 1300);
  ASSERT_EQ(inner.size(), 601u);
  EXPECT_EQ(inner.front().frame_json, texts[700]);
  EXPECT_EQ(inner.back().frame_json, texts[1300]);
  const auto edges = store.run_frames(7, 1, 603);
  ASSERT_EQ(edges.size(), 603u);
  for (std::size_t i = 0; i < edges.size(); ++i) EXPECT_EQ(edges[i].frame_json, texts[i + 1]);
  // A visit that stops stops within a column chunk.
  long seen = 0;
  store.visit_frames(7, 610, 2000, [&seen](std::int64_t, std::string_view) { return ++seen < 5; });
  EXPECT_EQ(seen, 5);
  EXPECT_EQ(store.integrity_check(), "ok");
}

// The columns of like frames store in less than the zstd of their text: the same 400 frames of
// the figure-8, once as the zstd of their JSON lines (the earlier codec) and once as columns.
TEST_F(PersistenceTest, ColumnsOfARunStoreInLessThanItsZstdText) {
  const std::vector<Frame> frames = varied_frames();
  Store store(dir_);
  const std::int64_t a = store.open_run(recorded("a"));
  const std::int64_t b = store.open_run(recorded("b"));
  RunChunk text{a, 0, 400, {}, {}};
  RunChunk columns{b, 0, 400, {}, {}};
  for (long i = 0; i < 400; ++i) {
    Frame f = frames[static_cast<std::size_t>(i)];
    f.step = i;
    text.lines += json_of(f) + "\n";
    columns.frames.push_back(f);
  }
  RunBatch batch;
  batch.chunks = {text, columns};
  store.commit_batch(batch);
  const std::int64_t text_bytes = store.run(a)->bytes;
  const std::int64_t column_bytes = store.run(b)->bytes;
  std::printf("400 frames of the figure-8: %zu B of JSON, %lld B as zstd text, %lld B as columns\n",
              text.lines.size(), static_cast<long long>(text_bytes),
              static_cast<long long>(column_bytes));
  EXPECT_LT(column_bytes, text_bytes);
  EXPECT_EQ(store.run_frames(a).size(), 400u);
  const auto back = store.run_frames(b);
  ASSERT_EQ(back.size(), 400u);
  std::size_t at = 0;
  for (const RunFrame& f : back) {
    const std::size_t end = text.lines.find('\n', at);
    EXPECT_EQ(f.frame_json, text.lines.substr(at, end - at));
    at = end + 1;
  }
}

}  // namespace
}  // namespace ddrive::persistence
