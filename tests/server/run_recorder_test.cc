// The run recorder on a real SQLite file: the frames a session appends come back from the
// record as the very text its stream sent of them, and appending costs no allocation once a
// tape's buffers are warm (the writer hands each batch's buffer back).
#include "ddrive/recording/run_recorder.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <string_view>
#include <thread>

#include "allocation_counter.h"
#include "ddrive/api/config_json.h"
#include "ddrive/api/frame_codec.h"
#include "ddrive/api/stream_codec.h"
#include "ddrive/core/simulation.h"
#include "ddrive/persistence/sqlite.h"
#include "ddrive/persistence/store.h"

namespace ddrive::recording {
namespace {

namespace fs = std::filesystem;

class RunRecorderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::random_device random;
    dir_ = fs::temp_directory_path() /
           ("ddrive-recorder-" + std::to_string(::getpid()) + "-" + std::to_string(random()));
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

std::vector<Frame> frames_of(const char* config_text) {
  Simulation simulation(api::decode_config(nlohmann::json::parse(config_text)));
  std::vector<Frame> frames;
  while (std::optional<Frame> frame = simulation.step()) frames.push_back(*frame);
  return frames;
}

std::shared_ptr<server::RunTape> begin(RunRecorder& recorder, const std::string& session) {
  server::RunStart start;
  start.session_id = session;
  start.plant = "realistic";
  start.config_json = std::make_shared<const std::string>("{}");
  return recorder.begin(std::move(start));
}

// Two runs recorded at once as sessions record them (metrics when asked, batches between),
// the realistic plant's (a true pose) and MPC's (iterations, a path ahead): each frame read
// back from the record, through the tape and through a second store on the file as a
// restarted server reads it, is the frame's text in the stream message the session sent.
TEST_F(RunRecorderTest, RecordedFramesReadBackAsTheTextTheStreamSent) {
  const std::vector<Frame> realistic = frames_of(
      R"({"duration": 30, "plant": {"motor_lag": 0.06, "latency": 0.05, "encoder_ticks": 1440,
          "pose_source": "external", "pose_noise": [0.002, 0.01]}})");
  const std::vector<Frame> mpc = frames_of(R"({"duration": 10, "control": {"law": "mpc"}})");
  const std::vector<const std::vector<Frame>*> runs = {&realistic, &mpc};
  std::vector<std::int64_t> ids;
  {
    persistence::Store store(dir_);
    RunRecorder recorder(store, {});
    recorder.start();
    std::vector<std::shared_ptr<server::RunTape>> tapes = {begin(recorder, "a"),
                                                           begin(recorder, "b")};
    const RunMetrics metrics;
    for (std::size_t step = 0; step < realistic.size(); ++step) {
      for (std::size_t r = 0; r < runs.size(); ++r) {
        if (step >= runs[r]->size()) continue;
        tapes[r]->append(static_cast<long>(step), (*runs[r])[step]);
        if (tapes[r]->wants_metrics()) tapes[r]->set_metrics(metrics, static_cast<long>(step) + 1);
      }
      if (step % 97 == 0) recorder.flush();  // batches of odd sizes, as the writer's clock cuts
    }
    for (std::size_t r = 0; r < runs.size(); ++r) {
      tapes[r]->end("finished", std::make_shared<const std::string>("{}"),
                    static_cast<long>(runs[r]->size()), false);
    }
    recorder.stop();
    EXPECT_EQ(recorder.counters().frames, realistic.size() + mpc.size());
    EXPECT_EQ(recorder.counters().dropped, 0u);
    for (std::size_t r = 0; r < runs.size(); ++r) {
      std::vector<std::string> seen;
      tapes[r]->visit(0, static_cast<long>(runs[r]->size()),
                      [&seen](long step, std::string_view json) {
                        EXPECT_EQ(step, static_cast<long>(seen.size()));
                        seen.emplace_back(json);
                        return true;
                      });
      ASSERT_EQ(seen.size(), runs[r]->size());
      for (std::size_t i = 0; i < seen.size(); ++i) {
        std::string message;
        api::append_frame_message(message, (*runs[r])[i]);
        ASSERT_EQ(seen[i], api::frame_in_message(message)) << "run " << r << " step " << i;
      }
    }
    for (const auto& run : store.runs()) ids.push_back(run.id);
  }
  persistence::Store reopened(dir_);
  ASSERT_EQ(ids.size(), 2u);
  for (std::int64_t id : ids) {
    const auto run = reopened.run(id);
    ASSERT_TRUE(run);
    const std::vector<Frame>& frames = run->session_id == "a" ? realistic : mpc;
    EXPECT_EQ(run->frame_count, static_cast<std::int64_t>(frames.size()));
    const auto back = reopened.run_frames(id);
    ASSERT_EQ(back.size(), frames.size());
    for (std::size_t i = 0; i < back.size(); ++i) {
      std::string json;
      api::append_frame_json(json, frames[i]);
      ASSERT_EQ(back[i].frame_json, json) << run->session_id << " step " << i;
    }
  }
  EXPECT_EQ(reopened.integrity_check(), "ok");
}

