// Streaming load client: N sessions at 1x with one WebSocket stream each, against a running
// ddrive-server on loopback. Reports frames lost, frame lateness percentiles, the server's
// memory per session and its CPU per frame (the recording writer thread's apart). Bounded in
// time; loopback only.
//
// Lateness of a frame = arrival - (t0 + step * dt), where t0 is the stream's earliest
// (arrival - step * dt): how far behind the best arrival on the stream's own 1x schedule it
// came, so a server that falls behind shows as growing lateness. Sessions are started with
// their phases spread over one period, as independently started sessions are.
#include <sys/resource.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using Clock = std::chrono::steady_clock;

namespace {

struct Options {
  unsigned short port = 8080;
  std::string token;
  int sessions = 100;
  double duration = 10.0;  // [s] of each session
  double dt = 0.05;        // [s]
  int server_pid = 0;
  double deadline = 0.0;  // [s], 0: duration + 30
  int threads = 2;
  // Fleet stream clients (/api/v1/stream) in this view ("map" or "full"); 0: none. Their
  // summaries' lateness against each one's tick time is reported as "fleet_lateness_ms", the
  // summaries dropped for them (gaps in the tick numbers) as "fleet_skipped".
  int fleet_clients = 0;
  std::string fleet_view = "map";
  bool dump = std::getenv("DDRIVE_LOAD_DUMP") != nullptr;  // every frame's lateness to stderr
};

// The server's recording writer thread's name (recording/run_recorder.cc).
const std::string kRecorderThread = "ddrive-record";

// utime + stime [s] of a /proc stat file (a process's, or a thread's) whose comm is `name`
// (any, when empty).
double stat_cpu_seconds(const std::string& file, const std::string& name = {}) {
  std::ifstream in(file);
  std::string text((std::istreambuf_iterator<char>(in)), {});
  const std::size_t open = text.find('(');
  const std::size_t close = text.rfind(')');
  if (open == std::string::npos || close == std::string::npos || close < open) return 0.0;
  if (!name.empty() && text.compare(open + 1, close - open - 1, name) != 0) return 0.0;
  std::istringstream fields(text.substr(close + 2));
  std::string field;
  double ticks = 0.0;
  for (int i = 3; i <= 15 && fields >> field; ++i) {
    if (i == 14 || i == 15) ticks += std::stod(field);
  }
  return ticks / static_cast<double>(sysconf(_SC_CLK_TCK));
}

// utime + stime of a process [s].
double cpu_seconds(int pid) {
  if (pid <= 0) return 0.0;
  return stat_cpu_seconds("/proc/" + std::to_string(pid) + "/stat");
}

// utime + stime [s] of a process's threads named `name` (the server's recording writer is
// "ddrive-record").
double thread_cpu_seconds(int pid, const std::string& name) {
  if (pid <= 0) return 0.0;
  double seconds = 0.0;
  std::error_code error;
  const std::filesystem::path tasks = "/proc/" + std::to_string(pid) + "/task";
  for (const auto& task : std::filesystem::directory_iterator(tasks, error)) {
    seconds += stat_cpu_seconds((task.path() / "stat").string(), name);
  }
  return seconds;
}

long rss_kib(int pid) {
  if (pid <= 0) return 0;
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("VmRSS:", 0) == 0) return std::strtol(line.c_str() + 6, nullptr, 10);
  }
  return 0;
}

// Creates sessions over one keep-alive connection.
std::vector<std::string> create_sessions(const Options& options) {
  asio::io_context io;
  beast::tcp_stream stream(io);
  stream.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), options.port));
  const std::string body = "{\"duration\":" + std::to_string(options.duration) +
                           ",\"dt\":" + std::to_string(options.dt) + "}";
  std::vector<std::string> ids;
  beast::flat_buffer buffer;
  for (int i = 0; i < options.sessions; ++i) {
    http::request<http::string_body> request{http::verb::post, "/api/v1/sessions", 11};
    request.set(http::field::host, "127.0.0.1:" + std::to_string(options.port));
    request.set(http::field::authorization, "Bearer " + options.token);
    request.set(http::field::content_type, "application/json");
    request.body() = body;
    request.prepare_payload();
    http::write(stream, request);
    http::response<http::string_body> response;
    http::read(stream, buffer, response);
    if (response.result_int() != 201) {
      std::fprintf(stderr, "create failed: %u %s\n", response.result_int(),
                   response.body().c_str());
      std::exit(1);
    }
    const std::string& text = response.body();
    const std::size_t at = text.find("\"id\":\"") + 6;
    ids.push_back(text.substr(at, text.find('"', at) - at));
  }
  return ids;
}

