// Looping stream client for the soak (tests/soak/soak.mjs): N simulated sessions at 1x, each
// with one WebSocket stream, each looping (start, end, reset, start) until told to stop, through
// the server's kills and restarts (a stream that fails gives up its session and creates
// another). Native and on threads of its own, so that the lateness it measures is the
// server's, not a busy harness's.
//
// Lateness of a frame = arrival - (t0 + step * dt), t0 the earliest (arrival - step * dt) of
// its stretch (the frames of one run, from its start to its end: a stream that closes, a
// reset or a software stop ends a stretch), as in stream_load.cc.
//
// Standard input, one command a line: `window-open` (the server is being killed: frames from
// now on are counted apart, as the restart window's), `window-close`, `stop` (or the end of
// input: close the streams, delete the sessions, report). Standard output: `end ID STATE T_MS`
// when a run ends (T_MS on CLOCK_MONOTONIC, the clock of the harness and of ddrive-robot
// --trace), and last `report {JSON}`. The report's `late_seconds` says when the late frames
// (over kLateMs, the soak's criterion) arrived: [second on CLOCK_MONOTONIC, frames, max ms].
#include <sys/resource.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <functional>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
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
  int threads = 2;
};

double now_ms() {
  return std::chrono::duration<double, std::milli>(Clock::now().time_since_epoch()).count();
}

// Lateness in 0.1 ms bins up to 2 s (the last bin holds the rest), with the exact maximum.
struct Histogram {
  static constexpr double kBin = 0.1;  // [ms]
  std::vector<long> bins = std::vector<long>(20001, 0);
  long count = 0;
  double max = 0.0;  // [ms]

  void add(double late) {
    const double bin = std::clamp(late / kBin, 0.0, static_cast<double>(bins.size() - 1));
    ++bins[static_cast<std::size_t>(std::lround(bin))];
    ++count;
    max = std::max(max, late);
  }
  void merge(const Histogram& other) {
    for (std::size_t i = 0; i < bins.size(); ++i) bins[i] += other.bins[i];
    count += other.count;
    max = std::max(max, other.max);
  }
  double percentile(double p) const {
    long seen = 0;
    const double want = p * static_cast<double>(count);
    for (std::size_t i = 0; i < bins.size(); ++i) {
      seen += bins[i];
      if (seen > 0 && static_cast<double>(seen) >= want) return static_cast<double>(i) * kBin;
    }
    return 0.0;
  }
  std::string json() const {
    char out[160];
    std::snprintf(out, sizeof out, R"({"p50":%.1f,"p99":%.1f,"p999":%.1f,"max":%.1f})",
                  percentile(0.5), percentile(0.99), percentile(0.999), max);
    return out;
  }
};

constexpr double kLateMs = 20.0;  // [ms] the soak's criterion for a healthy stream's p99

// Frames later than kLateMs by the second they arrived in (CLOCK_MONOTONIC).
struct LateSecond {
  long frames = 0;
  double max = 0.0;  // [ms]
};

// One thread's figures (each client adds to its own thread's).
struct Totals {
  Histogram healthy;  // frames outside the restart windows
  Histogram window;   // frames that arrived in one
  long lost = 0;      // outside the restart windows
  long window_lost = 0;
  long stretches = 0;
  long runs_ended = 0;
  long streams_opened = 0;
  long stream_failures = 0;
  long create_failures = 0;
  std::vector<std::string> lost_examples;
  std::map<long, LateSecond> late_seconds;  // outside the restart windows
};

std::atomic<bool> in_window{false};
std::atomic<bool> stopping{false};
std::mutex output_mutex;

void print_line(const std::string& line) {
  std::lock_guard lock(output_mutex);
  std::fputs(line.c_str(), stdout);
  std::fputc('\n', stdout);
  std::fflush(stdout);
}

// Blocking REST calls on one keep-alive connection, on a thread of their own: each answer goes
// back to the caller's context. A failed connection is opened again for the next call.
class RestThread {
 public:
  using Done = std::function<void(int status, std::string body)>;

