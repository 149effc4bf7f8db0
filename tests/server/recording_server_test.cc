// Runs recorded as they go, through the real ddrive-server and its SQLite file: a kill -9 in
// the middle of a simulated and of a robot run leaves every frame up to at most 1 s before the
// kill, and the restarted server lists the run as server_stopped; a long run at rate "max"
// keeps only its window in memory and every frame on disk; a write that fails (the database
// locked by another process beyond the busy timeout) faults nothing.
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <zstd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "ddrive/persistence/frame_columns.h"
#include "robot_server_fixture.h"

namespace ddrive::test {
namespace {

// The rows of a query on the database file, each as its columns' bytes.
std::vector<std::vector<std::string>> query(const fs::path& file, const std::string& sql) {
  std::vector<std::vector<std::string>> rows;
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(file.c_str(), &db, SQLITE_OPEN_READWRITE, nullptr) != SQLITE_OK) {
    sqlite3_close(db);
    ADD_FAILURE() << "cannot open " << file;
    return rows;
  }
  sqlite3_busy_timeout(db, 5000);
  sqlite3_stmt* stmt = nullptr;
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &stmt, nullptr) != SQLITE_OK) {
    ADD_FAILURE() << sqlite3_errmsg(db) << " in " << sql;
  }
  while (stmt && sqlite3_step(stmt) == SQLITE_ROW) {
    std::vector<std::string> row;
    for (int i = 0; i < sqlite3_column_count(stmt); ++i) {
      const auto* bytes = static_cast<const char*>(sqlite3_column_blob(stmt, i));
      row.emplace_back(
          bytes ? std::string(bytes, static_cast<std::size_t>(sqlite3_column_bytes(stmt, i)))
                : std::string());
    }
    rows.push_back(std::move(row));
  }
  sqlite3_finalize(stmt);
  sqlite3_close(db);
  return rows;
}

// A chunk stored as one zstd frame, decompressed (empty when it is not one).
std::string unzstd(const std::string& stored) {
  const unsigned long long size = ZSTD_getFrameContentSize(stored.data(), stored.size());
  if (size == ZSTD_CONTENTSIZE_ERROR || size == ZSTD_CONTENTSIZE_UNKNOWN) return {};
  std::string out(static_cast<std::size_t>(size), '\0');
  const std::size_t got = ZSTD_decompress(out.data(), out.size(), stored.data(), stored.size());
  return ZSTD_isError(got) ? std::string() : out;
}

// The session's run in the file: its chunks must be contiguous from step 0 with the frame
// count the row says; returns that count (-1 when the chunks have a gap).
long contiguous_frames(const fs::path& file, const std::string& session) {
  const auto run = query(file, "SELECT id, frames FROM runs WHERE session_id = '" + session + "'");
  if (run.size() != 1) {
    ADD_FAILURE() << run.size() << " runs for session " << session;
    return -1;
  }
  long next = 0;
  for (auto& chunk : query(file,
                           "SELECT first_step, count, lines, codec FROM run_chunks "
                           "WHERE run_id = " +
                               run[0][0] + " ORDER BY first_step")) {
    if (std::stol(chunk[0]) != next) return -1;
    // Each line is the frame of its step; codec 1 stores the lines as one zstd frame, codec 2
    // the frames as columns in one zstd frame (each frame's step must be its own).
    const long count = std::stol(chunk[1]);
    if (chunk[3] == "2") {
      std::vector<Frame> frames;
      persistence::decode_frame_columns(unzstd(chunk[2]), next, frames);
      if (static_cast<long>(frames.size()) != count) return -1;
      for (long i = 0; i < count; ++i) {
        if (frames[static_cast<std::size_t>(i)].step != next + i) return -1;
      }
      next += count;
      continue;
    }
    if (chunk[3] == "1") chunk[2] = unzstd(chunk[2]);
    std::size_t at = 0;
    for (long i = 0; i < count; ++i) {
      const std::size_t end = chunk[2].find('\n', at);
      if (end == std::string::npos) return -1;
      if (json::parse(chunk[2].substr(at, end - at)).value("step", -1L) != next + i) return -1;
      at = end + 1;
    }
    next += count;
  }
  EXPECT_EQ(next, std::stol(run[0][1]));
  return next;
}

std::string integrity(const fs::path& file) {
  const auto rows = query(file, "PRAGMA integrity_check");
  return rows.empty() ? "none" : rows[0][0];
}

