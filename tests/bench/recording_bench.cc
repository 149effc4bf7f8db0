// What recording a run costs per frame, against what making the frame costs, in the same run.
//
// The process runs on the server's allocator (mimalloc with large pages, main() below).
// Record/sessions:N: N tapes of the real run recorder on a real SQLite file (WAL,
// synchronous=FULL batches every 125 ms), each fed a real run's frames (the figure-8 on the
// ideal plant) with its metrics once a batch, as a session does; a tape the writer has not caught
// up with waits, as a session at rate "max" does. cpu_ns_per_frame is the process's CPU (user +
// system, the writer thread's included) over every frame appended and committed, from the first
// append to the last commit; session_ns is the part spent appending (the control step's side).
// RecordPaced (below) is the server's case: many tapes at a session's rate.
// Peer: StepAndEncode, a control step of the same run and its frame's JSON (what a session
// does per frame without recording).
#include <benchmark/benchmark.h>
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <random>
#include <thread>
#include <vector>

#include "ddrive/allocator/allocator.h"
#include "ddrive/api/config_json.h"
#include "ddrive/api/frame_codec.h"
#include "ddrive/api/json_input.h"
#include "ddrive/core/simulation.h"
#include "ddrive/recording/run_recorder.h"

namespace ddrive {
namespace {

namespace fs = std::filesystem;

RunConfig figure_eight() {
  return api::decode_config(nlohmann::json::parse(R"({"mode": "trajectory", "dt": 0.05,
    "duration": 100, "trajectory": {"x": {"curve": "sin", "amplitude": 1, "frequency": 1},
                                    "y": {"curve": "sin", "amplitude": 0.5, "frequency": 2}}})"));
}

const std::vector<Frame>& run_frames() {
  static const std::vector<Frame> frames = [] {
    Simulation simulation(figure_eight());
    std::vector<Frame> out;
    while (std::optional<Frame> frame = simulation.step()) out.push_back(*frame);
    return out;
  }();
  return frames;
}

double cpu_seconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  const auto seconds = [](const timeval& t) {
    return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_usec) * 1e-6;
  };
  return seconds(usage.ru_utime) + seconds(usage.ru_stime);
}

// What both recording benchmarks feed their tapes: the run's frames, its metrics (as a
// session's end carries them, and as JSON), and a folder of their own, removed at the end.
struct RecordInputs {
  const std::vector<Frame>& frames = run_frames();
  const RunMetrics run_metrics = Simulation(figure_eight()).metrics();
  const std::shared_ptr<const std::string> metrics =
      std::make_shared<const std::string>(api::metrics_to_json(run_metrics).dump());
  const fs::path dir = [] {
    std::random_device random;
    return fs::temp_directory_path() /
           ("ddrive-record-bench-" + std::to_string(::getpid()) + "-" + std::to_string(random()));
  }();

  RecordInputs() = default;
  RecordInputs(const RecordInputs&) = delete;
  RecordInputs& operator=(const RecordInputs&) = delete;
  ~RecordInputs() { fs::remove_all(dir); }
};

// One iteration's recorder: a new store in `dir` (emptied first), its run recorder started.
struct Recording {
  explicit Recording(const fs::path& dir, recording::RunRecorderOptions options = {})
      : store(emptied(dir)), recorder(store, options) {
    recorder.start();
  }
  // A tape for each of `sessions` sessions on the ideal plant.
  std::vector<std::shared_ptr<server::RunTape>> begin_tapes(int sessions) {
    std::vector<std::shared_ptr<server::RunTape>> tapes;
    for (int i = 0; i < sessions; ++i) {
      server::RunStart start;
      start.session_id = "bench-" + std::to_string(i);
      start.plant = "ideal";
      start.config_json = config_json;  // as a session gives its encoded config
      tapes.push_back(recorder.begin(std::move(start)));
    }
    return tapes;
  }

  persistence::Store store;
  // The figure-8's config as a session encodes it (every field, its defaults included): the
  // runs' rows are the server's size.
  const std::shared_ptr<const std::string> config_json =
      std::make_shared<const std::string>(api::dump(api::encode_config(figure_eight())));
  recording::RunRecorder recorder;

 private:
  static const fs::path& emptied(const fs::path& dir) {
    fs::remove_all(dir);
    return dir;
  }
};