  explicit RestThread(const Options& options) : options_(options), thread_([this] { run(); }) {}
  ~RestThread() {
    {
      std::lock_guard lock(mutex_);
      done_ = true;
    }
    wake_.notify_all();
    thread_.join();
  }
  void call(http::verb verb, std::string target, std::string body, Done done) {
    {
      std::lock_guard lock(mutex_);
      queue_.push_back({verb, std::move(target), std::move(body), std::move(done)});
    }
    wake_.notify_one();
  }
  // Waits until every call queued so far has been answered, at most `limit`.
  void drain(std::chrono::milliseconds limit) {
    std::unique_lock lock(mutex_);
    idle_.wait_for(lock, limit, [this] { return queue_.empty() && !busy_; });
  }

 private:
  struct Call {
    http::verb verb;
    std::string target;
    std::string body;
    Done done;
  };
  void run() {
    asio::io_context io;
    std::optional<beast::tcp_stream> stream;
    beast::flat_buffer buffer;
    std::unique_lock lock(mutex_);
    while (true) {
      wake_.wait(lock, [this] { return done_ || !queue_.empty(); });
      if (queue_.empty()) break;
      Call call = std::move(queue_.front());
      queue_.pop_front();
      busy_ = true;
      lock.unlock();
      int status = 0;
      std::string body;
      try {
        if (!stream) {
          stream.emplace(io);
          stream->expires_after(std::chrono::seconds(5));
          stream->connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), options_.port));
          buffer.clear();
        }
        http::request<http::string_body> request{call.verb, call.target, 11};
        request.set(http::field::host, "127.0.0.1:" + std::to_string(options_.port));
        request.set(http::field::authorization, "Bearer " + options_.token);
        if (!call.body.empty()) {
          request.set(http::field::content_type, "application/json");
          request.body() = call.body;
        }
        request.prepare_payload();
        stream->expires_after(std::chrono::seconds(10));
        http::write(*stream, request);
        http::response<http::string_body> response;
        http::read(*stream, buffer, response);
        status = static_cast<int>(response.result_int());
        body = std::move(response.body());
        if (!response.keep_alive()) stream.reset();
      } catch (const std::exception&) {
        stream.reset();  // refused (the server is down) or cut: a new connection next time
      }
      if (call.done) call.done(status, std::move(body));
      lock.lock();
      busy_ = false;
      if (queue_.empty()) idle_.notify_all();
    }
  }

  const Options& options_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable idle_;
  std::deque<Call> queue_;
  bool busy_ = false;
  bool done_ = false;
  std::thread thread_;  // last: started once the rest is ready
};

// The value of "key":"..." in a message, from `from` on.
std::string_view string_field(std::string_view text, std::string_view key, std::size_t from = 0) {
  const std::string pattern = "\"" + std::string(key) + "\":\"";
  const std::size_t at = text.find(pattern, from);
  if (at == std::string_view::npos) return {};
  const std::size_t begin = at + pattern.size();
  const std::size_t end = text.find('"', begin);
  return end == std::string_view::npos ? std::string_view{} : text.substr(begin, end - begin);
}

// One looping session and its stream; all its handlers run on its context's one thread.
class LoopClient : public std::enable_shared_from_this<LoopClient> {
 public:
  LoopClient(asio::io_context& io, RestThread& rest, const Options& options, int index,
             Totals& totals)
      : io_(io), timer_(io), rest_(rest), options_(options), index_(index), totals_(totals) {}

  // Creates the session; the first start comes `phase` later, spreading the sessions' steps.
  void run(Clock::duration phase) {
    first_start_ = phase;
    create();
  }
  void stop() {
    timer_.cancel();
    end_stretch();
    if (ws_) ws_->async_close(websocket::close_code::normal, [ws = ws_](beast::error_code) {});
  }
  const std::string& session() const { return id_; }