json sine_config(Server& server, double duration) {
  json config;
  const json presets = server.get_json("/api/v1/presets");  // outlives the loop over its array
  for (const auto& p : presets["presets"]) {
    if (p["name"] == "sine_path") config = p["config"];
  }
  config["duration"] = duration;
  return config;
}

// Kills the server with SIGKILL at the step it last reported; checks the record and what the
// restarted server lists. `session` runs at 1x: 20 frames a second.
void kill_and_check(const TempDir& dir, std::unique_ptr<Server>& server, const std::string& session,
                    std::uint16_t robot_port) {
  std::this_thread::sleep_for(3s);
  const long reported = server->get_json("/api/v1/sessions/" + session)["step"];
  server->process().kill(SIGKILL);
  server->process().wait();
  server.reset();
  const fs::path file = dir.path() / "ddrive.sqlite3";
  EXPECT_EQ(integrity(file), "ok");
  const long recorded = contiguous_frames(file, session);
  std::printf("kill -9 at step %ld (reported just before): %ld frames recorded, %ld missing\n",
              reported, recorded, reported - recorded);
  // At most 1 s (20 frames at 1x) before the kill is missing.
  EXPECT_GE(recorded, reported - 20);
  EXPECT_GT(recorded, 40);

  server = std::make_unique<Server>(dir.path(), robot_port);
  const json runs = server->get_json("/api/v1/runs")["runs"];
  ASSERT_EQ(runs.size(), 1u) << runs.dump();
  const json& run = runs[0];
  EXPECT_EQ(run["session"], session);
  EXPECT_EQ(run["state"], "stopped");
  EXPECT_EQ(run["stop_reason"], "server_stopped");
  EXPECT_EQ(run["frames"], recorded);
  EXPECT_FALSE(run["incomplete"].get<bool>());
  EXPECT_FALSE(run["ended"].is_null());
  // The metrics are those of the last frame in the record.
  EXPECT_EQ(run["metrics"]["steps"], recorded);
  const json frames = server->get_json("/api/v1/runs/" + std::to_string(run["id"].get<long>()) +
                                       "/frames")["frames"];
  ASSERT_EQ(static_cast<long>(frames.size()), recorded);
  EXPECT_EQ(frames.back()["step"], recorded - 1);
}

TEST(Recording, Kill9DuringASimulatedRunKeepsEveryFrameUpToTheLastSecond) {
  TempDir dir;
  const std::uint16_t robot_port = free_port();
  auto server = std::make_unique<Server>(dir.path(), robot_port);
  ASSERT_NE(server->port(), 0);
  const auto created = server->post("/api/v1/sessions", sine_config(*server, 600).dump());
  ASSERT_EQ(created.status, 201) << created.body;
  const std::string id = json::parse(created.body)["id"];
  ASSERT_EQ(server->post("/api/v1/sessions/" + id + "/start").status, 200);
  kill_and_check(dir, server, id, robot_port);
}

TEST(Recording, Kill9DuringARobotRunKeepsEveryFrameUpToTheLastSecond) {
  TempDir dir;
  const std::uint16_t robot_port = free_port();
  auto server = std::make_unique<Server>(dir.path(), robot_port);
  ASSERT_NE(server->port(), 0);
  const std::string key = write_key_file(dir.path(), "rec-1", server->enroll("rec-1"));
  std::vector<std::string> args = robot_args(robot_port, "rec-1");
  args.insert(args.end(), {"--key-file", key});
  Child robot(args);
  ASSERT_TRUE(eventually(
      [&] { return server->get_json("/api/v1/robots/rec-1").value("connected", false); }));
  const std::string id = server->sine_session("rec-1", 600);
  ASSERT_EQ(server->post("/api/v1/sessions/" + id + "/start").status, 200);
  kill_and_check(dir, server, id, robot_port);
  const json run = server->get_json("/api/v1/runs")["runs"][0];
  EXPECT_EQ(run["robot"], "rec-1");
  EXPECT_EQ(run["plant"], "robot");
}

long rss_kib(pid_t pid) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  }
  return -1;
}

// The sampled RSS of a run [KiB]: at a tenth of its steps, and the peaks from there to the half
// and after it.
struct RssOverTheRun {
  long expected_steps = 0;
  long at_a_tenth = -1;
  long peak = 0;
  long first_half_peak = 0;
  long second_half_peak = 0;