void BM_Record(benchmark::State& state) {
  const int sessions = static_cast<int>(state.range(0));
  const long frames_each = state.range(1);
  const RecordInputs inputs;
  const std::vector<Frame>& frames = inputs.frames;
  double cpu_per_frame = 0.0;
  double session_per_frame = 0.0;
  double dropped = 0.0;
  double stored = 0.0;
  for (auto _ : state) {
    Recording recording(inputs.dir);
    std::vector<std::shared_ptr<server::RunTape>> tapes = recording.begin_tapes(sessions);
    const double cpu_start = cpu_seconds();
    std::chrono::steady_clock::duration appending{};
    for (long step = 0; step < frames_each; ++step) {
      const Frame& frame = frames[static_cast<std::size_t>(step) % frames.size()];
      for (auto& tape : tapes) {
        while (tape->backlogged()) {  // as a session at rate "max" waits
          if (tape->wants_metrics()) tape->set_metrics(inputs.run_metrics, step);
          std::this_thread::sleep_for(std::chrono::milliseconds(1));
        }
        const auto t0 = std::chrono::steady_clock::now();
        tape->append(step, frame);
        if (tape->wants_metrics()) tape->set_metrics(inputs.run_metrics, step + 1);
        appending += std::chrono::steady_clock::now() - t0;
      }
    }
    for (auto& tape : tapes) tape->end("finished", inputs.metrics, frames_each, false);
    recording.recorder.stop();
    stored = static_cast<double>(recording.store.recorded_bytes());
    const double total = static_cast<double>(sessions) * static_cast<double>(frames_each);
    cpu_per_frame = (cpu_seconds() - cpu_start) / total * 1e9;
    session_per_frame = std::chrono::duration<double, std::nano>(appending).count() / total;
    const recording::RecorderCounters counters = recording.recorder.counters();
    dropped = static_cast<double>(counters.dropped);
    if (counters.frames != static_cast<std::uint64_t>(total)) {
      state.SkipWithError("not every frame was committed");
    }
  }
  state.counters["cpu_ns_per_frame"] = cpu_per_frame;
  state.counters["session_ns"] = session_per_frame;
  state.counters["dropped"] = dropped;
  state.counters["stored_B_per_frame"] =
      stored / (static_cast<double>(sessions) * static_cast<double>(frames_each));
}
BENCHMARK(BM_Record)
    ->Name("Record/sessions")
    ->Args({1, 200000})
    ->Args({100, 4000})
    ->Args({1000, 400})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

// [B] the process's resident set now.
double resident_bytes() {
  long pages = 0;
  long resident = 0;
  if (std::FILE* statm = std::fopen("/proc/self/statm", "r")) {
    if (std::fscanf(statm, "%ld %ld", &pages, &resident) != 2) resident = 0;
    std::fclose(statm);
  }
  return static_cast<double>(resident) * static_cast<double>(::sysconf(_SC_PAGESIZE));
}