 private:
  // The config of the node harness's simulated sessions: 10-18 s, every third with motor lag.
  std::string config() const {
    std::string body = "{\"duration\":" + std::to_string(10 + (index_ % 5) * 2);
    if (index_ % 3 == 0) {
      body += ",\"plant\":{\"motor_lag\":0.05,\"seed\":" + std::to_string(index_) + "}";
    }
    return body + "}";
  }
  void later(int ms, void (LoopClient::*what)()) {
    timer_.expires_after(std::chrono::milliseconds(ms));
    timer_.async_wait([self = shared_from_this(), what](beast::error_code ec) {
      if (!ec && !stopping) ((*self).*what)();
    });
  }
  void create() {
    if (stopping) return;
    rest_.call(http::verb::post, "/api/v1/sessions", config(),
               [self = shared_from_this()](int status, std::string body) {
                 asio::post(self->io_, [self, status, body = std::move(body)] {
                   self->on_created(status, body);
                 });
               });
  }
  void on_created(int status, const std::string& body) {
    if (stopping) return;
    const std::string_view id = string_field(body, "id");
    if (status != 201 || id.empty()) {
      ++totals_.create_failures;
      return later(300, &LoopClient::create);
    }
    id_ = std::string(id);
    buffer_.clear();
    ws_ = std::make_shared<Ws>(io_);
    beast::get_lowest_layer(*ws_).expires_after(std::chrono::seconds(10));
    beast::get_lowest_layer(*ws_).async_connect(
        tcp::endpoint(asio::ip::make_address("127.0.0.1"), options_.port),
        [self = shared_from_this(), ws = ws_](beast::error_code ec) { self->on_connect(ec); });
  }
  void on_connect(beast::error_code ec) {
    if (ec) return fail();
    ws_->read_message_max(64 << 20);
    ws_->async_handshake("127.0.0.1:" + std::to_string(options_.port),
                         "/api/v1/sessions/" + id_ + "/stream?token=" + options_.token,
                         [self = shared_from_this(), ws = ws_](beast::error_code e) {
                           if (e) return self->fail();
                           beast::get_lowest_layer(*self->ws_).expires_never();
                           ++self->totals_.streams_opened;
                           self->do_read();
                         });
  }
  // The stream failed or closed: its session (gone with a killed server, or left alive) is
  // deleted, and another one created. The stream itself lives on in the handlers still
  // pending on it.
  void fail() {
    end_stretch();
    if (stopping) return;
    ws_.reset();
    ++totals_.stream_failures;
    if (!id_.empty()) rest_.call(http::verb::delete_, "/api/v1/sessions/" + id_, "", {});
    id_.clear();
    later(300, &LoopClient::create);
  }
  void send(const char* message) {
    if (!ws_ || stopping) return;
    last_command_ = message;
    ws_->async_write(asio::buffer(std::string_view(message)),
                     [ws = ws_](beast::error_code, std::size_t) {});
  }
  void send_start() { send(R"({"type":"start","rate":1})"); }
  void resend() {
    if (*last_command_ != '\0') send(last_command_);
  }
  void do_read() {
    ws_->async_read(buffer_, [self = shared_from_this(), ws = ws_](
                                 beast::error_code ec, std::size_t) { self->on_read(ec); });
  }
  void on_read(beast::error_code ec) {
    if (ec) return fail();
    const double at = now_ms();
    const auto data = buffer_.cdata();
    const std::string_view text(static_cast<const char*>(data.data()), data.size());
    if (text.starts_with(R"({"type":"frame")")) {
      const std::size_t key = text.find("\"step\":");
      if (stretch_ && key != std::string_view::npos) {
        const long step = std::strtol(text.data() + key + 7, nullptr, 10);
        if (step > next_step_) {
          (in_window ? totals_.window_lost : totals_.lost) += step - next_step_;
          if (!in_window && totals_.lost_examples.size() < 10) {
            totals_.lost_examples.push_back(id_ + " " + std::to_string(step - next_step_));
          }
        }
        next_step_ = step + 1;
        arrivals_.push_back({static_cast<double>(step), at, in_window.load()});
      }
    } else if (text.starts_with(R"({"type":"hello")")) {
      // The first message, and again after a reset: a new stretch from the frames it holds.
      end_stretch();
      stretch_ = true;
      const std::size_t frames = text.find("\"frames\":[");
      const std::size_t last = text.rfind("\"step\":");
      next_step_ = frames != std::string_view::npos && text.substr(frames + 10, 1) != "]" &&
                           last != std::string_view::npos && last > frames
                       ? std::strtol(text.data() + last + 7, nullptr, 10) + 1
                       : 0;
      if (first_start_) {
        const int ms = static_cast<int>(
            std::chrono::duration_cast<std::chrono::milliseconds>(*first_start_).count());
        first_start_.reset();
        later(ms, &LoopClient::send_start);
      } else {
        send_start();
      }
    } else if (text.starts_with(R"({"type":"state")")) {
      const std::string_view state = string_field(text, "state", 14);
      if (state == "finished" || state == "stopped" || state == "faulted") {
        end_stretch();
        ++totals_.runs_ended;
        char line[160];
        std::snprintf(line, sizeof line, "end %s %.*s %.1f", id_.c_str(),
                      static_cast<int>(state.size()), state.data(), at);
        print_line(line);
        send(R"({"type":"reset"})");
      }
    } else if (text.starts_with(R"({"type":"error")")) {
      // Refused: a start while the software stop is engaged. Again a little later.
      later(200, &LoopClient::resend);
    }
    buffer_.consume(buffer_.size());
    do_read();
  }
  void end_stretch() {
    if (!stretch_) return;
    stretch_ = false;
    if (arrivals_.empty()) return;
    constexpr double kDt = 50.0;  // [ms] the sessions' default step
    double t0 = 1e300;
    for (const Arrival& a : arrivals_) t0 = std::min(t0, a.at - a.step * kDt);
    for (const Arrival& a : arrivals_) {
      const double late = a.at - (t0 + a.step * kDt);
      (a.in_window ? totals_.window : totals_.healthy).add(late);
      if (!a.in_window && late > kLateMs) {
        LateSecond& second = totals_.late_seconds[static_cast<long>(std::floor(a.at / 1000.0))];
        ++second.frames;
        second.max = std::max(second.max, late);
      }
    }
    ++totals_.stretches;
    arrivals_.clear();
  }

