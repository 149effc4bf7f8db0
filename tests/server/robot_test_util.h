// Helpers of the robot tests: child processes with their stdout, raw TCP robots, polling.
#pragma once

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <functional>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace ddrive::test {

// Milliseconds on CLOCK_MONOTONIC, the clock ddrive-robot --trace prints.
inline double monotonic_ms() {
  return std::chrono::duration<double, std::milli>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// Newline-terminated lines read from a file descriptor (a pipe or a socket).
class LineReader {
 public:
  // The next line without its newline, or nothing on timeout or end of file (then eof()).
  std::optional<std::string> line(int fd, std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      const auto nl = buffer_.find('\n');
      if (nl != std::string::npos) {
        std::string l = buffer_.substr(0, nl);
        buffer_.erase(0, nl + 1);
        return l;
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          end - std::chrono::steady_clock::now());
      if (left.count() <= 0 || eof_ || fd < 0) return std::nullopt;
      pollfd p{fd, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) continue;
      char chunk[4096];
      const ssize_t n = ::read(fd, chunk, sizeof chunk);
      if (n == 0 || (n < 0 && errno != EAGAIN && errno != EINTR)) eof_ = true;
      if (n > 0) buffer_.append(chunk, static_cast<std::size_t>(n));
    }
  }
  bool eof() const { return eof_; }
  // What came after the last newline.
  const std::string& pending() const { return buffer_; }

 private:
  bool eof_ = false;
  std::string buffer_;
};

// A child process whose stdout is read line by line (stderr goes to the test's stderr, or
// with `with_stderr` into the same lines).
class Child {
 public:
  explicit Child(const std::vector<std::string>& argv, bool with_stderr = false) {
    int fds[2];
    if (::pipe(fds) != 0) return;
    pid_ = ::fork();
    if (pid_ == 0) {
      ::dup2(fds[1], 1);
      if (with_stderr) ::dup2(fds[1], 2);
      ::close(fds[0]);
      ::close(fds[1]);
      std::vector<char*> args;
      for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      ::execv(args[0], args.data());
      ::_exit(127);
    }
    ::close(fds[1]);
    out_ = fds[0];
    ::fcntl(out_, F_SETFL, ::fcntl(out_, F_GETFL) | O_NONBLOCK);
  }
  ~Child() {
    kill(SIGKILL);
    wait();
    if (out_ >= 0) ::close(out_);
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  pid_t pid() const { return pid_; }
  void kill(int signal) {
    if (pid_ > 0 && !exited_) ::kill(pid_, signal);
  }
  // The exit status (as waitpid gives it), waiting at most `timeout`.
  std::optional<int> wait(std::chrono::milliseconds timeout = std::chrono::milliseconds(5000)) {
    if (pid_ <= 0) return std::nullopt;
    if (exited_) return status_;
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      const pid_t r = ::waitpid(pid_, &status_, WNOHANG);
      if (r == pid_) {
        exited_ = true;
        return status_;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return std::nullopt;
  }

  // The next stdout line, waiting at most `timeout`.
  std::optional<std::string> line(std::chrono::milliseconds timeout) {
    return reader_.line(out_, timeout);
  }
  // The first line containing `needle` within `timeout`.
  std::optional<std::string> line_with(const std::string& needle,
                                       std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      auto l = line(std::chrono::duration_cast<std::chrono::milliseconds>(
          end - std::chrono::steady_clock::now()));
      if (!l) return std::nullopt;
      if (l->find(needle) != std::string::npos) return l;
    }
    return std::nullopt;
  }

 private:
  pid_t pid_ = -1;
  int out_ = -1;
  int status_ = 0;
  bool exited_ = false;
  LineReader reader_;
};

// Polls `condition` every 5 ms until it holds or `timeout` passes.
inline bool eventually(const std::function<bool()>& condition,
                       std::chrono::milliseconds timeout = std::chrono::milliseconds(5000)) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (condition()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return condition();
}

// The fields of a trace line: "<ms> <id> <event> ...".
inline std::vector<std::string> fields(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> out;
  for (std::string f; in >> f;) out.push_back(f);
  return out;
}

// A robot written by hand over a blocking socket, to send exactly the bytes a test needs.
class RawRobot {
 public:
  explicit RawRobot(std::uint16_t port) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(port);
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0;
    int one = 1;
    ::setsockopt(fd_, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  }
  ~RawRobot() {
    if (fd_ >= 0) ::close(fd_);
  }
  RawRobot(const RawRobot&) = delete;
  RawRobot& operator=(const RawRobot&) = delete;

  bool connected() const { return connected_; }
  bool send(const std::string& bytes) {
    return ::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL) ==
           static_cast<ssize_t>(bytes.size());
  }
  void close() {
    ::close(fd_);
    fd_ = -1;
  }
  // The next line from the server, or nothing on timeout or EOF (then eof() is true).
  std::optional<std::string> line(std::chrono::milliseconds timeout) {
    return reader_.line(fd_, timeout);
  }
  bool eof() const { return reader_.eof(); }
  const std::string& pending() const { return reader_.pending(); }
  // The nonce of the "CHALLENGE <nonce>" line the bridge sends first on every connection;
  // empty when the first line is something else or none comes.
  std::string challenge(std::chrono::milliseconds timeout = std::chrono::milliseconds(2000)) {
    const auto first = line(timeout);
    const std::string verb = "CHALLENGE ";
    if (!first || !first->starts_with(verb)) return {};
    return first->substr(verb.size());
  }

 private:
  int fd_ = -1;
  bool connected_ = false;
  LineReader reader_;
};

// A TCP listener on a free loopback port that accepts one connection, for tests that play
// the server's side against ddrive-robot.
class RawListener {
 public:
  RawListener() {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    int one = 1;
    ::setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr);
    ::listen(fd_, 4);
    socklen_t len = sizeof addr;
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&addr), &len);
    port_ = ntohs(addr.sin_port);
  }
  ~RawListener() {
    if (fd_ >= 0) ::close(fd_);
    if (peer_ >= 0) ::close(peer_);
  }
  std::uint16_t port() const { return port_; }
  bool accept(std::chrono::milliseconds timeout) {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(timeout.count())) <= 0) return false;
    peer_ = ::accept(fd_, nullptr, nullptr);
    int one = 1;
    ::setsockopt(peer_, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    return peer_ >= 0;
  }
  bool send(const std::string& bytes) {
    return ::send(peer_, bytes.data(), bytes.size(), MSG_NOSIGNAL) ==
           static_cast<ssize_t>(bytes.size());
  }
  std::optional<std::string> line(std::chrono::milliseconds timeout) {
    return reader_.line(peer_, timeout);
  }

 private:
  int fd_ = -1;
  int peer_ = -1;
  std::uint16_t port_ = 0;
  LineReader reader_;
};