// Once a tape's segment buffer has come back from a batch, a session appends a batch's frames
// without an allocation: the frame is copied into the buffer the last batch used.
TEST_F(RunRecorderTest, AppendingAllocatesNothingOnceTheBuffersAreWarm) {
  const std::vector<Frame> frames =
      frames_of(R"({"duration": 20, "plant": {"motor_lag": 0.06, "encoder_ticks": 1440}})");
  persistence::Store store(dir_);
  RunRecorder recorder(store, {});  // no writer thread: the test cuts the batches
  const std::shared_ptr<server::RunTape> tape = begin(recorder, "warm");
  const RunMetrics metrics;
  constexpr long kBatch = 100;
  long step = 0;
  long allocations_in_batch[4] = {};
  for (long& allocations : allocations_in_batch) {
    for (long i = 0; i < kBatch; ++i, ++step) {
      test::allocations = 0;
      test::counting_allocations = true;
      tape->append(step, frames[static_cast<std::size_t>(step)]);
      test::counting_allocations = false;
      allocations += test::allocations;
    }
    tape->set_metrics(metrics, step);  // the segment closes, as at the writer's request
    recorder.flush();
  }
  // The first batch grows its buffer (a vector doubling to 100 frames: 8 allocations); the
  // second grows another, since a segment opens before the writer has taken the one it
  // follows; from then on, the two buffers take turns.
  EXPECT_GT(allocations_in_batch[0], 0);
  EXPECT_EQ(allocations_in_batch[2], 0);
  EXPECT_EQ(allocations_in_batch[3], 0);
  EXPECT_EQ(recorder.counters().frames, static_cast<std::uint64_t>(4 * kBatch));
  EXPECT_EQ(tape->settled_steps(), 4 * kBatch);
  EXPECT_EQ(store.run_frames(store.runs().at(0).id).size(), static_cast<std::size_t>(4 * kBatch));
}

// Many sessions begun together (their rows opened in one transaction by the next batch) each
// have their run, with every frame they appended, and the retention counts them all.
TEST_F(RunRecorderTest, ManyRunsBegunTogetherEachKeepEveryFrame) {
  const std::vector<Frame> frames = frames_of(R"({"mode": "trajectory", "dt": 0.05,
    "duration": 1, "trajectory": {"x": {"curve": "sin", "amplitude": 1, "frequency": 1},
                                  "y": {"curve": "sin", "amplitude": 0.5, "frequency": 2}}})");
  ASSERT_EQ(frames.size(), 20u);  // 1 s at 20 Hz
  persistence::Store store(dir_);
  RunRecorderOptions options;
  options.max_runs = 250;  // fewer than the runs: the oldest ended ones go, never a running one
  RunRecorder recorder(store, options);
  constexpr int kRuns = 300;
  std::vector<std::shared_ptr<server::RunTape>> tapes;
  for (int i = 0; i < kRuns; ++i) tapes.push_back(begin(recorder, "s-" + std::to_string(i)));
  const RunMetrics metrics{};
  for (std::size_t step = 0; step < frames.size(); ++step) {
    for (auto& tape : tapes) {
      tape->append(static_cast<long>(step), frames[step]);
      if (tape->wants_metrics()) tape->set_metrics(metrics, static_cast<long>(step) + 1);
    }
    if (step % 5 == 4) recorder.flush();  // a batch every 5 frames, as at 20 Hz
  }
  // A batch writes the frames metrics cover: the last batch asked, the sessions answer.
  for (auto& tape : tapes) {
    EXPECT_TRUE(tape->wants_metrics());
    tape->set_metrics(metrics, 20);
  }
  recorder.flush();
  persistence::RunFilter all;
  all.limit = 1000;
  // Running: all 300 kept, whatever max_runs says.
  const auto running = store.runs(all);
  ASSERT_EQ(running.size(), static_cast<std::size_t>(kRuns));
  for (const auto& run : running) {
    EXPECT_EQ(run.state, "running");
    EXPECT_EQ(run.frame_count, 20) << run.session_id;
    EXPECT_FALSE(run.incomplete);
  }
  EXPECT_EQ(recorder.counters().frames, static_cast<std::uint64_t>(kRuns) * 20);
  EXPECT_EQ(recorder.counters().dropped, 0u);
  const auto json = std::make_shared<const std::string>("{}");
  for (auto& tape : tapes) tape->end("finished", json, 20, false);
  recorder.stop();
  // Ended: the 50 oldest go, the newest 250 stay with every frame.
  const auto kept = store.runs(all);
  ASSERT_EQ(kept.size(), 250u);
  EXPECT_EQ(kept.back().session_id, "s-50");
  EXPECT_EQ(store.run_frames(kept.back().id).size(), 20u);
  EXPECT_EQ(store.integrity_check(), "ok");
}

