#include "ddrive/emulator/emulated_robot.h"

#include <sys/socket.h>
#include <termios.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/write.hpp>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>

#include "ddrive/robot/challenge.h"

namespace ddrive::emulator {
namespace asio = boost::asio;
using boost::system::error_code;

namespace {
constexpr std::size_t kMaxPendingWrites = 16 * 1024;  // [bytes]; ENC lines beyond are dropped

double monotonic_ms(EmulatedRobot::Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(t.time_since_epoch()).count();
}
}  // namespace

EmulatedRobot::EmulatedRobot(asio::io_context& ioc, RobotOptions options)
    : options_(std::move(options)),
      strand_(asio::make_strand(ioc)),
      socket_(strand_),
      serial_(strand_),
      tick_timer_(strand_),
      watchdog_timer_(strand_),
      reconnect_timer_(strand_),
      left_(options_.left, options_.seed * 3 + 1),
      right_(options_.right, options_.seed * 3 + 2),
      random_(options_.seed),
      start_time_(Clock::now()),
      physics_time_(start_time_) {}

void EmulatedRobot::start() {
  asio::post(strand_, [self = shared_from_this()] {
    self->do_connect();
    self->do_tick();
  });
}

void EmulatedRobot::stop() {
  asio::post(strand_, [self = shared_from_this()] {
    self->stopped_ = true;
    self->set_motors(0, 0, "shutdown");
    error_code ignored;
    self->socket_.close(ignored);
    self->serial_.close(ignored);
    self->open_ = false;
    self->tick_timer_.cancel();
    self->watchdog_timer_.cancel();
    self->reconnect_timer_.cancel();
  });
}

void EmulatedRobot::reset_stats() {
  asio::post(strand_, [self = shared_from_this()] {
    self->stats_.commands = 0;
    self->stats_.late_commands = 0;
    self->stats_.max_gap_us = 0;
    self->stats_.watchdog_trips = 0;
  });
}

void EmulatedRobot::set_muted(bool muted) {
  asio::post(strand_, [self = shared_from_this(), muted] {
    self->muted_ = muted;
    self->trace(muted ? "muted" : "unmuted");
  });
}

void EmulatedRobot::send_malformed(int count) {
  asio::post(strand_, [self = shared_from_this(), count] {
    // Each kind the protocol names: an unknown verb, a field count, a number that does not
    // parse, a byte outside printable ASCII, and a line over the 192-byte limit.
    static const std::array<std::string, 5> kLines = {"BOGUS 1 2 3\n", "ENC 12\n", "ENC x 1 2\n",
                                                      std::string("ENC 1 \x01\xff 2\n"),
                                                      std::string(300, 'A') + "\n"};
    int sent = 0;
    for (int i = 0; i < count && self->open_; ++i) {
      const std::string& line = kLines[static_cast<std::size_t>(i) % kLines.size()];
      // The write queue's cap drops what does not fit, as it drops ENC lines.
      if (self->pending_writes_.size() + line.size() > kMaxPendingWrites) break;
      self->send(line);
      ++sent;
    }
    self->trace("malformed " + std::to_string(sent));
  });
}

std::int64_t EmulatedRobot::robot_ms(Clock::time_point now) const {
  return std::chrono::duration_cast<std::chrono::milliseconds>(now - start_time_).count();
}

void EmulatedRobot::trace(const std::string& event) const {
  if (!options_.trace) return;
  // One write per line, so lines of robots on several threads do not interleave.
  std::string line =
      std::to_string(monotonic_ms(Clock::now())) + ' ' + options_.id + ' ' + event + '\n';
  std::fwrite(line.data(), 1, line.size(), stdout);
  std::fflush(stdout);
}

// --- link -------------------------------------------------------------------------------

void EmulatedRobot::do_connect() {
  if (stopped_) return;
  if (!options_.serial.empty()) {
    error_code ec;
    serial_.open(options_.serial, ec);
    if (!ec) serial_.set_option(asio::serial_port_base::baud_rate(options_.baud), ec);
    if (!ec) {
      // A pseudo-terminal echoes and translates by default; a robot's UART does neither.
      ::termios tio{};
      const int fd = serial_.native_handle();
      if (::tcgetattr(fd, &tio) == 0) {
        ::cfmakeraw(&tio);
        ::tcsetattr(fd, TCSANOW, &tio);
      }
    }
    on_connect(ec);
    return;
  }
  error_code ec;
  const auto address = asio::ip::make_address(options_.host, ec);
  if (ec) {
    trace("bad-address " + options_.host);
    return;
  }
  socket_.async_connect(asio::ip::tcp::endpoint(address, options_.port),
                        [self = shared_from_this()](error_code e) { self->on_connect(e); });
}

void EmulatedRobot::on_connect(error_code ec) {
  if (stopped_) return;
  if (ec) {
    error_code ignored;
    socket_.close(ignored);
    serial_.close(ignored);
    do_reconnect();
    return;
  }
  if (options_.serial.empty()) {
    error_code ignored;
    socket_.set_option(asio::ip::tcp::no_delay(true), ignored);
    const int on = 1;
    ::setsockopt(socket_.native_handle(), SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on);
  }
  open_ = true;
  connected_at_ = Clock::now();
  moving_since_.reset();
  splitter_ = api::LineSplitter{};
  pending_writes_.clear();
  stats_.connected = true;
  ++stats_.connects;
  trace("connected");
  if (!options_.key) send_hello({});  // with a key, HELLO answers the CHALLENGE
  do_read();
}

void EmulatedRobot::send_hello(const std::string& nonce) {
  api::HelloMessage hello{options_.id, options_.left.ticks_per_rev, options_.geometry.wheel_radius,
                          options_.geometry.half_track, std::nullopt};
  if (options_.key) hello.auth = robot::challenge_answer(*options_.key, nonce, options_.id);
  send(api::format_robot_line(hello));
}

void EmulatedRobot::do_read() {
  auto handler = [self = shared_from_this()](error_code ec, std::size_t n) {
    self->on_read(ec, n);
  };
  if (options_.serial.empty()) {
    // Readiness, then recvmsg: the kernel's receive timestamps tell when a command reached the
    // robot, whatever this process's own scheduling delays.
    socket_.async_wait(asio::ip::tcp::socket::wait_read,
                       [self = shared_from_this()](error_code ec) { self->on_readable(ec); });
  } else {
    serial_.async_read_some(asio::buffer(read_buffer_), std::move(handler));
  }
}

void EmulatedRobot::on_readable(error_code ec) {
  if (stopped_) return;
  if (ec) {
    on_link_lost("error");
    return;
  }
  for (;;) {
    ::iovec iov{read_buffer_.data(), read_buffer_.size()};
    alignas(::cmsghdr) char control[CMSG_SPACE(sizeof(::timespec))];
    ::msghdr message{};
    message.msg_iov = &iov;
    message.msg_iovlen = 1;
    message.msg_control = control;
    message.msg_controllen = sizeof control;
    const ::ssize_t n = ::recvmsg(socket_.native_handle(), &message, MSG_DONTWAIT);
    if (n == 0) {
      on_link_lost("eof");
      return;
    }
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno == EAGAIN || errno == EWOULDBLOCK) break;
      on_link_lost("error");
      return;
    }
    arrival_.reset();
    for (::cmsghdr* c = CMSG_FIRSTHDR(&message); c; c = CMSG_NXTHDR(&message, c)) {
      if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
        ::timespec ts{};
        std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
        arrival_ = static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
      }
    }
    splitter_.feed(
        std::string_view(read_buffer_.data(), static_cast<std::size_t>(n)),
        [this](std::string_view line) { on_line(line); }, [] {});
    if (stopped_ || !open_) return;
  }
  do_read();
}