// RecordPaced/sessions/hz/seconds/max_loss: the server's case, where a batch holds few frames
// of each of many runs: N tapes each given a frame every 1/hz s (all of them at each tick, as
// sessions on their timers are) for `seconds`, then ended; the recorder's max_loss [ms] (its
// default 800: each run about every 0.625 s; 700: 0.5 s; 900: 0.75 s; 0: every run in every
// batch, the peer).
// cpu_ns_per_frame as above (the appending thread sleeps between ticks, so it is the recording's
// CPU alone); rss_KiB_per_session is the resident set the tapes and the recording's cache added by
// the last tick, over N (run this one alone: memory the benchmarks before it freed would be counted
// as reused).
void BM_RecordPaced(benchmark::State& state) {
  const int sessions = static_cast<int>(state.range(0));
  const long hz = state.range(1);
  const long steps = hz * state.range(2);
  recording::RunRecorderOptions options;
  options.max_loss = std::chrono::milliseconds(state.range(3));
  const RecordInputs inputs;
  const std::vector<Frame>& frames = inputs.frames;
  double cpu_per_frame = 0.0;
  double rss_per_session = 0.0;
  double dropped = 0.0;
  double chunks_per_run_s = 0.0;
  double wal_pages_per_chunk = 0.0;
  for (auto _ : state) {
    Recording recording(inputs.dir, options);
    const double rss_start = resident_bytes();
    std::vector<std::shared_ptr<server::RunTape>> tapes = recording.begin_tapes(sessions);
    const double cpu_start = cpu_seconds();
    const auto tick = std::chrono::nanoseconds(1'000'000'000 / hz);
    auto next = std::chrono::steady_clock::now();
    for (long step = 0; step < steps; ++step) {
      const Frame& frame = frames[static_cast<std::size_t>(step) % frames.size()];
      for (auto& tape : tapes) {
        tape->append(step, frame);
        if (tape->wants_metrics()) tape->set_metrics(inputs.run_metrics, step + 1);
      }
      next += tick;
      std::this_thread::sleep_until(next);
    }
    rss_per_session = (resident_bytes() - rss_start) / static_cast<double>(sessions);
    for (auto& tape : tapes) tape->end("finished", inputs.metrics, steps, false);
    recording.recorder.stop();
    const double total = static_cast<double>(sessions) * static_cast<double>(steps);
    cpu_per_frame = (cpu_seconds() - cpu_start) / total * 1e9;
    // Frames the queue had no room for (a writer starved on a loaded machine) are counted,
    // not hidden: the figure is the CPU of what was written.
    const recording::RecorderCounters counters = recording.recorder.counters();
    dropped = static_cast<double>(counters.dropped);
    chunks_per_run_s = static_cast<double>(counters.chunks) / static_cast<double>(sessions) /
                       static_cast<double>(state.range(2));
    wal_pages_per_chunk = static_cast<double>(recording.store.recording_pages_written()) /
                          static_cast<double>(std::max<std::uint64_t>(counters.chunks, 1));
  }
  state.counters["cpu_ns_per_frame"] = cpu_per_frame;
  state.counters["rss_KiB_per_session"] = rss_per_session / 1024.0;
  state.counters["dropped"] = dropped;
  state.counters["chunks_per_run_s"] = chunks_per_run_s;
  state.counters["wal_pages_per_chunk"] = wal_pages_per_chunk;
}
BENCHMARK(BM_RecordPaced)
    ->Name("RecordPaced/sessions_hz_seconds")
    ->Args({2000, 20, 6, 700})
    ->Args({2000, 20, 6, 800})
    ->Args({2000, 20, 6, 900})
    ->Args({2000, 20, 6, 0})
    ->Args({2000, 20, 120, 800})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

// ReadRecorded/runs: what reading a recorded run back costs (the frames routes, CSV, JSON,
// MCAP and replay all visit its frames as JSON), from a file the way the recorder leaves it:
// `runs` runs of 60 s at 20 Hz recorded together, a chunk of 12 frames (0.6 s) of each run a
// batch, so one run's chunks lie among every other run's. Each iteration reads one run whole
// on a new connection (the OS's page cache warm, SQLite's cold, as a request finds it);
// ns_per_frame is the wall time per frame visited, on this thread alone.
// Peer: the same store with one run (its chunks adjacent).
void BM_ReadRecorded(benchmark::State& state) {
  const int runs = static_cast<int>(state.range(0));
  constexpr long kFramesPerChunk = 12;
  constexpr long kFramesPerRun = 1200;  // [frames] 60 s at 20 Hz
  const RecordInputs inputs;
  const std::vector<Frame>& frames = inputs.frames;
  std::vector<std::int64_t> ids;
  {
    fs::remove_all(inputs.dir);
    persistence::Store store(inputs.dir);
    for (int i = 0; i < runs; ++i) {
      persistence::RunRecord run;
      run.session_id = "bench-" + std::to_string(i);
      run.config_json = "{}";
      run.plant = "ideal";
      run.started_ms = 1;
      ids.push_back(store.open_run(run));
    }
    for (long first = 0; first < kFramesPerRun; first += kFramesPerChunk) {
      persistence::RunBatch batch;
      batch.now_ms = first;
      for (const std::int64_t id : ids) {
        persistence::RunChunk chunk{id, first, kFramesPerChunk, {}, {}};
        for (long step = first; step < first + kFramesPerChunk; ++step) {
          Frame frame = frames[static_cast<std::size_t>(step) % frames.size()];
          frame.step = step;
          chunk.frames.push_back(frame);
        }
        batch.chunks.push_back(std::move(chunk));
      }
      store.commit_batch(batch);
    }
  }
  long visited = 0;
  double reading = 0.0;  // [s]
  std::size_t next = 0;
  for (auto _ : state) {
    persistence::Store store(inputs.dir);
    const std::int64_t id = ids[next++ % ids.size()];
    std::size_t bytes = 0;
    const auto t0 = std::chrono::steady_clock::now();
    store.visit_frames(id, 0, kFramesPerRun, [&](std::int64_t, std::string_view json) {
      bytes += json.size();
      ++visited;
      return true;
    });
    const auto elapsed = std::chrono::steady_clock::now() - t0;
    const double seconds = std::chrono::duration<double>(elapsed).count();
    reading += seconds;
    state.SetIterationTime(seconds);
    benchmark::DoNotOptimize(bytes);
  }
  state.counters["ns_per_frame"] = visited > 0 ? reading / static_cast<double>(visited) * 1e9 : 0.0;
}
BENCHMARK(BM_ReadRecorded)
    ->Name("ReadRecorded/runs")
    ->Arg(1)
    ->Arg(500)
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);

// The peer: a control step of the same run and its frame's JSON.
void BM_StepAndEncode(benchmark::State& state) {
  const RunConfig config = figure_eight();
  std::optional<Simulation> simulation(std::in_place, config);
  std::string text;
  text.reserve(2048);
  const double cpu_start = cpu_seconds();
  long frames = 0;
  for (auto _ : state) {
    std::optional<Frame> frame = simulation->step();
    if (!frame) {
      state.PauseTiming();
      simulation.emplace(config);
      state.ResumeTiming();
      continue;
    }
    text.clear();
    api::append_frame_json(text, *frame);
    benchmark::DoNotOptimize(text.data());
    ++frames;
  }
  state.counters["cpu_ns_per_frame"] =
      (cpu_seconds() - cpu_start) / static_cast<double>(frames) * 1e9;
}
BENCHMARK(BM_StepAndEncode);

}  // namespace
}  // namespace ddrive

int main(int argc, char** argv) {
  ddrive::server::configure_allocator();  // as ddrive-server's main() does
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