  void sample(long rss, long step) {
    if (at_a_tenth < 0 && step >= expected_steps / 10) at_a_tenth = rss;
    if (at_a_tenth < 0) return;
    peak = std::max(peak, rss);
    long& half_peak = step < expected_steps / 2 ? first_half_peak : second_half_peak;
    half_peak = std::max(half_peak, rss);
  }
};

// The finished session `id`'s record holds its `steps` frames, complete, and its older frames
// come back from it: a range, and the CSV export streamed whole.
void expect_every_frame_recorded(Server& server, const std::filesystem::path& data_dir,
                                 const std::string& id, long steps) {
  const std::string path = "/api/v1/sessions/" + id;
  // The record: every frame, complete, finished.
  json run;
  ASSERT_TRUE(eventually(
      [&] {
        const json runs = server.get_json("/api/v1/runs")["runs"];
        if (runs.empty()) return false;
        run = runs[0];
        return run["state"] == "finished";
      },
      10s));
  EXPECT_EQ(run["frames"], steps);
  EXPECT_FALSE(run["incomplete"].get<bool>());
  EXPECT_EQ(contiguous_frames(data_dir / "ddrive.sqlite3", id), steps);
  // The session's older frames come back from the record, the CSV export streams them all.
  const json early = server.get_json(path + "/frames?from=10&to=15")["frames"];
  ASSERT_EQ(early.size(), 5u);
  EXPECT_EQ(early[0]["step"], 10);
  const auto csv = server.get(path + "/frames?format=csv");
  ASSERT_EQ(csv.status, 200);
  EXPECT_NE(csv.headers.find("chunked"), std::string::npos);
  EXPECT_EQ(std::count(csv.body.begin(), csv.body.end(), '\n'), steps);  // the header + rows
  EXPECT_EQ(csv.body.substr(csv.body.rfind('\n') + 1, std::to_string(steps - 1).size() + 1),
            std::to_string(steps - 1) + ",");
}

// The goal's 6 h of run time (432,000 frames, about 2 s at rate "max"; an hour under the
// sanitizers; DDRIVE_RECORDING_HOURS=N for N hours, up to 24) with a 5 s window (100 frames):
// the server's RSS does not grow with the run (the peak over its second half within 2 MiB of
// the peak from a tenth to the half, the goal), where the frames alone would take 17 MB an
// hour (240 B each), and every frame is on disk.
TEST(Recording, AnHourAtMaxRateKeepsItsWindowInMemoryAndEveryFrameOnDisk) {
  const char* hours_text = std::getenv("DDRIVE_RECORDING_HOURS");
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  constexpr long kDefaultHours = 1;
#else
  constexpr long kDefaultHours = 6;
#endif
  const long hours = hours_text ? std::max(1L, std::atol(hours_text)) : kDefaultHours;
  const long expected_steps = hours * 72000;
  TempDir dir;
  Server server(dir.path(), free_port(), {"--history-window", "5"});
  ASSERT_NE(server.port(), 0);
  json config;
  config["duration"] = 3600.0 * static_cast<double>(hours);
  const auto created = server.post("/api/v1/sessions", config.dump());
  ASSERT_EQ(created.status, 201) << created.body;
  const std::string id = json::parse(created.body)["id"];
  const std::string path = "/api/v1/sessions/" + id;
  ASSERT_EQ(server.post(path + "/start", R"({"rate": "max"})").status, 200);
  RssOverTheRun rss{expected_steps};
  json session;
  const auto started = std::chrono::steady_clock::now();
  ASSERT_TRUE(eventually(
      [&] {
        session = server.get_json(path);
        rss.sample(rss_kib(server.process().pid()), session.value("step", 0L));
        return session.value("state", "") == "finished";
      },
      300s));
  const long start_rss = rss.at_a_tenth;
  const long peak_rss = rss.peak;
  const long first_half_peak = rss.first_half_peak;
  const long second_half_peak = rss.second_half_peak;
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  const long steps = session["metrics"]["steps"];
  std::printf("%ld frames in %.1f s at max rate, recorded as they went (%.0f frames/s)\n", steps,
              seconds, static_cast<double>(steps) / seconds);
  EXPECT_EQ(steps, expected_steps);
  std::printf(
      "%ld frames at max rate, 5 s window: RSS %ld KiB at a tenth, peak %ld KiB after "
      "(+%ld KiB); peak %ld KiB from a tenth to the half, %ld KiB after it (%+ld KiB)\n",
      steps, start_rss, peak_rss, peak_rss - start_rss, first_half_peak, second_half_peak,
      second_half_peak - first_half_peak);
  EXPECT_GT(start_rss, 0);
  EXPECT_GT(first_half_peak, 0);
  EXPECT_GT(second_half_peak, 0);
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  // A sanitizer's quarantine and shadow memory hold freed blocks: RSS says nothing here.
#else
  // Growth with the run, the goal: what the frames would add (17 MB an hour) or anything kept
  // per frame or batch shows as a second half's peak above the first's. Peaks, not samples:
  // the RSS swings by 1 to 2.5 MiB from batch to batch (the segment buffers in flight, and the
  // allocator's freed pages decommitted every half second or so), the same early and late.
  EXPECT_LT(second_half_peak - first_half_peak, 2048);
  // The swing itself, from the sample at a tenth. The server's allocator takes memory in 2 MiB
  // pages, so the RSS moves by whole pages: +4 KiB, +2,052 KiB (one page) or +4,100 KiB (two)
  // in 13 runs since the WAL writes were gathered, where the run takes 1.0 to 1.2 s and its
  // tenth comes 0.1 s in, before the buffers in flight and SQLite's cache have their size (+0.2
  // to +2.8 MiB before, at 1.7 to 2.3 s a run). At most two pages, and 1 MiB of small ones.
  constexpr long kLargePageKiB = 2048;
  EXPECT_LE(peak_rss - start_rss, 2 * kLargePageKiB + 1024);
#endif
  expect_every_frame_recorded(server, dir.path(), id, steps);
}