  struct Arrival {
    double step;
    double at;  // [ms]
    bool in_window;
  };
  asio::io_context& io_;
  asio::steady_timer timer_;
  RestThread& rest_;
  const Options& options_;
  const int index_;
  Totals& totals_;
  using Ws = websocket::stream<beast::tcp_stream>;
  std::shared_ptr<Ws> ws_;
  beast::flat_buffer buffer_;
  std::string id_;
  std::optional<Clock::duration> first_start_;
  const char* last_command_ = "";
  bool stretch_ = false;
  long next_step_ = 0;
  std::vector<Arrival> arrivals_;
};

void add_options(CLI::App& app, Options& options) {
  app.add_option("--port", options.port)->required();
  app.add_option("--token", options.token)->required();
  app.add_option("--sessions", options.sessions)->capture_default_str();
  app.add_option("--threads", options.threads, "Client threads (one io_context each)")
      ->capture_default_str();
}

// One descriptor a stream, and the REST calls beside them.
void raise_file_limit() {
  rlimit limit{};
  getrlimit(RLIMIT_NOFILE, &limit);
  limit.rlim_cur = limit.rlim_max;
  setrlimit(RLIMIT_NOFILE, &limit);
}

// The threads' totals as one.
Totals merged(const std::vector<Totals>& per_thread) {
  Totals all;
  for (const Totals& t : per_thread) {
    all.healthy.merge(t.healthy);
    all.window.merge(t.window);
    all.lost += t.lost;
    all.window_lost += t.window_lost;
    all.stretches += t.stretches;
    all.runs_ended += t.runs_ended;
    all.streams_opened += t.streams_opened;
    all.stream_failures += t.stream_failures;
    all.create_failures += t.create_failures;
    for (const std::string& e : t.lost_examples) {
      if (all.lost_examples.size() < 10) all.lost_examples.push_back(e);
    }
    for (const auto& [second, late] : t.late_seconds) {
      LateSecond& into = all.late_seconds[second];
      into.frames += late.frames;
      into.max = std::max(into.max, late.max);
    }
  }
  return all;
}