// At rate "max" a segment fills while the one before waits for the next batch: two closed
// segments a batch. Both buffers come back and are kept, so from the third batch on nothing is
// allocated (with one spare kept, the second segment of every batch grew a new buffer from
// nothing: 8 allocations for 100 frames here, 11 of up to 736 KiB at rate max).
TEST_F(RunRecorderTest, TwoSegmentsABatchAllocateNothingOnceTheBuffersAreWarm) {
  const std::vector<Frame> frames =
      frames_of(R"({"duration": 40, "plant": {"motor_lag": 0.06, "encoder_ticks": 1440}})");
  persistence::Store store(dir_);
  RunRecorder recorder(store, {});  // no writer thread: the test cuts the batches
  const std::shared_ptr<server::RunTape> tape = begin(recorder, "max");
  const RunMetrics metrics;
  constexpr long kSegment = 100;
  long step = 0;
  long allocations_in_batch[4] = {};
  for (long& allocations : allocations_in_batch) {
    for (int segment = 0; segment < 2; ++segment) {
      for (long i = 0; i < kSegment; ++i, ++step) {
        test::allocations = 0;
        test::counting_allocations = true;
        tape->append(step, frames[static_cast<std::size_t>(step)]);
        test::counting_allocations = false;
        allocations += test::allocations;
      }
      tape->set_metrics(metrics, step);  // closes the segment; the batch takes both
    }
    recorder.flush();
  }
  EXPECT_GT(allocations_in_batch[0], 0);
  EXPECT_EQ(allocations_in_batch[2], 0);
  EXPECT_EQ(allocations_in_batch[3], 0);
  EXPECT_EQ(tape->settled_steps(), 8 * kSegment);
  EXPECT_EQ(store.run_frames(store.runs().at(0).id).size(), static_cast<std::size_t>(8 * kSegment));
}