struct Totals {
  long frames = 0;
  long lost = 0;
  long out_of_order = 0;
  int finished = 0;
  int failed = 0;
  std::vector<double> lateness;  // [ms]
  std::string dump;              // with DDRIVE_LOAD_DUMP: "id step lateness[ms] arrival[s]" lines
};

class StreamClient : public std::enable_shared_from_this<StreamClient> {
 public:
  StreamClient(asio::io_context& io, const Options& options, std::string id, Totals& totals,
               Clock::time_point start_at)
      : ws_(asio::make_strand(io)),
        timer_(io),
        options_(options),
        id_(std::move(id)),
        totals_(totals),
        start_at_(start_at) {}

  void run() {
    beast::get_lowest_layer(ws_).expires_after(std::chrono::seconds(30));
    beast::get_lowest_layer(ws_).async_connect(
        tcp::endpoint(asio::ip::make_address("127.0.0.1"), options_.port),
        [self = shared_from_this()](beast::error_code ec) { self->on_connect(ec); });
  }

 private:
  void fail(const char* what, beast::error_code ec) {
    if (done_) return;
    done_ = true;
    ++totals_.failed;
    if (totals_.failed <= 5)
      std::fprintf(stderr, "stream %s: %s: %s\n", id_.c_str(), what, ec.message().c_str());
  }
  void on_connect(beast::error_code ec) {
    if (ec) return fail("connect", ec);
    beast::get_lowest_layer(ws_).expires_never();
    ws_.read_message_max(64 << 20);
    ws_.async_handshake(
        "127.0.0.1:" + std::to_string(options_.port),
        "/api/v1/sessions/" + id_ + "/stream?token=" + options_.token,
        [self = shared_from_this()](beast::error_code e) { self->on_handshake(e); });
  }
  void on_handshake(beast::error_code ec) {
    if (ec) return fail("handshake", ec);
    do_read();
    timer_.expires_at(start_at_);
    timer_.async_wait([self = shared_from_this()](beast::error_code) {
      // Back on the stream's strand for the write.
      asio::post(self->ws_.get_executor(), [self] {
        self->ws_.async_write(asio::buffer(self->start_message_),
                              [self](beast::error_code e, std::size_t) {
                                if (e) self->fail("start", e);
                              });
      });
    });
  }
  void do_read() {
    ws_.async_read(buffer_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      self->on_read(ec);
    });
  }
  void on_read(beast::error_code ec) {
    if (ec) return fail("read", ec);
    const auto now = Clock::now();
    const auto data = buffer_.cdata();
    const std::string_view text(static_cast<const char*>(data.data()), data.size());
    if (text.starts_with(R"({"type":"frame")")) {
      const std::size_t at = text.find("\"step\":");
      const long step = std::strtol(text.data() + at + 7, nullptr, 10);
      if (step != next_step_) {
        if (step > next_step_)
          totals_.lost += step - next_step_;
        else
          ++totals_.out_of_order;
      }
      next_step_ = step + 1;
      arrivals_.emplace_back(step, now);
      ++totals_.frames;
    } else if (text.starts_with(R"({"type":"state")") &&
               text.find(R"("state":"finished")") != std::string_view::npos) {
      finish();
      buffer_.consume(buffer_.size());
      return;
    }
    buffer_.consume(buffer_.size());
    do_read();
  }
  void finish() {
    done_ = true;
    ++totals_.finished;
    const double dt = options_.dt;
    double t0 = 1e300;
    for (const auto& [step, at] : arrivals_) {
      t0 = std::min(t0, std::chrono::duration<double>(at.time_since_epoch()).count() -
                            static_cast<double>(step) * dt);
    }
    for (const auto& [step, at] : arrivals_) {
      const double expected = t0 + static_cast<double>(step) * dt;
      const double late =
          (std::chrono::duration<double>(at.time_since_epoch()).count() - expected) * 1e3;
      totals_.lateness.push_back(late);
      if (options_.dump) {
        // Printed after the run: writing here would delay the streams still running.
        char line[96];
        std::snprintf(line, sizeof line, "%s %ld %.2f %.3f\n", id_.c_str(), step, late,
                      std::chrono::duration<double>(at.time_since_epoch()).count());
        totals_.dump += line;
      }
    }
    arrivals_.clear();
    arrivals_.shrink_to_fit();
    ws_.async_close(websocket::close_code::normal,
                    [self = shared_from_this()](beast::error_code) {});
  }

  websocket::stream<beast::tcp_stream> ws_;
  asio::steady_timer timer_;
  const Options& options_;
  std::string id_;
  Totals& totals_;
  Clock::time_point start_at_;
  beast::flat_buffer buffer_;
  const std::string start_message_ = R"({"type":"start","rate":1})";
  long next_step_ = 0;
  bool done_ = false;
  std::vector<std::pair<long, Clock::time_point>> arrivals_;
};