void EmulatedRobot::on_read(error_code ec, std::size_t bytes) {
  if (stopped_) return;
  if (ec) {
    on_link_lost(ec == asio::error::eof ? "eof" : "error");
    return;
  }
  splitter_.feed(
      std::string_view(read_buffer_.data(), bytes),
      [this](std::string_view line) { on_line(line); }, [] {});
  do_read();
}

void EmulatedRobot::on_line(std::string_view line) {
  const api::ParsedLine parsed = api::parse_robot_line(line);
  if (!parsed.ok()) return;  // what a firmware does with noise on its UART: ignore it
  const api::RobotMessage& message = *parsed.message;
  if (const auto* cmd = std::get_if<api::CmdMessage>(&message)) {
    apply_command(*cmd);
  } else if (const auto* challenge = std::get_if<api::ChallengeMessage>(&message)) {
    // Every CHALLENGE starts a link on the server's side (a serial line may be reopened while
    // this end stays open): answer each one.
    if (options_.key) send_hello(challenge->nonce);
  } else if (const auto* error = std::get_if<api::ErrorMessage>(&message)) {
    ++stats_.refusals;
    trace("refused " + error->reason);  // the server closes the link; reconnecting follows
  }
}

void EmulatedRobot::apply_command(const api::CmdMessage& cmd) {
  const auto now = Clock::now();
  // Arrival on the kernel's clock when it told us (TCP), else when we read it (serial).
  const double arrival =
      arrival_.value_or(std::chrono::duration<double>(now.time_since_epoch()).count());
  if (last_arrival_ && arrival_.has_value() == last_arrival_kernel_) {
    const double gap = std::max(0.0, arrival - *last_arrival_);  // [s]
    const auto gap_us = static_cast<std::uint64_t>(gap * 1e6);
    if (gap_us > stats_.max_gap_us) stats_.max_gap_us = gap_us;
    if (gap > options_.late_gap) ++stats_.late_commands;
  }
  last_arrival_ = arrival;
  last_arrival_kernel_ = arrival_.has_value();
  ++stats_.commands;
  last_cmd_time_ = now;
  last_seq_ = cmd.seq;
  if (options_.trace) {
    // Stamped with the arrival (the kernel's receive time, on the trace's clock) rather than
    // the read: a command that waited in the socket while the process was stopped shows when
    // the server's bytes came.
    double at = monotonic_ms(now);
    if (arrival_) {
      const double wall =
          std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch())
              .count();  // [s]
      at -= std::max(0.0, wall - *arrival_) * 1e3;
    }
    std::string line = std::to_string(at) + ' ' + options_.id + " cmd " + std::to_string(cmd.seq) +
                       ' ' + std::to_string(cmd.left) + ' ' + std::to_string(cmd.right) + '\n';
    std::fwrite(line.data(), 1, line.size(), stdout);
    std::fflush(stdout);
  }
  if (options_.latency > 0.0) {
    // The motor driver's dead time: the command is applied when it falls due.
    advance_to(now);
    in_flight_.push_back({now + std::chrono::duration_cast<Clock::duration>(
                                    std::chrono::duration<double>(options_.latency)),
                          cmd.left, cmd.right});
  } else {
    set_motors(cmd.left, cmd.right, "cmd");
  }
  if (!watchdog_armed_) arm_watchdog();
}

