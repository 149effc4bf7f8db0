// Starts the real ddrive-server on a free loopback port and talks to it with Beast clients.
#pragma once

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/read.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace ddrive::testing {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using nlohmann::json;

inline constexpr const char* kToken = "test-token-0123456789abcdef";

// A scratch directory removed at the end.
class TempDir {
 public:
  TempDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "ddrive-test-XXXXXX").string();
    path_ = mkdtemp(pattern.data());
  }
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// The server process: started with --port 0 and the test token, stopped with SIGTERM.
class ServerProcess {
 public:
  explicit ServerProcess(std::vector<std::string> extra = {}) {
    std::filesystem::create_directories(web_.path() / "web");
    std::ofstream(web_.path() / "web" / "index.html") << "<!doctype html><title>ddrive</title>";
    std::ofstream(web_.path() / "web" / "app.js") << "console.log('ddrive');";
    std::vector<std::string> args = {DDRIVE_SERVER_BINARY,
                                     "--port",
                                     "0",
                                     "--token",
                                     kToken,
                                     "--web",
                                     (web_.path() / "web").string(),
                                     "--data-dir",
                                     (web_.path() / "data").string(),
                                     "--log-level",
                                     "warn"};
    args.insert(args.end(), extra.begin(), extra.end());
    int out[2];
    if (pipe(out) != 0) throw std::runtime_error("pipe");
    pid_ = fork();
    if (pid_ == 0) {
      dup2(out[1], STDOUT_FILENO);
      close(out[0]);
      close(out[1]);
      std::vector<char*> argv;
      for (auto& arg : args) argv.push_back(arg.data());
      argv.push_back(nullptr);
      execv(argv[0], argv.data());
      _exit(127);
    }
    close(out[1]);
    // The startup line names the port: "ddrive-server listening on http://127.0.0.1:PORT ...".
    FILE* stream = fdopen(out[0], "r");
    char line[1024];
    if (std::fgets(line, sizeof line, stream)) {
      startup_line_ = line;
      const std::size_t at = startup_line_.find("127.0.0.1:");
      if (at != std::string::npos)
        port_ = static_cast<unsigned short>(std::stoi(startup_line_.substr(at + 10)));
    }
    stdout_ = stream;
    if (port_ == 0) throw std::runtime_error("the server did not start: " + startup_line_);
  }
  ~ServerProcess() {
    if (pid_ > 0 && !exited_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    if (stdout_) std::fclose(stdout_);
  }

  unsigned short port() const { return port_; }
  const std::string& startup_line() const { return startup_line_; }
  const std::filesystem::path& dir() const { return web_.path(); }

  // SIGTERM, then the exit status (-1 for a signal or a hang beyond 20 s).
  int terminate() {
    kill(pid_, SIGTERM);
    for (int i = 0; i < 2000; ++i) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        exited_ = true;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return -1;
  }

 private:
  TempDir web_;
  pid_t pid_ = -1;
  unsigned short port_ = 0;
  std::string startup_line_;
  FILE* stdout_ = nullptr;
  bool exited_ = false;
};

struct Reply {
  int status = 0;
  std::string body;
  http::response<http::string_body> message;
  json json_body() const { return json::parse(body); }
  std::string header(http::field field) const { return std::string(message[field]); }
};

class Client {
 public:
  explicit Client(unsigned short port) : port_(port) {}

  Reply request(http::verb verb, const std::string& target, const std::string& body = {},
                std::vector<std::pair<std::string, std::string>> headers = {},
                bool with_token = true) {
    if (!stream_) connect();
    http::request<http::string_body> request{verb, target, 11};
    request.set(http::field::host, "127.0.0.1:" + std::to_string(port_));
    if (with_token) request.set(http::field::authorization, std::string("Bearer ") + kToken);
    for (auto& [name, value] : headers) request.set(name, value);
    if (!body.empty()) {
      request.set(http::field::content_type, "application/json");
      request.body() = body;
    }
    request.prepare_payload();
    http::write(*stream_, request);
    beast::flat_buffer buffer;
    http::response_parser<http::string_body> parser;
    parser.body_limit(1 << 30);
    http::read(*stream_, buffer, parser);
    Reply reply;
    reply.message = parser.release();
    reply.status = static_cast<int>(reply.message.result_int());
    reply.body = reply.message.body();
    if (!reply.message.keep_alive()) stream_.reset();
    return reply;
  }
  Reply get(const std::string& target) { return request(http::verb::get, target); }
  Reply post(const std::string& target, const std::string& body = {}) {
    return request(http::verb::post, target, body);
  }