// A backlogged tape wakes the writer, whose batch finds none of its frames covered by metrics
// yet (the session answers the request at its next step); the metrics then wake it again, so
// the frames go at once and not a period (here an hour) later.
TEST_F(RunRecorderTest, ABackloggedTapesMetricsWakeTheWriter) {
  const std::vector<Frame> frames = frames_of(R"({"duration": 5})");
  persistence::Store store(dir_);
  RunRecorderOptions options;
  options.period = std::chrono::hours(1);
  options.backlog_bytes = 10 * sizeof(Frame);  // backlogged at 10 frames
  RunRecorder recorder(store, options);
  recorder.start();
  const std::shared_ptr<server::RunTape> tape = begin(recorder, "backlogged");
  for (long step = 0; step < 10; ++step) tape->append(step, frames[static_cast<std::size_t>(step)]);
  EXPECT_TRUE(tape->backlogged());
  // The batch the backlog woke: it opens the run's row and asks for metrics, commits no frame.
  const auto until = [](const std::function<bool()>& done) {
    for (int i = 0; i < 2000 && !done(); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    return done();
  };
  ASSERT_TRUE(until([&] { return recorder.counters().batches >= 1; }));
  EXPECT_EQ(tape->settled_steps(), 0);
  ASSERT_TRUE(tape->wants_metrics());
  tape->set_metrics(RunMetrics{}, 10);
  EXPECT_TRUE(until([&] { return tape->settled_steps() == 10; }));
  EXPECT_EQ(recorder.counters().frames, 10u);
  EXPECT_FALSE(tape->backlogged());
  tape->end("finished", std::make_shared<const std::string>("{}"), 10, false);
  recorder.stop();
}

// Sessions at 20 Hz on the writer's own clock (the defaults: a batch every P = 125 ms, max_loss
// L = 800 ms): a batch takes a run only when the next one would be too late, so a run goes
// about every 5 batches (the least j with (j + 2) P + D > L, D the time a batch takes: 0.625 s,
// 12.5 frames) rather than in every batch (2.5 frames a chunk). Over 4 s (80 frames) that is
// about 6 chunks a run and the one its end writes; the test allows 12 (room for batches up to
// 0.3 s slow: L - P - D = 0.375 s apart at the least, 4 s / 0.375 + 2), where a run in every
// batch made 33, or 17 at the former 250 ms. And what a kill -9 would
// lose stays within the bound at every step: the frames not yet settled (on disk) are at most
// those of the last second, 20.
TEST_F(RunRecorderTest, ARunIsWrittenAboutEvery625MsAndNeverMoreThanASecondBehind) {
  const std::vector<Frame> frames = frames_of(R"({"duration": 4})");
  ASSERT_EQ(frames.size(), 80u);  // 4 s at 20 Hz
  persistence::Store store(dir_);
  const RunRecorderOptions options;
  ASSERT_EQ(options.period, std::chrono::milliseconds(125));
  ASSERT_EQ(options.max_loss, std::chrono::milliseconds(800));
  RunRecorder recorder(store, options);
  recorder.start();
  constexpr int kRuns = 3;
  std::vector<std::shared_ptr<server::RunTape>> tapes;
  for (int i = 0; i < kRuns; ++i) tapes.push_back(begin(recorder, "paced-" + std::to_string(i)));
  const RunMetrics metrics{};
  long worst_behind = 0;  // [frames] appended and not settled, the most seen after a step
  auto next = std::chrono::steady_clock::now();
  for (std::size_t step = 0; step < frames.size(); ++step) {
    for (auto& tape : tapes) {
      tape->append(static_cast<long>(step), frames[step]);
      if (tape->wants_metrics()) tape->set_metrics(metrics, static_cast<long>(step) + 1);
      worst_behind = std::max(worst_behind, static_cast<long>(step) + 1 - tape->settled_steps());
    }
    next += std::chrono::milliseconds(50);
    std::this_thread::sleep_until(next);
  }
  const auto json = std::make_shared<const std::string>("{}");
  for (auto& tape : tapes) tape->end("finished", json, 80, false);
  recorder.stop();
  const RecorderCounters counters = recorder.counters();
  EXPECT_EQ(counters.frames, static_cast<std::uint64_t>(kRuns) * 80);
  EXPECT_EQ(counters.dropped, 0u);
  std::printf("%llu chunks for %d runs of 80 frames; at most %ld frames of a run not on disk\n",
              static_cast<unsigned long long>(counters.chunks), kRuns, worst_behind);
  EXPECT_LE(counters.chunks, static_cast<std::uint64_t>(kRuns) * 12);
  EXPECT_GE(counters.chunks, static_cast<std::uint64_t>(kRuns) * 2);  // batches, not one at the end
  EXPECT_LE(worst_behind, 20);
  for (const auto& run : store.runs()) EXPECT_EQ(store.run_frames(run.id).size(), 80u);
}

// Sessions created together are spread over the batches by blocks of neighbours (a block of
// 64 runs begun one after the other shares its batches): the runs a batch takes are then
// together in the runs table and the chunk index, a few pages for many runs, where runs
// spread one by one (the k-th run's phase k x 0.618) had every batch touch most of the
// pages of both (RecordPaced: 0.77 -> 0.45 WAL pages a chunk, tests/bench/RESULTS.md).
// Checked on the mechanism: in the order the chunks were written, the next run is mostly the
// next by id; and on what it costs: pages written per chunk.
TEST_F(RunRecorderTest, RunsBegunTogetherAreTakenInBlocksOfNeighbours) {
  const std::vector<Frame> frames = frames_of(R"({"duration": 2})");
  ASSERT_EQ(frames.size(), 40u);  // 2 s at 20 Hz: each run taken at least twice (every 0.625 s)
  persistence::Store store(dir_);
  RunRecorder recorder(store, RunRecorderOptions{});
  recorder.start();
  constexpr int kRuns = 320;  // 5 blocks of 64
  // A session's encoded config is about 1.5 KB (every field given): 5 runs' rows a page.
  const auto config = std::make_shared<const std::string>(std::string(1500, ' ') + "{}");
  std::vector<std::shared_ptr<server::RunTape>> tapes;
  for (int i = 0; i < kRuns; ++i) {
    server::RunStart start;
    start.session_id = "block-" + std::to_string(i);
    start.plant = "ideal";
    start.config_json = config;
    tapes.push_back(recorder.begin(std::move(start)));
  }
  const RunMetrics metrics{};
  auto next = std::chrono::steady_clock::now();
  for (std::size_t step = 0; step < frames.size(); ++step) {
    for (auto& tape : tapes) {
      tape->append(static_cast<long>(step), frames[step]);
      if (tape->wants_metrics()) tape->set_metrics(metrics, static_cast<long>(step) + 1);
    }
    next += std::chrono::milliseconds(50);
    std::this_thread::sleep_until(next);
  }
  // The chunks written while the runs ran (not those of the last flush, which takes them all
  // in order anyway).
  const std::int64_t pages = store.recording_pages_written();
  const std::uint64_t chunks = recorder.counters().chunks;
  const auto json = std::make_shared<const std::string>("{}");
  for (auto& tape : tapes) tape->end("finished", json, 40, false);
  recorder.stop();

  persistence::Database db(persistence::Store::database_path(dir_));
  auto order = db.prepare("SELECT run_id FROM run_chunks ORDER BY rowid LIMIT ?1");
  order.bind(1, static_cast<std::int64_t>(chunks));
  std::int64_t previous = -1;
  int pairs = 0;
  int neighbours = 0;  // the next run written is the next run by id
  while (order.step()) {
    const std::int64_t run = order.column_int(0);
    if (run == previous) continue;  // a run's second segment in a batch
    if (previous >= 0) {
      ++pairs;
      if (run == previous + 1) ++neighbours;
    }
    previous = run;
  }
  const double pages_per_chunk =
      static_cast<double>(pages) / static_cast<double>(std::max<std::uint64_t>(chunks, 1));
  std::printf("%d of %d runs in written order follow their neighbour; %.2f WAL pages a chunk\n",
              neighbours, pairs, pages_per_chunk);
  ASSERT_GE(pairs, kRuns);  // every run taken while running, at least once
  // A block's runs go together: only where a batch passes from one block to the next (and a
  // block split by its first cut's instant) does a run follow one other than its neighbour.
  EXPECT_GE(neighbours, pairs * 3 / 4);
  // A batch of a block writes its 64 chunks (about 45 KB) in 6 pages, its rows in 13 and its
  // index entries in 1 or 2; spread one by one, each chunk cost about a page of rows.
  EXPECT_LT(pages_per_chunk, 0.6);
}

// The writer thread runs at nice 10 (its batch's burst yields the cores to the control steps
// and the streams: at 2,000 streamed sessions the frames' p99 lateness 5.04-5.53 -> 4.74-5.13
// ms, the fleet map's 11.8-21.8 -> 8.7-9.7 ms, tests/bench/RESULTS.md). Read from the thread's
// /proc stat (field 19, after the parenthesised name), found by its name.
TEST_F(RunRecorderTest, TheWriterThreadRunsNiced) {
  const auto nice_of = [](const fs::path& task) -> std::optional<int> {
    std::FILE* file = std::fopen((task / "stat").c_str(), "r");
    if (!file) return std::nullopt;
    char line[1024] = {};
    const bool read = std::fgets(line, sizeof line, file) != nullptr;
    std::fclose(file);
    const char* after_name = read ? std::strrchr(line, ')') : nullptr;
    if (!after_name) return std::nullopt;
    // Fields 3 to 19 follow: state, then 15 numbers, then nice.
    std::string rest(after_name + 2);
    std::size_t at = 0;
    for (int field = 3; field < 19; ++field) at = rest.find(' ', at) + 1;
    return std::stoi(rest.substr(at));
  };
  const std::optional<int> own = nice_of("/proc/thread-self");
  ASSERT_TRUE(own.has_value());
  if (*own > 10) GTEST_SKIP() << "the test runs at nice " << *own << ", above the writer's";
  persistence::Store store(dir_);
  RunRecorder recorder(store, RunRecorderOptions{});
  recorder.start();
  // The thread sets its own nice as it starts: looked for until it has (or 5 s went by).
  std::optional<int> writer;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (writer != 10 && std::chrono::steady_clock::now() < deadline) {
    for (const auto& task : fs::directory_iterator("/proc/self/task")) {
      std::FILE* comm = std::fopen((task.path() / "comm").c_str(), "r");
      if (!comm) continue;
      char name[64] = {};
      const bool read = std::fgets(name, sizeof name, comm) != nullptr;
      std::fclose(comm);
      if (read && std::string_view(name).starts_with("ddrive-record")) {
        writer = nice_of(task.path());
      }
    }
    if (writer != 10) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  recorder.stop();
  ASSERT_TRUE(writer.has_value()) << "no thread named ddrive-record";
  EXPECT_EQ(*writer, 10);
  EXPECT_EQ(nice_of("/proc/thread-self"), own);  // this thread's is its own
}

}  // namespace
}  // namespace ddrive::recording
