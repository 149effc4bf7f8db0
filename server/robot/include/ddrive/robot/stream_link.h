// A robot's connection over any Asio stream (a TCP socket, a serial port): sends CHALLENGE,
// reads lines, waits for HELLO and has the registry admit it (or answers "ERR auth" and
// closes), feeds ENC and POSE to the robot, writes CMD lines. The stream's executor must be a
// strand: every handler runs on it. A TCP link waits for its socket to be readable and reads it
// in that handler, so what has arrived stays in the socket (unread(), for the silence judged on
// other threads) until the lines are handled, not in a buffer behind the strand's queue. Once
// its robot is admitted, a TCP link writes a command from the sender's thread when nothing is
// queued before it (non-blocking; what does not fit queues for the strand, in order), so that a
// stop does not wait behind the strand's queue either.
#pragma once

#include <sys/ioctl.h>
#include <sys/socket.h>

#include <array>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/write.hpp>
#include <chrono>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <type_traits>

#include "ddrive/api/robot_protocol.h"
#include "ddrive/robot/challenge.h"
#include "ddrive/robot/robot_link.h"
#include "ddrive/robot/robot_registry.h"

namespace ddrive::robot {

inline constexpr std::chrono::seconds kHelloTimeout{5};
inline constexpr std::size_t kMaxQueuedBytes = 8 * 1024;  // [bytes] per link
// Reads of the buffer's size per wake-up: a robot sending faster than that waits for the
// next turn, behind the others, rather than holding the thread.
inline constexpr int kReadsPerWake = 8;

template <class Stream>
class StreamLink : public RobotLink, public std::enable_shared_from_this<StreamLink<Stream>> {
 public:
  StreamLink(Stream stream, RobotRegistry& registry, std::string transport, std::string peer,
             std::function<void()> on_closed = {})
      : stream_(std::move(stream)),
        timer_(stream_.get_executor()),
        registry_(registry),
        transport_(std::move(transport)),
        peer_(std::move(peer)),
        address_(peer_address(transport_, peer_)),
        on_closed_(std::move(on_closed)) {}

  void run() {
    boost::asio::post(stream_.get_executor(), [self = this->shared_from_this()] { self->start(); });
  }

