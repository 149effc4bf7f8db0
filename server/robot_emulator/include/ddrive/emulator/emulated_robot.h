// An emulated differential-drive robot speaking the line protocol (api/robot-protocol.md) over
// TCP or a serial port: HELLO (with a key, in answer to the server's CHALLENGE), CMD in, ENC
// out at its own rate, the 250 ms command watchdog, and reconnection when the link drops or
// the server refuses it.
#pragma once

#include <atomic>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/serial_port.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "ddrive/api/robot_protocol.h"
#include "ddrive/core/types.h"
#include "ddrive/emulator/emulated_wheel.h"

namespace ddrive::emulator {

struct RobotOptions {
  std::string id = "emu-1";
  // Where to connect: a TCP host and port, or a serial device when `serial` is set.
  std::string host = "127.0.0.1";
  std::uint16_t port = 9000;
  std::string serial;
  unsigned baud = 115200;
  // The enrollment key: HELLO waits for CHALLENGE and carries AUTH. Without one, HELLO goes at
  // once, without AUTH.
  std::optional<std::vector<unsigned char>> key;

  WheelPhysics left;
  WheelPhysics right;
  RobotGeometry geometry;  // sent in HELLO; used for the ground-truth pose
  double slip = 0.0;       // [fraction], at most this share of each wheel's motion is lost
  double enc_rate = 50.0;  // [Hz], ENC lines
  std::chrono::milliseconds watchdog{250};  // motors stop when no CMD came for this long
  std::chrono::milliseconds reconnect_delay{300};
  bool send_pose = false;   // also send POSE lines with the ground-truth pose
  bool send_seq = true;     // append the last applied CMD seq to ENC lines
  bool trace = false;       // print events and every CMD on stdout
  double mute_after = 0.0;  // [s], >0: ENC lines stop this long after connecting (a fault)
  double late_gap = 0.075;  // [s], a CMD arriving longer than this after the previous is late
  double latency = 0.0;     // [s], a CMD reaches the motors this long after it arrives
  // Faults for the twin to find, timed from the first moving command after connecting:
  // >0, the left wheel stalls (stops turning, the encoder sees it) this long after it;
  double stall_after = 0.0;  // [s]
  // >0, from this long after it the left wheel's ground motion loses `slip_step` of the
  // wheel's (the encoder does not see it; POSE lines do).
  double slip_at = 0.0;    // [s]
  double slip_step = 0.3;  // [fraction]
  std::uint64_t seed = 1;
};

// Counters the fleet reports; written on the robot's strand, read from anywhere.
struct RobotStats {
  std::atomic<std::uint64_t> commands{0};
  std::atomic<std::uint64_t> late_commands{0};
  std::atomic<std::uint64_t> max_gap_us{0};
  std::atomic<std::uint64_t> watchdog_trips{0};
  std::atomic<std::uint64_t> connects{0};
  std::atomic<std::uint64_t> refusals{0};  // ERR lines from the server
  std::atomic<bool> connected{false};
  std::atomic<bool> moving{false};
};

class EmulatedRobot : public std::enable_shared_from_this<EmulatedRobot> {
 public:
  using Clock = std::chrono::steady_clock;

  EmulatedRobot(boost::asio::io_context& ioc, RobotOptions options);

  void start();
  // Stops the motors, closes the link and ends every timer.
  void stop();

  const RobotStats& stats() const { return stats_; }
  // Starts the command statistics afresh (a benchmark's measurement window).
  void reset_stats();
  const std::string& id() const { return options_.id; }
  // Faults on demand (a test's control channel): ENC lines stop while muted (as with
  // `mute_after`); `send_malformed` writes `count` lines the protocol drops and counts
  // (unknown verbs, bad numbers, binary bytes, an overlong line) between the robot's own.
  void set_muted(bool muted);
  void send_malformed(int count);

 private:
  void do_connect();
  void on_connect(boost::system::error_code ec);
  void do_read();
  void on_read(boost::system::error_code ec, std::size_t bytes);
  void on_readable(boost::system::error_code ec);
  void on_line(std::string_view line);
  void send_hello(const std::string& nonce);
  void apply_command(const api::CmdMessage& cmd);
  void on_link_lost(const char* why);
  void do_reconnect();

  void do_tick();
  void on_tick(boost::system::error_code ec);
  void arm_watchdog();
  void on_watchdog(boost::system::error_code ec);

  void set_motors(int left, int right, const char* why);
  void switch_motors(int left, int right, const char* why);
  // The physics up to `now`, with the commands in flight applied when they fall due.
  void advance_to(Clock::time_point now);
  void advance_physics(Clock::time_point now);
  void send(std::string line);
  void do_write();
  void on_write(boost::system::error_code ec, std::size_t bytes);
  void trace(const std::string& event) const;
  std::int64_t robot_ms(Clock::time_point now) const;

  RobotOptions options_;
  boost::asio::strand<boost::asio::io_context::executor_type> strand_;
  boost::asio::ip::tcp::socket socket_;
  boost::asio::serial_port serial_;
  boost::asio::steady_timer tick_timer_;
  boost::asio::steady_timer watchdog_timer_;
  boost::asio::steady_timer reconnect_timer_;
  bool open_ = false;
  bool stopped_ = false;
  bool watchdog_armed_ = false;
  bool muted_ = false;
  std::array<char, 512> read_buffer_{};
  api::LineSplitter splitter_;
  std::string write_buffer_;    // being written
  std::string pending_writes_;  // queued behind it
  bool writing_ = false;

  EmulatedWheel left_;
  EmulatedWheel right_;
  Pose truth_;  // ground truth, with slip
  std::mt19937_64 random_;
  Clock::time_point start_time_;
  Clock::time_point physics_time_;
  // Commands that arrived but not yet reached the motors (options_.latency): due, left, right.
  struct InFlight {
    Clock::time_point due;
    int left = 0;
    int right = 0;
  };
  std::deque<InFlight> in_flight_;
  Clock::time_point connected_at_;
  std::optional<Clock::time_point> moving_since_;  // the first moving command since connecting
  std::optional<Clock::time_point> last_cmd_time_;
  std::optional<double> arrival_;       // [s], kernel receive time of the bytes being parsed
  std::optional<double> last_arrival_;  // [s], of the previous command
  bool last_arrival_kernel_ = false;    // on the kernel's clock
  std::optional<std::uint32_t> last_seq_;
  RobotStats stats_;
};

}  // namespace ddrive::emulator