// The database locked by another process past the server's 5 s busy timeout: a batch fails.
// The session finishes as if nothing happened; the record is marked incomplete, /metrics
// counts the failure and the lost frames, and the log says why.
TEST(Recording, AFailedWriteFaultsNothingAndMarksTheRecordIncomplete) {
  TempDir dir;
  Server server(dir.path(), free_port(), {"--log-level", "warn"}, true);
  ASSERT_NE(server.port(), 0);
  json config;
  config["duration"] = 12.0;
  const auto created = server.post("/api/v1/sessions", config.dump());
  ASSERT_EQ(created.status, 201) << created.body;
  const std::string id = json::parse(created.body)["id"];
  ASSERT_EQ(server.post("/api/v1/sessions/" + id + "/start").status, 200);
  std::this_thread::sleep_for(1s);
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open((dir.path() / "ddrive.sqlite3").c_str(), &db), SQLITE_OK);
    // The recorder may be inside a batch's transaction right now: wait for it, not fail.
    sqlite3_busy_timeout(db, 5000);
    ASSERT_EQ(sqlite3_exec(db, "BEGIN EXCLUSIVE", nullptr, nullptr, nullptr), SQLITE_OK);
    std::this_thread::sleep_for(6500ms);
    sqlite3_exec(db, "ROLLBACK", nullptr, nullptr, nullptr);
    sqlite3_close(db);
  }
  json session;
  ASSERT_TRUE(eventually(
      [&] {
        session = server.get_json("/api/v1/sessions/" + id);
        return session.value("state", "") != "running";
      },
      20s));
  EXPECT_EQ(session["state"], "finished");
  EXPECT_EQ(session["metrics"]["steps"], 240);
  json run;
  ASSERT_TRUE(eventually(
      [&] {
        run = server.get_json("/api/v1/runs")["runs"][0];
        return run["state"] == "finished";
      },
      10s));
  EXPECT_TRUE(run["incomplete"].get<bool>());
  EXPECT_NE(run["incomplete_reason"].get<std::string>().find("locked"), std::string::npos)
      << run.dump();
  EXPECT_LT(run["frames"].get<long>(), 240);
  EXPECT_GT(run["frames"].get<long>(), 100);  // the batches before and after the lock
  const std::string metrics = server.get("/metrics").body;
  EXPECT_NE(metrics.find("ddrive_record_write_failures_total 1"), std::string::npos) << metrics;
  EXPECT_NE(metrics.find("ddrive_record_incomplete_runs_total 1"), std::string::npos);
  EXPECT_EQ(metrics.find("ddrive_record_dropped_frames_total 0"), std::string::npos);
  EXPECT_TRUE(server.process().line_with("could not be written", 2s));
}

}  // namespace
}  // namespace ddrive::test