  void send(std::string line) override {
    if constexpr (kWaitsToRead) {
      // An admitted robot's command is written from the caller's thread (a session's step, a
      // fault's 0 0) when nothing is queued before it: the bridge's thread, behind its queue,
      // would hold it as long as it is behind, and the stop with it.
      bool kick = false;
      {
        std::lock_guard lock(fd_mutex_);
        if (direct_) {
          if (!writing_ && pending_.empty()) {
            const ssize_t n = ::send(fd_, line.data(), line.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
            if (n == static_cast<ssize_t>(line.size())) return;
            // The socket's buffer full (or an error the strand's write will meet): the rest
            // waits in the queue, in order, for the strand.
            if (n > 0) line.erase(0, static_cast<std::size_t>(n));
          }
          if (!enqueue_locked(line)) return;  // dropped, or the write in flight takes it next
          kick = true;
        }
      }
      if (kick) {
        boost::asio::post(stream_.get_executor(),
                          [self = this->shared_from_this()] { self->do_write(); });
        return;
      }
    }
    boost::asio::post(stream_.get_executor(),
                      [self = this->shared_from_this(), line = std::move(line)]() mutable {
                        self->queue(std::move(line));
                      });
  }

  void close() override {
    boost::asio::post(stream_.get_executor(), [self = this->shared_from_this()] {
      self->closing_ = true;
      bool writing = false;
      {
        std::lock_guard lock(self->fd_mutex_);
        self->direct_ = false;
        writing = self->writing_;
      }
      if (!writing) self->do_close();
    });
  }

  std::string_view transport() const override { return transport_; }
  std::string peer() const override { return peer_; }

  std::size_t unread() const noexcept override {
    // Under the lock the descriptor cannot be closed (and its number reused) meanwhile.
    std::lock_guard lock(fd_mutex_);
    if (fd_ < 0) return 0;
    int bytes = 0;
    if (::ioctl(fd_, FIONREAD, &bytes) != 0 || bytes < 0) return 0;
    return static_cast<std::size_t>(bytes);
  }

 private:
  // Sockets can wait for readability; a serial port only reads (its bytes leave the device's
  // queue when read, before the handler runs).
  static constexpr bool kWaitsToRead = std::is_same_v<Stream, boost::asio::ip::tcp::socket>;

  void start() {
    {
      std::lock_guard lock(fd_mutex_);
      fd_ = stream_.native_handle();
    }
    if constexpr (kWaitsToRead) {
      boost::system::error_code ec;
      stream_.non_blocking(true, ec);  // the reads in on_readable() return would_block when done
      if (ec) return do_close();
    }
    if (registry_.auth().limited(address_)) {
      // Too many wrong answers from this address lately: refused before any challenge.
      registry_.refuse(*this, "-", AuthRefusal::kRateLimited);
      refuse();
      return;
    }
    try {
      nonce_ = random_hex(kNonceBytes);  // fresh per connection: an answer is good only here
      queue(api::format_challenge(nonce_));
    } catch (...) {  // no randomness, no challenge: nobody could be admitted on this link
      do_close();
      return;
    }
    timer_.expires_after(kHelloTimeout);
    timer_.async_wait([self = this->shared_from_this()](boost::system::error_code ec) {
      self->on_hello_timeout(ec);
    });
    do_read();
  }

  // One "ERR auth" line, then the link closes once it is written.
  void refuse() {
    timer_.cancel();
    {
      std::lock_guard lock(fd_mutex_);
      direct_ = false;  // nothing but the refusal goes out
    }
    queue(api::format_error("auth"));
    closing_ = true;
    bool writing = false;
    {
      std::lock_guard lock(fd_mutex_);
      writing = writing_;
    }
    if (!writing) do_close();
  }

  void do_read() {
    if constexpr (kWaitsToRead) {
      stream_.async_wait(Stream::wait_read,
                         [self = this->shared_from_this()](boost::system::error_code ec) {
                           self->on_readable(ec);
                         });
    } else {
      stream_.async_read_some(
          boost::asio::buffer(buffer_),
          [self = this->shared_from_this()](boost::system::error_code ec, std::size_t n) {
            self->on_read(ec, n);
          });
    }
  }

  void on_readable(boost::system::error_code ec) {
    if (ec || closed_) return do_close();
    for (int i = 0; i < kReadsPerWake; ++i) {
      boost::system::error_code read_ec;
      const std::size_t bytes = stream_.read_some(boost::asio::buffer(buffer_), read_ec);
      if (read_ec == boost::asio::error::would_block || read_ec == boost::asio::error::try_again)
        break;
      if (read_ec) return do_close();  // the end of the stream among them
      feed(bytes);
      if (closed_) return;
      if (i + 1 == kReadsPerWake) {
        // More may be waiting: read on at the queue's back, without waiting for an edge of
        // readiness that came before the wait.
        return boost::asio::post(stream_.get_executor(), [self = this->shared_from_this()] {
          self->on_readable(boost::system::error_code());
        });
      }
    }
    // Drained: the next bytes make the socket readable again. (The server's bridge context is
    // run by one thread, so no other thread's reactor takes that readiness before the wait is
    // queued; with more, such bytes would wait for the robot's next ones.)
    do_read();
  }

  void on_read(boost::system::error_code ec, std::size_t bytes) {
    if (ec || closed_) return do_close();
    feed(bytes);
    if (closed_) return;
    do_read();
  }

  void feed(std::size_t bytes) {
    counters().bytes_in += bytes;
    splitter_.feed(
        std::string_view(buffer_.data(), bytes), [this](std::string_view line) { on_line(line); },
        [this] { ++counters().malformed; });
  }

  void on_line(std::string_view line) {
    if (closed_ || closing_) return;
    if (robot_) robot_->on_line();
    const api::ParsedLine parsed = api::parse_robot_line(line);
    if (!parsed.ok()) {
      ++counters().malformed;
      if (!robot_ && parsed.error == api::LineError::kBadAuth) {
        // A HELLO whose answer is not even 64 hex digits: a wrong answer, not noise.
        registry_.refuse(*this, "-", AuthRefusal::kWrongAnswer);
        refuse();
      }
      return;
    }
    const api::RobotMessage& message = *parsed.message;
    if (const auto* enc = std::get_if<api::EncMessage>(&message)) {
      if (!robot_) return void(++counters().malformed);
      ++counters().lines;
      robot_->on_enc(*enc);
    } else if (const auto* pose = std::get_if<api::PoseMessage>(&message)) {
      if (!robot_) return void(++counters().malformed);
      ++counters().lines;
      robot_->on_pose(*pose);
    } else if (const auto* hello = std::get_if<api::HelloMessage>(&message)) {
      if (robot_) return void(++counters().malformed);  // a second HELLO changes nothing
      ++counters().lines;
      timer_.cancel();
      if constexpr (kWaitsToRead) {
        // Before the admission, whose first 0 0 is sent inside it: that line and every command
        // after it, from any thread, then take the same path, in the order they are sent.
        std::lock_guard lock(fd_mutex_);
        direct_ = fd_ >= 0;
      }
      Admission admission = registry_.attach(*hello, this->shared_from_this(), nonce_);
      if (admission.refusal) return refuse();  // counted and reported by the registry
      robot_ = std::move(admission.robot);
      if (!robot_) {
        registry_.count_refused();
        do_close();  // a connected robot already has this id
      }
    } else {
      ++counters().malformed;  // CMD, CHALLENGE and ERR go the other way
    }
  }

  void on_hello_timeout(boost::system::error_code ec) {
    if (ec || robot_ || closed_) return;
    do_close();
  }

  void queue(std::string line) {
    if (closed_ || closing_) return;
    bool start = false;
    {
      std::lock_guard lock(fd_mutex_);
      start = enqueue_locked(line);
    }
    if (start) do_write();
  }

  // With fd_mutex_ held: appends `line` to what is pending (dropped, and counted, beyond
  // kMaxQueuedBytes). True when no write is in flight: writing_ is set, and the caller starts
  // the strand's write; otherwise the write in flight takes it next.
  bool enqueue_locked(std::string_view line) {
    if (pending_.size() + line.size() > kMaxQueuedBytes) {
      ++counters().dropped;
      return false;
    }
    pending_ += line;
    if (writing_) return false;
    writing_ = true;
    return true;
  }

  // On the strand, with writing_ set: writes what is pending, or clears writing_. A TCP link
  // writes it at once when the socket takes it (non-blocking, as send() does) and clears
  // writing_ in the same breath: a write left to the completion handler kept writing_
  // set until the bridge's thread ran it, so while that thread was held up every command after
  // a queued line (the challenge, or one the socket had no room for) queued behind the hold too.
  void do_write() {
    {
      std::lock_guard lock(fd_mutex_);
      if constexpr (kWaitsToRead) {
        if (fd_ >= 0 && !pending_.empty()) {
          const ssize_t n =
              ::send(fd_, pending_.data(), pending_.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
          if (n > 0) pending_.erase(0, static_cast<std::size_t>(n));
        }
      }
      if (pending_.empty()) {
        writing_ = false;
      } else {
        writing_buffer_.swap(pending_);
        pending_.clear();
      }
    }
    if (writing_buffer_.empty()) {
      if (closing_) do_close();
      return;
    }
    boost::asio::async_write(
        stream_, boost::asio::buffer(writing_buffer_),
        [self = this->shared_from_this()](boost::system::error_code ec, std::size_t) {
          self->on_write(ec);
        });
  }

  void on_write(boost::system::error_code ec) {
    writing_buffer_.clear();
    if (ec) {
      {
        std::lock_guard lock(fd_mutex_);
        writing_ = false;
      }
      do_close();
      return;
    }
    do_write();
  }

  void do_close() {
    if (closed_) return;
    closed_ = true;
    boost::system::error_code ignored;
    timer_.cancel();
    {
      std::lock_guard lock(fd_mutex_);
      fd_ = -1;
      direct_ = false;
      stream_.close(ignored);
    }
    if (robot_) registry_.detach(robot_, this);
    if (on_closed_) on_closed_();
  }

  Stream stream_;
  boost::asio::steady_timer timer_;
  RobotRegistry& registry_;
  std::string transport_;
  std::string peer_;
  std::string address_;  // what failures are counted against
  std::function<void()> on_closed_;
  std::string nonce_;
  std::shared_ptr<Robot> robot_;
  std::array<char, 4096> buffer_{};
  api::LineSplitter splitter_;
  std::string writing_buffer_;  // the write in flight (the strand's)
  bool closing_ = false;
  bool closed_ = false;
  mutable std::mutex fd_mutex_;
  int fd_ = -1;  // the stream's descriptor while open, for unread() (guarded by fd_mutex_)
  // Guarded by fd_mutex_, as the senders on other threads share them with the strand:
  std::string pending_;   // queued behind the write in flight
  bool writing_ = false;  // a write in flight, or the strand about to start one
  bool direct_ = false;   // an admitted TCP link: send() may write from the caller's thread
};

}  // namespace ddrive::robot