// A fleet stream client: each periodic summary's lateness, its arrival on the system clock
// less its tick's scheduled time (the server's "tick_time": tick k at tick 0's time + k * 200
// ms, on the clock this client reads, loopback being one machine), and the summaries the
// server dropped for it, a gap in the tick numbers, counted apart: a dropped summary has no
// lateness, and the next one is measured against its own tick, not shifted by a period.
class FleetClient : public std::enable_shared_from_this<FleetClient> {
 public:
  FleetClient(asio::io_context& io, const Options& options, Clock::time_point until)
      : ws_(asio::make_strand(io)), options_(options), until_(until) {}

  void run() {
    beast::get_lowest_layer(ws_).async_connect(
        tcp::endpoint(asio::ip::make_address("127.0.0.1"), options_.port),
        [self = shared_from_this()](beast::error_code ec) {
          if (ec) return;
          beast::get_lowest_layer(self->ws_).expires_never();
          self->ws_.read_message_max(256 << 20);
          self->ws_.async_handshake(
              "127.0.0.1:" + std::to_string(self->options_.port),
              "/api/v1/stream?view=" + self->options_.fleet_view + "&token=" + self->options_.token,
              [self](beast::error_code e) {
                if (!e) self->do_read();
              });
        });
  }
  // Lateness of every summary [ms], after the run.
  const std::vector<double>& lateness() const { return lateness_; }
  // Ticks scheduled at least 1 s before `end` [ms since the Unix epoch] that it was never sent
  // (neither received nor skipped): summaries a stalled tick never made, or a stalled write
  // never sent, by the time the streams ended.
  long overdue(double end) const {
    if (last_tick_ < 0) return 0;
    const auto due = static_cast<std::int64_t>(
        std::floor((end - 1000.0 - static_cast<double>(epoch_)) / static_cast<double>(kPeriod)));
    return static_cast<long>(std::max<std::int64_t>(0, due - last_tick_));
  }
  // When its first message came (Clock::time_point{} before).
  Clock::time_point joined() const { return joined_; }
  // Summaries dropped for this client: ticks missing between two it was sent.
  long skipped() const { return skipped_; }
  // Summaries whose time was not tick 0's time + tick * 200 ms (the first message's tick 0's
  // time): 0 from a server that keeps its schedule.
  long off_schedule() const { return off_schedule_; }

