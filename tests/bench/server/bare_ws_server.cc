// The bare Beast WebSocket baseline for the streaming benchmark: what ddrive-server's streams
// would cost if a frame were nothing but its bytes. It answers the load client as the real
// server does (POST /api/v1/sessions gives an id; a WebSocket on any path gets a hello, then,
// after {"type":"start"}, one frame message every dt with the step counting up, then a
// finished state message) and does nothing else: no control step, no history, no per-frame
// allocation, every connection's handlers on one thread (one io_context per thread, as
// ddrive-server's pool), a write queue with one write in flight. The frame is a real one
// recorded from ddrive-server (the same size), with only the step rewritten.
//
//   ddrive-bare-ws-server [--port N] [--threads N] [--frame FILE]
// prints "bare-ws-server listening on port N" once it accepts.
#include <sys/resource.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <charconv>
#include <chrono>
#include <cstdio>
#include <deque>
#include <fstream>
#include <iterator>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "ddrive/allocator/allocator.h"

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using Clock = std::chrono::steady_clock;

namespace {

// A figure-8 frame as ddrive-server streams it (step 37, 486 bytes); the step is rewritten.
constexpr std::string_view kRecordedFrame =
    R"({"type":"frame","frame":{"step":37,"t":1.85,"x":0.9537401931408926,"y":0.26158862236574416,)"
    R"("theta":-0.47406022391044116,"x_ref":0.9612168886697235,"y_ref":0.26480828018903016,)"
    R"("theta_ref":-0.4769519539493357,"error":0.008151234599180045,"v":0.2765620813113066,)"
    R"("omega":-0.6024232002019367,"omega_left":9.062744596604396,"omega_right":4.34817733690578,)"
    R"("cmd_left":105,"cmd_right":50,"saturated":false,"waypoint":-1,"k":[[0.8904787516102733,)"
    R"(-0.4550839810004468,0],[0.23119823133416018,0.4523895426193609,1.6937289066612233]],)"
    R"("spectral_radius":0.9538010521908587,"measured_left":9.227839017447524,)"
    R"("measured_right":4.174839318367612,"tau":1.85}})";
constexpr std::string_view kStepKey = R"("step":)";
// Deadlines on the same 2 ms grid as ddrive-server's session timers.
constexpr std::chrono::milliseconds kTimerGrid{2};

struct Run {
  double duration = 10.0;  // [s]
  double dt = 0.05;        // [s]
};

struct Shared {
  std::string frame_head;  // the frame up to and with "step":
  std::string frame_tail;  // after the step's digits
  std::mutex mutex;
  std::unordered_map<std::string, Run> runs;
  std::atomic<long> next_id{0};
};

double number_after(std::string_view text, std::string_view key, double fallback) {
  const std::size_t at = text.find(key);
  if (at == std::string_view::npos) return fallback;
  double value = fallback;
  const char* begin = text.data() + at + key.size();
  std::from_chars(begin, text.data() + text.size(), value);
  return value;
}

class StreamSession : public std::enable_shared_from_this<StreamSession> {
 public:
  StreamSession(tcp::socket socket, Shared& shared, Run run)
      : ws_(std::move(socket)), timer_(ws_.get_executor()), shared_(shared), run_(run) {}

  void start(http::request<http::string_body> request) {
    ws_.auto_fragment(false);
    ws_.text(true);
    auto held = std::make_shared<http::request<http::string_body>>(std::move(request));
    ws_.async_accept(*held, [self = shared_from_this(), held](beast::error_code ec) {
      if (ec) return;
      self->send(kHello);
      self->do_read();
    });
  }

 private:
  void do_read() {
    ws_.async_read(buffer_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      self->on_read(ec);
    });
  }
  void on_read(beast::error_code ec) {
    if (ec) {
      closed_ = true;
      timer_.cancel();
      return;
    }
    const std::string_view text(static_cast<const char*>(buffer_.cdata().data()), buffer_.size());
    if (!started_ && text.find(R"("start")") != std::string_view::npos) {
      started_ = true;
      anchor_ = Clock::now();
      total_ = std::lround(run_.duration / run_.dt);
      tick();
    }
    buffer_.consume(buffer_.size());
    do_read();
  }
  void tick() {
    if (closed_) return;
    if (step_ == total_) {
      send(kFinished);
      return;
    }
    send(step_++);
    const auto period =
        std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(run_.dt));
    const auto deadline = anchor_ + step_ * period;
    const auto ticks = (deadline.time_since_epoch() + kTimerGrid - Clock::duration(1)) / kTimerGrid;
    timer_.expires_at(
        Clock::time_point(ticks * std::chrono::duration_cast<Clock::duration>(kTimerGrid)));
    timer_.async_wait([self = shared_from_this()](beast::error_code e) {
      if (!e) self->tick();
    });
  }
  // The queue holds what to send (a step, or the hello or the finished message); the text is
  // written into one reused buffer when its write starts: no allocation per frame.
  static constexpr long kHello = -1;
  static constexpr long kFinished = -2;
  void send(long what) {
    if (closed_) return;
    queue_.push_back(what);
    if (queue_.size() == 1) do_write();
  }
  void do_write() {
    const long what = queue_.front();
    out_.clear();
    if (what == kHello) {
      out_ = R"({"type":"hello","frames":[]})";
    } else if (what == kFinished) {
      out_ = R"({"type":"state","state":"finished"})";
    } else {
      out_ += shared_.frame_head;
      char digits[24];
      out_.append(digits, std::to_chars(digits, digits + sizeof digits, what).ptr);
      out_ += shared_.frame_tail;
    }
    ws_.async_write(
        asio::buffer(out_),
        [self = shared_from_this()](beast::error_code ec, std::size_t) { self->on_write(ec); });
  }
  void on_write(beast::error_code ec) {
    if (ec) {
      closed_ = true;
      timer_.cancel();
      return;
    }
    queue_.pop_front();
    if (!queue_.empty()) do_write();
  }

  websocket::stream<beast::tcp_stream> ws_;
  asio::steady_timer timer_;
  Shared& shared_;
  Run run_;
  beast::flat_buffer buffer_;
  std::deque<long> queue_;  // front in flight
  std::string out_;
  bool started_ = false;
  bool closed_ = false;
  long step_ = 0;
  long total_ = 0;
  Clock::time_point anchor_;
};