 private:
  void connect() {
    stream_.emplace(io_);
    stream_->connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port_));
  }
  asio::io_context io_;
  unsigned short port_;
  std::optional<beast::tcp_stream> stream_;
};

// A WebSocket client of a stream.
class StreamClient {
 public:
  StreamClient(unsigned short port, const std::string& target, const std::string& origin = {})
      : ws_(io_) {
    beast::get_lowest_layer(ws_).connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
    ws_.set_option(websocket::stream_base::decorator([origin](websocket::request_type& request) {
      if (!origin.empty()) request.set(http::field::origin, origin);
    }));
    ws_.read_message_max(256 << 20);
    ws_.handshake(response_, "127.0.0.1:" + std::to_string(port), target);
  }
  json read() {
    beast::flat_buffer buffer;
    ws_.read(buffer);
    return json::parse(beast::buffers_to_string(buffer.data()));
  }
  void send(const std::string& text) { ws_.write(asio::buffer(text)); }
  websocket::stream<beast::tcp_stream>& ws() { return ws_; }

 private:
  asio::io_context io_;
  websocket::stream<beast::tcp_stream> ws_;
  websocket::response_type response_;
};

// Sends raw bytes and reads whatever comes back until the server closes (or 10 s pass).
inline std::string raw_exchange(unsigned short port, const std::string& bytes) {
  asio::io_context io;
  beast::tcp_stream stream(io);
  stream.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
  stream.expires_after(std::chrono::seconds(10));
  asio::write(stream, asio::buffer(bytes));
  std::string out;
  char buffer[4096];
  for (;;) {
    beast::error_code ec;
    const std::size_t n = stream.read_some(asio::buffer(buffer), ec);
    out.append(buffer, n);
    if (ec) break;
    if (out.find("\r\n\r\n") != std::string::npos) {
      // Enough for a status line; a Connection: close reply ends soon after.
      const std::size_t length_at = out.find("Content-Length: ");
      if (length_at != std::string::npos) {
        const std::size_t length = std::stoul(out.substr(length_at + 16));
        if (out.size() >= out.find("\r\n\r\n") + 4 + length) break;
      }
    }
  }
  return out;
}

inline int status_of(const std::string& raw) {
  return raw.size() > 12 && raw.starts_with("HTTP/1.1 ") ? std::stoi(raw.substr(9, 3)) : 0;
}

// The status of a WebSocket upgrade request: 101 when accepted, else the refusal's.
inline int upgrade_status(unsigned short port, const std::string& target,
                          const std::string& origin) {
  std::string request =
      "GET " + target + " HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) +
      "\r\nConnection: Upgrade\r\nUpgrade: websocket\r\n"
      "Sec-WebSocket-Version: 13\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n";
  if (!origin.empty()) request += "Origin: " + origin + "\r\n";
  request += "\r\n";
  asio::io_context io;
  beast::tcp_stream stream(io);
  stream.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
  stream.expires_after(std::chrono::seconds(10));
  asio::write(stream, asio::buffer(request));
  beast::flat_buffer buffer;
  http::response_parser<http::empty_body> parser;
  parser.skip(true);
  http::read_header(stream, buffer, parser);
  return static_cast<int>(parser.get().result_int());
}

// Polls until `done` or about 20 s; the tests never assert how long it took.
template <class Predicate>
bool eventually(Predicate done) {
  for (int i = 0; i < 2000; ++i) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

}  // namespace ddrive::testing