 private:
  static constexpr std::int64_t kPeriod = 200;  // [ms]
  // The integer after "name": in the head of `text` (the tick comes right after the type).
  static std::int64_t field(std::string_view text, std::string_view name) {
    const std::size_t at = text.substr(0, 128).find(name);
    if (at == std::string_view::npos) return -1;
    return std::strtoll(text.data() + at + name.size(), nullptr, 10);
  }
  void do_read() {
    ws_.async_read(buffer_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) return;
      const auto now = Clock::now();
      const double arrival =  // [ms since the Unix epoch]
          std::chrono::duration<double, std::milli>(
              std::chrono::system_clock::now().time_since_epoch())
              .count();
      const auto data = self->buffer_.cdata();
      const std::string_view text(static_cast<const char*>(data.data()), data.size());
      if (text.starts_with(R"({"type":"fleet)")) {
        if (self->last_tick_ < 0) self->joined_ = now;
        self->on_summary(text, arrival);
      }
      self->buffer_.consume(self->buffer_.size());
      if (now < self->until_) {
        self->do_read();
      } else {
        self->ws_.async_close(websocket::close_code::normal, [self](beast::error_code) {});
      }
    });
  }
  void on_summary(std::string_view text, double arrival) {
    const std::int64_t tick = field(text, "\"tick\":");
    const std::int64_t time = field(text, "\"tick_time\":");
    if (tick < 0 || time < 0) {
      std::fprintf(stderr, "a fleet summary without its tick: %.80s\n", text.data());
      std::exit(1);
    }
    // The first message comes on connect with the latest tick, off the schedule: it only sets
    // where the count starts and tick 0's time.
    if (last_tick_ < 0) {
      epoch_ = time - tick * kPeriod;
    } else {
      if (tick > last_tick_ + 1) skipped_ += tick - last_tick_ - 1;
      if (time != epoch_ + tick * kPeriod) ++off_schedule_;
      lateness_.push_back(arrival - static_cast<double>(time));
    }
    last_tick_ = tick;
  }

  websocket::stream<beast::tcp_stream> ws_;
  const Options& options_;
  Clock::time_point until_;
  beast::flat_buffer buffer_;
  std::int64_t last_tick_ = -1;  // -1 before the first message
  Clock::time_point joined_;
  std::int64_t epoch_ = 0;  // [ms since the Unix epoch] tick 0's time
  long skipped_ = 0;
  long off_schedule_ = 0;
  std::vector<double> lateness_;  // [ms]
};

double percentile(std::vector<double>& values, double p) {
  if (values.empty()) return 0.0;
  const std::size_t k =
      std::min(values.size() - 1, static_cast<std::size_t>(p * static_cast<double>(values.size())));
  std::nth_element(values.begin(), values.begin() + static_cast<long>(k), values.end());
  return values[k];
}

// The flags into `options`; false on --help or a bad flag, with the exit code CLI11 gives it.
bool parse_options(int argc, char** argv, Options& options, int& exit_code) {
  CLI::App app{"ddrive streaming load client (loopback only)"};
  app.add_option("--port", options.port)->required();
  app.add_option("--token", options.token)->required();
  app.add_option("--sessions", options.sessions)->capture_default_str();
  app.add_option("--duration", options.duration, "Each session's run [s]")->capture_default_str();
  app.add_option("--dt", options.dt)->capture_default_str();
  app.add_option("--server-pid", options.server_pid, "For the server's memory");
  app.add_option("--deadline", options.deadline, "Give up after this many seconds");
  app.add_option("--threads", options.threads, "Client threads (one io_context each)")
      ->capture_default_str();
  app.add_option("--fleet-clients", options.fleet_clients, "Fleet stream clients")
      ->capture_default_str();
  app.add_option("--fleet-view", options.fleet_view, "Their view: map or full")
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    exit_code = app.exit(e);
    return false;
  }
  return true;
}

// As many open files as the hard limit allows: a socket per stream.
void raise_file_limit() {
  rlimit limit{};
  getrlimit(RLIMIT_NOFILE, &limit);
  limit.rlim_cur = limit.rlim_max;
  setrlimit(RLIMIT_NOFILE, &limit);
}

// The server's resident set [KiB]: before the sessions, once they are created, and the
// largest sampled while they stream.
struct Memory {
  long base = 0;
  long created = 0;
  long peak = 0;
};

// What the streams and the fleet clients saw, once every thread has ended.
struct StreamsResult {
  Totals totals;                   // of every stream
  std::vector<double> fleet_late;  // [ms], every fleet summary's lateness
  long fleet_skipped = 0;          // summaries dropped for the fleet clients
  long fleet_off_schedule = 0;     // summaries not at their tick's time
  long fleet_overdue = 0;          // ticks due by the streams' end, never sent
  double fleet_joined = 0.0;  // [s] after the first start, the last fleet client's first message
  bool fleet = false;         // there were fleet clients
  long rss_peak = 0;          // [KiB]
  double server_cpu = 0.0;    // [s] while streaming
  double recorder_cpu = 0.0;  // [s] of that, the recording writer thread's
};