class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket socket, Shared& shared) : stream_(std::move(socket)), shared_(shared) {}
  void run() { do_read(); }

 private:
  void do_read() {
    request_ = {};
    http::async_read(
        stream_, buffer_, request_,
        [self = shared_from_this()](beast::error_code ec, std::size_t) { self->on_read(ec); });
  }
  void on_read(beast::error_code ec) {
    if (ec) return;
    if (websocket::is_upgrade(request_)) {
      const std::string_view target = request_.target();
      const std::size_t from = target.find("/sessions/");
      Run run;
      if (from != std::string_view::npos) {
        const std::string id(target.substr(from + 10, target.find('/', from + 10) - from - 10));
        std::lock_guard lock(shared_.mutex);
        if (auto found = shared_.runs.find(id); found != shared_.runs.end()) run = found->second;
      }
      std::make_shared<StreamSession>(stream_.release_socket(), shared_, run)
          ->start(std::move(request_));
      return;
    }
    auto response = std::make_shared<http::response<http::string_body>>(http::status::not_found,
                                                                        request_.version());
    if (request_.method() == http::verb::post) {
      const std::string id = "b" + std::to_string(shared_.next_id++);
      Run run;
      run.duration = number_after(request_.body(), R"("duration":)", run.duration);
      run.dt = number_after(request_.body(), R"("dt":)", run.dt);
      {
        std::lock_guard lock(shared_.mutex);
        shared_.runs[id] = run;
      }
      response->result(http::status::created);
      response->body() = R"({"id":")" + id + R"("})";
    }
    response->set(http::field::content_type, "application/json");
    response->keep_alive(request_.keep_alive());
    response->prepare_payload();
    http::async_write(stream_, *response,
                      [self = shared_from_this(), response](beast::error_code e, std::size_t) {
                        if (!e && response->keep_alive()) self->do_read();
                      });
  }

  beast::tcp_stream stream_;
  Shared& shared_;
  beast::flat_buffer buffer_;
  http::request<http::string_body> request_;
};

}  // namespace

int main(int argc, char** argv) {
  ddrive::server::configure_allocator();  // the same allocator as ddrive-server's
  unsigned short port = 0;
  int threads = 2;
  std::string frame_path;
  CLI::App app{"bare Beast WebSocket baseline for the streaming benchmark (loopback only)"};
  app.add_option("--port", port, "0: a free port")->capture_default_str();
  app.add_option("--threads", threads, "I/O threads, one io_context each")->capture_default_str();
  app.add_option("--frame", frame_path, "a frame message to send instead of the recorded one");
  CLI11_PARSE(app, argc, argv);
  rlimit limit{};
  getrlimit(RLIMIT_NOFILE, &limit);
  limit.rlim_cur = limit.rlim_max;
  setrlimit(RLIMIT_NOFILE, &limit);

  Shared shared;
  std::string frame(kRecordedFrame);
  if (!frame_path.empty()) {
    std::ifstream in(frame_path, std::ios::binary);
    frame.assign(std::istreambuf_iterator<char>(in), {});
  }
  const std::size_t key = frame.find(kStepKey);
  if (key == std::string::npos) {
    std::fprintf(stderr, "bare-ws-server: the frame has no \"step\"\n");
    return 2;
  }
  const std::size_t digits = key + kStepKey.size();
  shared.frame_head = frame.substr(0, digits);
  shared.frame_tail = frame.substr(frame.find_first_not_of("0123456789", digits));

  std::vector<std::unique_ptr<asio::io_context>> contexts;
  std::vector<asio::executor_work_guard<asio::io_context::executor_type>> guards;
  for (int i = 0; i < std::max(1, threads); ++i) {
    contexts.push_back(std::make_unique<asio::io_context>(1));
    guards.push_back(asio::make_work_guard(*contexts.back()));
  }
  tcp::acceptor acceptor(*contexts[0], tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
  acceptor.listen(asio::socket_base::max_listen_connections);
  std::printf("bare-ws-server listening on port %u\n", acceptor.local_endpoint().port());
  std::fflush(stdout);
  std::size_t next = 0;
  std::function<void()> do_accept = [&] {
    asio::io_context& io = *contexts[next++ % contexts.size()];
    acceptor.async_accept(io, [&](beast::error_code ec, tcp::socket socket) {
      if (!ec) {
        socket.set_option(tcp::no_delay(true));
        std::make_shared<HttpSession>(std::move(socket), shared)->run();
      }
      do_accept();
    });
  };
  do_accept();
  asio::signal_set signals(*contexts[0], SIGINT, SIGTERM);
  signals.async_wait([&](beast::error_code, int) {
    for (auto& context : contexts) context->stop();
  });
  std::vector<std::thread> pool;
  for (std::size_t i = 1; i < contexts.size(); ++i) {
    pool.emplace_back([context = contexts[i].get()] { context->run(); });
  }
  contexts[0]->run();
  for (auto& thread : pool) thread.join();
  return 0;
}