void EmulatedRobot::on_link_lost(const char* why) {
  error_code ignored;
  socket_.close(ignored);
  serial_.close(ignored);
  if (open_) trace(std::string("disconnected ") + why);
  open_ = false;
  stats_.connected = false;
  writing_ = false;
  // A firmware that notices its link is gone stops at once; the watchdog covers the rest.
  set_motors(0, 0, "link-lost");
  last_cmd_time_.reset();
  last_arrival_.reset();
  do_reconnect();
}

void EmulatedRobot::do_reconnect() {
  if (stopped_) return;
  reconnect_timer_.expires_after(options_.reconnect_delay);
  reconnect_timer_.async_wait([self = shared_from_this()](error_code ec) {
    if (!ec) self->do_connect();
  });
}

// --- physics, ENC and the watchdog -------------------------------------------------------

void EmulatedRobot::do_tick() {
  if (stopped_) return;
  const auto period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(1.0 / std::max(options_.enc_rate, 1.0)));
  // Scheduled on a fixed grid so that ENC lines keep their rate however late a tick runs.
  const auto now = Clock::now();
  auto next = tick_timer_.expiry() + period;
  if (next < now) next = now + period;
  tick_timer_.expires_at(next);
  tick_timer_.async_wait([self = shared_from_this()](error_code ec) { self->on_tick(ec); });
}

void EmulatedRobot::on_tick(error_code ec) {
  if (ec || stopped_) return;
  const auto now = Clock::now();
  advance_to(now);
  const bool muted =
      muted_ || (options_.mute_after > 0.0 &&
                 std::chrono::duration<double>(now - connected_at_).count() > options_.mute_after);
  if (open_ && !muted) {
    std::optional<std::uint32_t> seq;
    if (options_.send_seq) seq = last_seq_;
    send(api::format_enc(robot_ms(now), left_.ticks(), right_.ticks(), seq));
    if (options_.send_pose) {
      send(api::format_robot_line(
          api::PoseMessage{robot_ms(now), truth_.x, truth_.y, truth_.theta}));
    }
  }
  do_tick();
}

void EmulatedRobot::arm_watchdog() {
  if (!last_cmd_time_) return;
  watchdog_armed_ = true;
  watchdog_timer_.expires_at(*last_cmd_time_ + options_.watchdog);
  watchdog_timer_.async_wait([self = shared_from_this()](error_code ec) { self->on_watchdog(ec); });
}