// Streams every session at 1x over `options.threads` client threads, the fleet clients on a
// thread of their own, until the last stream ends or the deadline.
StreamsResult stream(const Options& options, const std::vector<std::string>& ids) {
  StreamsResult result;
  const double cpu_before = cpu_seconds(options.server_pid);
  const double recorder_before = thread_cpu_seconds(options.server_pid, kRecorderThread);
  const int threads = std::max(1, options.threads);
  std::vector<std::unique_ptr<asio::io_context>> contexts;
  std::vector<Totals> per_thread(static_cast<std::size_t>(threads));
  for (int i = 0; i < threads; ++i) contexts.push_back(std::make_unique<asio::io_context>(1));
  // Connect everything first, start them over the next period with spread phases.
  const auto first_start = Clock::now() + std::chrono::milliseconds(500 + options.sessions / 2);
  const auto period = std::chrono::duration<double>(options.dt);
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const auto phase = std::chrono::duration_cast<Clock::duration>(
        period * (static_cast<double>(i) / static_cast<double>(ids.size())));
    const std::size_t t = i % static_cast<std::size_t>(threads);
    std::make_shared<StreamClient>(*contexts[t], options, ids[i], per_thread[t],
                                   first_start + phase)
        ->run();
  }
  // The fleet clients watch from the first start to the last frame, on a thread of their own:
  // reading a summary of every session does not delay the frames' reads, which would count as
  // the server's lateness. Their context is declared first so that it outlives them (a client
  // destroyed after its context touched freed memory at exit, and the report was lost).
  asio::io_context fleet_context(1);
  std::vector<std::shared_ptr<FleetClient>> fleet;
  // To the last frame, not its schedule: on a server that runs late the frames go on after
  // it, and so do the summaries measured beside them. The context stops once the streams end.
  const auto fleet_until = Clock::time_point::max();
  for (int i = 0; i < options.fleet_clients; ++i) {
    fleet.push_back(std::make_shared<FleetClient>(fleet_context, options, fleet_until));
    fleet.back()->run();
  }
  std::thread fleet_thread([&] {
    fleet_context.run_for(std::chrono::seconds(static_cast<long>(options.duration) + 30));
  });
  asio::steady_timer sampler(*contexts[0]);
  std::function<void()> sample = [&] {
    result.rss_peak = std::max(result.rss_peak, rss_kib(options.server_pid));
    int done = 0;
    for (const Totals& t : per_thread) done += t.finished + t.failed;  // racy reads: a hint only
    if (done >= options.sessions) return;
    sampler.expires_after(std::chrono::milliseconds(500));
    sampler.async_wait([&](beast::error_code) { sample(); });
  };
  sample();
  const double deadline = options.deadline > 0 ? options.deadline : options.duration + 30.0;
  const auto budget =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(deadline));
  std::vector<std::thread> pool;
  for (int i = 0; i < threads; ++i) {
    pool.emplace_back([&, i] { contexts[static_cast<std::size_t>(i)]->run_for(budget); });
  }
  for (auto& thread : pool) thread.join();
  const double streams_end =  // [ms since the Unix epoch]
      std::chrono::duration<double, std::milli>(std::chrono::system_clock::now().time_since_epoch())
          .count();
  fleet_context.stop();
  fleet_thread.join();
  for (Totals& t : per_thread) {
    result.totals.frames += t.frames;
    result.totals.lost += t.lost;
    result.totals.out_of_order += t.out_of_order;
    result.totals.finished += t.finished;
    result.totals.failed += t.failed;
    result.totals.lateness.insert(result.totals.lateness.end(), t.lateness.begin(),
                                  t.lateness.end());
    std::fputs(t.dump.c_str(), stderr);
  }
  result.server_cpu = cpu_seconds(options.server_pid) - cpu_before;
  result.recorder_cpu = thread_cpu_seconds(options.server_pid, kRecorderThread) - recorder_before;
  for (const auto& client : fleet) {
    const std::vector<double>& l = client->lateness();
    result.fleet_late.insert(result.fleet_late.end(), l.begin(), l.end());
    result.fleet_skipped += client->skipped();
    result.fleet_off_schedule += client->off_schedule();
    result.fleet_overdue += client->overdue(streams_end);
    result.fleet_joined = std::max(
        result.fleet_joined, std::chrono::duration<double>(client->joined() - first_start).count());
  }
  result.fleet = !fleet.empty();
  return result;
}