struct HttpResponse {
  int status = 0;
  std::string body;
  std::string headers;
};

// One HTTP/1.1 request on a fresh loopback connection (Connection: close), blocking.
inline HttpResponse http(std::uint16_t port, const std::string& method, const std::string& target,
                         const std::string& token, const std::string& body = {}) {
  HttpResponse response;
  RawRobot connection(port);  // a plain TCP client is all it takes
  if (!connection.connected()) return response;
  std::string request = method + " " + target +
                        " HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) +
                        "\r\nAuthorization: Bearer " + token + "\r\nConnection: close\r\n";
  if (!body.empty() || method == "POST" || method == "PUT") {
    request +=
        "Content-Type: application/json\r\nContent-Length: " + std::to_string(body.size()) + "\r\n";
  }
  request += "\r\n" + body;
  connection.send(request);
  std::string raw;
  while (auto l = connection.line(std::chrono::milliseconds(10000))) raw += *l + "\n";
  raw += connection.pending();
  const auto end = raw.find("\r\n\r\n");
  if (raw.size() < 12 || end == std::string::npos) return response;
  response.status = std::stoi(raw.substr(9, 3));
  response.headers = raw.substr(0, end);
  response.body = raw.substr(end + 4);
  if (response.headers.find("Transfer-Encoding: chunked") != std::string::npos ||
      response.headers.find("transfer-encoding: chunked") != std::string::npos) {
    // A streamed body: SIZE CRLF DATA CRLF ... 0 CRLF CRLF.
    std::string decoded;
    std::size_t at = 0;
    while (at < response.body.size()) {
      const std::size_t line_end = response.body.find("\r\n", at);
      if (line_end == std::string::npos) break;
      const std::size_t size = std::stoul(response.body.substr(at, line_end - at), nullptr, 16);
      if (size == 0) break;
      decoded += response.body.substr(line_end + 2, size);
      at = line_end + 2 + size + 2;
    }
    response.body = std::move(decoded);
  }
  // Strip a trailing newline (the line reader's).
  while (!response.body.empty() && response.body.back() == '\n') response.body.pop_back();
  return response;
}

// A free TCP port on loopback (bound, read, closed: free again for a moment).
inline std::uint16_t free_port() {
  RawListener listener;
  return listener.port();
}

}  // namespace ddrive::test