// The report line soak.mjs reads.
void print_report(const Options& options, const Totals& all) {
  std::string examples;
  for (const std::string& e : all.lost_examples) {
    examples += (examples.empty() ? "\"" : ",\"") + e + "\"";
  }
  char head[512];
  std::snprintf(head, sizeof head,
                "report {\"sessions\":%d,\"frames\":%ld,\"lost\":%ld,\"stretches\":%ld,"
                "\"runs_ended\":%ld,\"streams_opened\":%ld,\"stream_failures\":%ld,"
                "\"create_failures\":%ld,\"lateness_ms\":",
                options.sessions, all.healthy.count, all.lost, all.stretches, all.runs_ended,
                all.streams_opened, all.stream_failures, all.create_failures);
  std::string late;
  for (const auto& [second, l] : all.late_seconds) {
    char entry[64];
    std::snprintf(entry, sizeof entry, "%s[%ld,%ld,%.1f]", late.empty() ? "" : ",", second,
                  l.frames, l.max);
    late += entry;
  }
  print_line(std::string(head) + all.healthy.json() + ",\"lost_examples\":[" + examples +
             "],\"restart_windows\":{\"frames\":" + std::to_string(all.window.count) +
             ",\"lost\":" + std::to_string(all.window_lost) +
             ",\"lateness_ms\":" + all.window.json() + "},\"late_seconds\":[" + late + "]}");
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  CLI::App app{"ddrive looping stream client for the soak (loopback only)"};
  add_options(app, options);
  CLI11_PARSE(app, argc, argv);
  raise_file_limit();

  const auto threads = static_cast<std::size_t>(std::max(1, options.threads));
  std::vector<std::unique_ptr<asio::io_context>> contexts;
  std::vector<Totals> per_thread(threads);
  std::vector<std::shared_ptr<LoopClient>> clients;
  std::vector<asio::executor_work_guard<asio::io_context::executor_type>> guards;
  RestThread rest(options);
  for (std::size_t i = 0; i < threads; ++i) {
    contexts.push_back(std::make_unique<asio::io_context>(1));
    guards.push_back(asio::make_work_guard(*contexts.back()));
  }
  // The first starts spread over one 50 ms period, half a second from now.
  for (int i = 0; i < options.sessions; ++i) {
    const std::size_t t = static_cast<std::size_t>(i) % threads;
    clients.push_back(std::make_shared<LoopClient>(*contexts[t], rest, options, i, per_thread[t]));
    const auto phase = std::chrono::milliseconds(500) +
                       std::chrono::microseconds(50000L * i / std::max(1, options.sessions));
    asio::post(*contexts[t], [client = clients.back(), phase] { client->run(phase); });
  }
  std::vector<std::thread> pool;
  for (std::size_t i = 0; i < threads; ++i) pool.emplace_back([&, i] { contexts[i]->run(); });

  for (std::string line; std::getline(std::cin, line);) {
    if (line == "window-open") in_window = true;
    if (line == "window-close") in_window = false;
    if (line == "stop") break;
  }
  stopping = true;
  for (std::size_t i = 0; i < clients.size(); ++i) {
    asio::post(*contexts[i % threads], [client = clients[i]] { client->stop(); });
  }
  guards.clear();  // the contexts end once the closes are done
  for (std::size_t i = 0; i < threads; ++i) {
    asio::post(*contexts[i], [&, i] {
      // A close that does not complete (the server gone) is not waited for past 3 s.
      auto timer = std::make_shared<asio::steady_timer>(*contexts[i], std::chrono::seconds(3));
      timer->async_wait([&, i, timer](beast::error_code) { contexts[i]->stop(); });
    });
  }
  for (auto& thread : pool) thread.join();
  for (const auto& client : clients) {
    if (!client->session().empty()) {
      rest.call(http::verb::delete_, "/api/v1/sessions/" + client->session(), "", {});
    }
  }
  rest.drain(std::chrono::seconds(10));

  print_report(options, merged(per_thread));
  return 0;
}