// The report, one line of JSON on stdout; the exit code: 0 when every session finished with
// every frame, else 2.
int report(const Options& options, StreamsResult& result, double create_seconds,
           const Memory& rss) {
  const Totals& totals = result.totals;
  const long expected_per_session = std::lround(options.duration / options.dt);
  const long expected = expected_per_session * options.sessions;
  const long missing = expected - totals.frames;
  std::vector<double>& late = result.totals.lateness;
  const double p50 = percentile(late, 0.50);
  const double p99 = percentile(late, 0.99);
  const double p999 = percentile(late, 0.999);
  const double worst = late.empty() ? 0.0 : *std::max_element(late.begin(), late.end());
  std::vector<double>& fleet_late = result.fleet_late;
  char fleet_json[256] = "";
  if (result.fleet) {
    const double fleet_max =
        fleet_late.empty() ? 0.0 : *std::max_element(fleet_late.begin(), fleet_late.end());
    std::snprintf(fleet_json, sizeof fleet_json,
                  ",\"fleet_summaries\":%zu,\"fleet_skipped\":%ld,\"fleet_overdue\":%ld,"
                  "\"fleet_off_schedule\":%ld,"
                  "\"fleet_joined_s\":%.2f,\"fleet_lateness_ms\":{\"p50\":%.2f,\"p99\":%.2f,"
                  "\"max\":%.2f}",
                  fleet_late.size(), result.fleet_skipped, result.fleet_overdue,
                  result.fleet_off_schedule, result.fleet_joined, percentile(fleet_late, 0.5),
                  percentile(fleet_late, 0.99), fleet_max);
  }
  const double server_cpu = result.server_cpu;
  std::printf(
      "{\"sessions\":%d,\"finished\":%d,\"failed\":%d,\"frames\":%ld,\"expected\":%ld,"
      "\"lost\":%ld,\"missing\":%ld,\"out_of_order\":%ld,\"lateness_ms\":{\"p50\":%.2f,"
      "\"p99\":%.2f,\"p999\":%.2f,\"max\":%.2f},\"create_seconds\":%.3f,"
      "\"server_rss_kib\":{\"base\":%ld,\"created\":%ld,\"peak\":%ld},"
      "\"rss_per_session_kib\":%.1f,\"server_cpu_s\":%.2f,\"server_cpu_us_per_frame\":%.2f,"
      "\"recorder_cpu_us_per_frame\":%.2f%s}\n",
      options.sessions, totals.finished, totals.failed, totals.frames, expected, totals.lost,
      missing, totals.out_of_order, p50, p99, p999, worst, create_seconds, rss.base, rss.created,
      rss.peak,
      options.sessions > 0 ? static_cast<double>(rss.peak - rss.base) / options.sessions : 0.0,
      server_cpu, totals.frames > 0 ? server_cpu * 1e6 / static_cast<double>(totals.frames) : 0.0,
      totals.frames > 0 ? result.recorder_cpu * 1e6 / static_cast<double>(totals.frames) : 0.0,
      fleet_json);
  std::fflush(stdout);  // the report reaches a pipe whatever happens after
  const bool ok = totals.finished == options.sessions && missing == 0 && totals.lost == 0;
  return ok ? 0 : 2;
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  if (int exit_code = 0; !parse_options(argc, argv, options, exit_code)) return exit_code;
  raise_file_limit();

  Memory rss;
  rss.base = rss_kib(options.server_pid);
  const auto created_at = Clock::now();
  const std::vector<std::string> ids = create_sessions(options);
  const double create_seconds = std::chrono::duration<double>(Clock::now() - created_at).count();
  rss.created = rss_kib(options.server_pid);

  StreamsResult result = stream(options, ids);
  rss.peak = result.rss_peak;
  return report(options, result, create_seconds, rss);
}