void EmulatedRobot::on_watchdog(error_code ec) {
  watchdog_armed_ = false;
  if (ec || stopped_ || !last_cmd_time_) return;
  if (Clock::now() < *last_cmd_time_ + options_.watchdog) {
    arm_watchdog();  // a command came meanwhile: wait for the new deadline
    return;
  }
  if (left_.command() != 0 || right_.command() != 0) {
    ++stats_.watchdog_trips;
    set_motors(0, 0, "watchdog");
  }
}

void EmulatedRobot::set_motors(int left, int right, const char* why) {
  advance_to(Clock::now());
  // A stop (watchdog, link lost) stops at once: what was in flight is dropped.
  if (left == 0 && right == 0) in_flight_.clear();
  switch_motors(left, right, why);
}

void EmulatedRobot::switch_motors(int left, int right, const char* why) {
  const bool was_moving = left_.command() != 0 || right_.command() != 0;
  left_.set_command(left);
  right_.set_command(right);
  const bool moving = left != 0 || right != 0;
  if (moving && !moving_since_) moving_since_ = physics_time_;
  stats_.moving = moving;
  if (was_moving && !moving) {
    trace(std::string("stopped ") + why + " pose " + std::to_string(truth_.x) + ' ' +
          std::to_string(truth_.y) + ' ' + std::to_string(truth_.theta));
  }
}

void EmulatedRobot::advance_to(Clock::time_point now) {
  while (!in_flight_.empty() && in_flight_.front().due <= now) {
    const InFlight command = in_flight_.front();
    in_flight_.pop_front();
    advance_physics(command.due);
    switch_motors(command.left, command.right, "cmd");
  }
  advance_physics(now);
}

void EmulatedRobot::advance_physics(Clock::time_point now) {
  const double dt = std::chrono::duration<double>(now - physics_time_).count();
  if (dt <= 0.0) return;
  physics_time_ = now;
  const double since_moving =
      moving_since_ ? std::chrono::duration<double>(now - *moving_since_).count() : -1.0;
  if (options_.stall_after > 0.0 && since_moving >= options_.stall_after && !left_.stalled()) {
    left_.set_stalled(true);
    trace("stalled left");
  }
  const double left_ground =
      options_.slip_at > 0.0 && since_moving >= options_.slip_at ? 1.0 - options_.slip_step : 1.0;
  const double before_left = left_.angle();
  const double before_right = right_.angle();
  left_.advance(dt);
  right_.advance(dt);
  // The ground moves less than the wheels when they slip; the encoders do not see it.
  std::uniform_real_distribution<double> slip(0.0, options_.slip);
  const double d_left = (left_.angle() - before_left) * (1.0 - slip(random_)) * left_ground;
  const double d_right = (right_.angle() - before_right) * (1.0 - slip(random_));
  const double r = options_.geometry.wheel_radius;
  const double ds = r * (d_left + d_right) / 2.0;
  const double dtheta = r * (d_right - d_left) / (2.0 * options_.geometry.half_track);
  truth_.x += ds * std::cos(truth_.theta + dtheta / 2.0);
  truth_.y += ds * std::sin(truth_.theta + dtheta / 2.0);
  truth_.theta = std::remainder(truth_.theta + dtheta, 2.0 * std::numbers::pi);
}

// --- writes ------------------------------------------------------------------------------

void EmulatedRobot::send(std::string line) {
  if (!open_) return;
  if (pending_writes_.size() + line.size() > kMaxPendingWrites) return;
  pending_writes_ += line;
  if (!writing_) do_write();
}

void EmulatedRobot::do_write() {
  if (pending_writes_.empty() || !open_) {
    writing_ = false;
    return;
  }
  writing_ = true;
  write_buffer_.swap(pending_writes_);
  pending_writes_.clear();
  auto handler = [self = shared_from_this()](error_code ec, std::size_t n) {
    self->on_write(ec, n);
  };
  if (options_.serial.empty()) {
    asio::async_write(socket_, asio::buffer(write_buffer_), std::move(handler));
  } else {
    asio::async_write(serial_, asio::buffer(write_buffer_), std::move(handler));
  }
}

void EmulatedRobot::on_write(error_code ec, std::size_t) {
  writing_ = false;
  if (ec) return;  // the read side notices the lost link and reconnects
  do_write();
}

}  // namespace ddrive::emulator
