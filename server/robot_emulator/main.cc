// ddrive-robot: one or many emulated robots that dial in to ddrive-server's robot bridge.
//
//   ddrive-robot --port 9000 --count 5          five robots emu-1..emu-5 with the report's motors
//   ddrive-robot --serial /dev/pts/7 --id arm   one robot over a serial line
//   ddrive-robot --id lab-3 --key-file lab-3.key   one enrolled robot (the key from
//                                                  POST /api/v1/robots/lab-3/key)
//   ddrive-robot ... --control-stdin   faults on demand, one a line on stdin, for every robot of
//                                      the process: "mute", "unmute", "malformed N"
#include <sys/resource.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <boost/asio/io_context.hpp>
#include <boost/asio/posix/stream_descriptor.hpp>
#include <boost/asio/read_until.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/streambuf.hpp>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <sstream>
#include <thread>
#include <tuple>
#include <variant>
#include <vector>

#include "ddrive/cli/flag_table.h"
#include "ddrive/emulator/emulated_robot.h"
#include "ddrive/robot/challenge.h"

namespace {

using ddrive::emulator::EmulatedRobot;
using ddrive::emulator::RobotOptions;

// "SLOPE:L", e.g. "13:100".
bool parse_direction(const std::string& text, ddrive::MotorDirection& out) {
  std::istringstream in(text);
  double slope = 0.0;
  double deadband = 0.0;
  char colon = 0;
  if (!(in >> slope >> colon >> deadband) || colon != ':' || !in.eof()) return false;
  ddrive::MotorDirection direction{slope, deadband};
  if (ddrive::check_motor_direction(direction)) return false;
  out = direction;
  return true;
}

// A key file: "KEY" for a single robot, or lines "ID KEY" for a fleet; blank lines and lines
// starting with '#' are skipped. Keys by id, "" for the single one; an error message otherwise.
std::variant<std::map<std::string, std::string>, std::string> read_key_file(
    const std::string& path) {
  std::ifstream in(path);
  if (!in) return "cannot read " + path;
  std::map<std::string, std::string> keys;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    std::istringstream fields(line);
    std::vector<std::string> f;
    for (std::string field; fields >> field;) f.push_back(field);
    if (f.empty() || f[0].starts_with('#')) continue;
    if (f.size() > 2) return path + ":" + std::to_string(number) + ": expected KEY or ID KEY";
    keys[f.size() == 2 ? f[0] : std::string()] = f.back();
  }
  return keys;
}

struct FleetTotals {
  std::size_t robots = 0;
  std::size_t connected = 0;
  std::size_t late_robots = 0;  // robots with at least one late command or watchdog trip
  std::uint64_t commands = 0;
  std::uint64_t late_commands = 0;
  std::uint64_t watchdog_trips = 0;
  std::uint64_t max_gap_us = 0;
};

FleetTotals totals(const std::vector<std::shared_ptr<EmulatedRobot>>& robots) {
  FleetTotals t;
  t.robots = robots.size();
  for (const auto& robot : robots) {
    const auto& s = robot->stats();
    t.connected += s.connected ? 1 : 0;
    t.commands += s.commands;
    t.late_commands += s.late_commands;
    t.watchdog_trips += s.watchdog_trips;
    t.max_gap_us = std::max<std::uint64_t>(t.max_gap_us, s.max_gap_us);
    if (s.late_commands > 0 || s.watchdog_trips > 0) ++t.late_robots;
  }
  return t;
}

void print_totals(const FleetTotals& t) {
  std::printf(
      "{\"robots\": %zu, \"connected\": %zu, \"commands\": %llu, \"late_commands\": %llu, "
      "\"late_robots\": %zu, \"watchdog_trips\": %llu, \"max_gap_ms\": %.3f}\n",
      t.robots, t.connected, static_cast<unsigned long long>(t.commands),
      static_cast<unsigned long long>(t.late_commands), t.late_robots,
      static_cast<unsigned long long>(t.watchdog_trips), static_cast<double>(t.max_gap_us) / 1e3);
  std::fflush(stdout);
}

// A flag given wrong: main() prints "ddrive-robot: " and the message, and exits with 2.
struct Refusal {
  std::string message;
};

// The flags as given: the first robot's options, the process's own settings, and what is
// checked before it goes into every robot's options.
struct EmulatorFlags {
  RobotOptions base;
  int count = 1;
  int first_index = 1;
  unsigned threads = 1;
  double duration = 0.0;        // [s], 0 = until SIGINT/SIGTERM
  double stats_interval = 0.0;  // [s], 0 = only at exit
  double vary = 0.0;            // [fraction]
  double slope = 13.0;          // [counts per rad/s]
  double deadband = 100.0;      // [counts]
  std::string left_forward, left_reverse, right_forward, right_reverse;  // SLOPE:L
  double noise = base.left.noise;
  double sag = base.left.battery_sag;
  double tau = base.left.time_constant;
  std::optional<double> left_tau;
  std::optional<double> right_tau;
  double latency_ms = 0.0;
  double late_ms = 75.0;
  std::int64_t ticks_per_rev = base.left.ticks_per_rev;
  int watchdog_ms = 250;
  int reconnect_ms = 300;
  std::string key;
  std::string key_file;
  bool control_stdin = false;
  bool id_given = false;       // --id was given
  bool late_ms_given = false;  // --late-ms was given

  void add_flags(CLI::App& app);
  // After parsing: whether --id and --late-ms were given.
  void parsed(const CLI::App& app) {
    id_given = app.count("--id") > 0;
    late_ms_given = app.count("--late-ms") > 0;
  }
};

void EmulatorFlags::add_flags(CLI::App& app) {
  using ddrive::cli::kDefault;
  using ddrive::cli::kNoDefault;
  using Flag = ddrive::cli::Flag<std::string, bool, int, unsigned, double, std::optional<double>,
                                 std::int64_t, std::uint16_t, std::uint64_t>;
  const Flag flags[] = {
      {"--id", &base.id, "robot id; with --count N the ids are ID-1..ID-N", kDefault, {}, "emu"},
      {"--host", &base.host, "bridge address"},
      {"--port", &base.port, "bridge TCP port"},
      {"--serial", &base.serial, "serial device instead of TCP (e.g. /dev/ttyUSB0)", kNoDefault},
      {"--key", &key, "enrollment key (hex) of the one robot: answer the challenge", kNoDefault},
      {"--key-file", &key_file,
       "file with the key of the one robot, or lines 'ID KEY' for --count N", kNoDefault},
      {"--baud", &base.baud, "serial baud rate"},
      {"--count", &count, "robots in this process", kNoDefault, CLI::Range(1, 100000)},
      {"--first-index", &first_index, "index of the first robot id"},
      {"--threads", &threads, "I/O threads", kNoDefault, CLI::Range(1u, 64u)},
      {"--slope", &slope, "[counts per rad/s] every wheel and direction"},
      {"--deadband", &deadband, "L [counts] every wheel and direction"},
      {"--left-forward", &left_forward, "SLOPE:L for the left wheel turning forward", kNoDefault},
      {"--left-reverse", &left_reverse, "SLOPE:L for the left wheel in reverse", kNoDefault},
      {"--right-forward", &right_forward, "SLOPE:L for the right wheel forward", kNoDefault},
      {"--right-reverse", &right_reverse, "SLOPE:L for the right wheel in reverse", kNoDefault},
      {"--vary", &vary, "[fraction] spread slopes and deadbands randomly per robot", kNoDefault,
       CLI::Range(0.0, 0.3)},
      {"--ticks-per-rev", &ticks_per_rev, "encoder resolution"},
      {"--noise", &noise, "[rad/s] wheel speed noise (std dev)"},
      {"--battery-sag", &sag, "[fraction per hour of driving]"},
      {"--time-constant", &tau, "[s] motor lag"},
      {"--left-time-constant", &left_tau, "[s] the left motor's lag (else --time-constant)",
       kNoDefault, CLI::Range(0.0, 10.0)},
      {"--right-time-constant", &right_tau, "[s] the right motor's lag", kNoDefault,
       CLI::Range(0.0, 10.0)},
      {"--latency-ms", &latency_ms, "[ms] dead time from a CMD's arrival to the motors", kNoDefault,
       CLI::Range(0.0, 2000.0)},
      {"--slip", &base.slip, "[fraction] at most this share of wheel motion is lost", kNoDefault,
       CLI::Range(0.0, 0.9)},
      {"--stall-after", &base.stall_after,
       "[s] the left wheel stalls this long after the first moving command", kNoDefault},
      {"--slip-at", &base.slip_at,
       "[s] the left wheel slips from this long after the first moving command", kNoDefault},
      {"--slip-factor", &base.slip_step, "[fraction] of its ground motion then lost", kDefault,
       CLI::Range(0.0, 1.0)},
      {"--wheel-radius", &base.geometry.wheel_radius, "[m]"},
      {"--half-track", &base.geometry.half_track, "[m]"},
      {"--enc-rate", &base.enc_rate, "[Hz] ENC lines", kNoDefault, CLI::Range(1.0, 1000.0)},
      {"--watchdog-ms", &watchdog_ms, "[ms] command watchdog"},
      {"--reconnect-ms", &reconnect_ms, "[ms] wait before reconnecting"},
      {"--pose", &base.send_pose, "also send POSE lines (ground truth, as from a tracker)",
       kNoDefault},
      {"--trace", &base.trace, "print events and every command on stdout", kNoDefault},
      {"--mute-after", &base.mute_after,
       "[s] stop sending ENC lines this long after connecting (an encoder fault)", kNoDefault},
      {"--control-stdin", &control_stdin,
       "read faults from stdin, one a line: mute, unmute, malformed N", kNoDefault},
      {"--late-ms", &late_ms, "[ms] a command gap longer than this is late", kDefault, {}, "75"},
      {"--duration", &duration, "[s] exit after this long (0: on SIGINT/SIGTERM)", kNoDefault},
      {"--stats-interval", &stats_interval, "[s] print fleet statistics this often", kNoDefault},
      {"--seed", &base.seed, "random seed"},
  };
  ddrive::cli::add_flags(app, flags);
}

// The motors (--slope and --deadband, then each wheel's and direction's own map), the wheels'
// physics, the dead time, the watchdog and the reconnection delay into flags.base.
// @throws Refusal for a motor map or an encoder resolution out of range, or --serial with
// more than one robot.
void apply_physics(EmulatorFlags& flags) {
  RobotOptions& base = flags.base;
  const ddrive::WheelMotor motor{{flags.slope, flags.deadband}, {flags.slope, flags.deadband}};
  if (const auto problem = ddrive::check_motor_direction(motor.forward)) {
    throw Refusal{"--slope/--deadband: " + problem->reason};
  }
  ddrive::WheelMotor left = motor;
  ddrive::WheelMotor right = motor;
  const std::tuple<const std::string*, ddrive::MotorDirection*, const char*> maps[] = {
      {&flags.left_forward, &left.forward, "--left-forward"},
      {&flags.left_reverse, &left.reverse, "--left-reverse"},
      {&flags.right_forward, &right.forward, "--right-forward"},
      {&flags.right_reverse, &right.reverse, "--right-reverse"}};
  for (const auto& [text, target, name] : maps) {
    if (!text->empty() && !parse_direction(*text, *target)) {
      throw Refusal{std::string(name) + ": expected SLOPE:L with slope > 0, 0 <= L < 255"};
    }
  }
  if (flags.ticks_per_rev <= 0 || flags.ticks_per_rev > ddrive::api::kMaxTicksPerRev) {
    throw Refusal{"--ticks-per-rev out of range"};
  }
  if (!base.serial.empty() && flags.count != 1) {
    throw Refusal{"--serial drives one robot (--count 1)"};
  }
  for (auto* physics : {&base.left, &base.right}) {
    physics->noise = flags.noise;
    physics->battery_sag = flags.sag;
    physics->time_constant = flags.tau;
    physics->ticks_per_rev = flags.ticks_per_rev;
  }
  if (flags.left_tau) base.left.time_constant = *flags.left_tau;
  if (flags.right_tau) base.right.time_constant = *flags.right_tau;
  base.latency = flags.latency_ms / 1000.0;
  if (flags.late_ms_given) base.late_gap = flags.late_ms / 1000.0;
  base.left.motor = left;
  base.right.motor = right;
  base.watchdog = std::chrono::milliseconds(flags.watchdog_ms);
  base.reconnect_delay = std::chrono::milliseconds(flags.reconnect_ms);
}

// The keys by robot id from --key or --key-file; "" is the key of a single robot.
// @throws Refusal for both flags, a key file that cannot be read, or one key for many robots.
std::map<std::string, std::string> read_keys(const EmulatorFlags& flags) {
  std::map<std::string, std::string> keys;
  if (!flags.key.empty() && !flags.key_file.empty()) {
    throw Refusal{"--key or --key-file, not both"};
  }
  if (!flags.key.empty()) keys[""] = flags.key;
  if (!flags.key_file.empty()) {
    auto read = read_key_file(flags.key_file);
    if (const auto* error = std::get_if<std::string>(&read)) {
      throw Refusal{"--key-file: " + *error};
    }
    keys = std::get<0>(std::move(read));
  }
  if (keys.contains("") && flags.count != 1) {
    throw Refusal{"one key is one robot's: with --count N give a --key-file with lines 'ID KEY'"};
  }
  return keys;
}

// Every robot's options: its id (ID-i, or ID alone for one robot given --id), seed and key,
// and with --vary its motor maps spread at random.
// @throws Refusal for a robot the keys have none for, or a key that is not hex of 16 bytes.
std::vector<RobotOptions> fleet_options(const EmulatorFlags& flags,
                                        const std::map<std::string, std::string>& keys) {
  const RobotOptions& base = flags.base;
  const std::string prefix = flags.id_given ? base.id : "emu";
  std::vector<RobotOptions> fleet;
  std::mt19937_64 spread(base.seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int i = 0; i < flags.count; ++i) {
    RobotOptions options = base;
    options.id = (flags.id_given && flags.count == 1)
                     ? prefix
                     : prefix + '-' + std::to_string(flags.first_index + i);
    options.seed = base.seed * 7919 + static_cast<std::uint64_t>(i);
    if (!keys.empty()) {
      auto it = keys.find(options.id);
      if (it == keys.end()) it = keys.find("");
      if (it == keys.end()) throw Refusal{"no key for " + options.id + " in " + flags.key_file};
      options.key = ddrive::robot::decode_key(it->second);
      if (!options.key) {
        throw Refusal{"the key of " + options.id + " is not hex of at least 16 bytes"};
      }
    }
    if (flags.vary > 0.0) {
      for (auto* direction : {&options.left.motor.forward, &options.left.motor.reverse,
                              &options.right.motor.forward, &options.right.motor.reverse}) {
        direction->slope *= 1.0 + flags.vary * unit(spread);
        direction->deadband =
            std::clamp(direction->deadband * (1.0 + flags.vary * unit(spread)), 0.0, 250.0);
      }
    }
    fleet.push_back(std::move(options));
  }
  return fleet;
}

// One socket per robot: a fleet needs more descriptors than the usual soft limit.
void raise_file_limit() {
  if (rlimit limit{}; ::getrlimit(RLIMIT_NOFILE, &limit) == 0 && limit.rlim_cur < limit.rlim_max) {
    limit.rlim_cur = limit.rlim_max;
    ::setrlimit(RLIMIT_NOFILE, &limit);
  }
}

std::chrono::steady_clock::duration as_duration(double s) {
  return std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(s));
}

// The process's event loop around its robots: SIGINT/SIGTERM or --duration end it, SIGUSR1
// starts the statistics afresh, --stats-interval prints them, --control-stdin reads faults.
class FleetLoop {
 public:
  FleetLoop(boost::asio::io_context& ioc, std::vector<std::shared_ptr<EmulatedRobot>>& robots)
      : robots_(robots),
        signals_(ioc, SIGINT, SIGTERM),
        reset_signal_(ioc, SIGUSR1),
        end_timer_(ioc),
        stats_timer_(ioc),
        control_(ioc) {}

  // Arms the end (on a signal, or after `duration` [s] when > 0), the statistics' reset and
  // printing (every `stats_interval` [s] when > 0), and the control channel on stdin.
  void arm(double duration, double stats_interval, bool control_stdin) {
    signals_.async_wait([this](boost::system::error_code ec, int) {
      if (!ec) finish();
    });
    if (duration > 0.0) {
      end_timer_.expires_after(as_duration(duration));
      end_timer_.async_wait([this](boost::system::error_code ec) {
        if (!ec) finish();
      });
    }
    arm_reset();
    stats_interval_ = stats_interval;
    arm_stats();
    if (control_stdin) {
      control_.assign(::dup(STDIN_FILENO));
      read_control();
    }
  }

 private:
  void finish() {
    for (auto& robot : robots_) robot->stop();
    boost::system::error_code ignored;
    control_.close(ignored);
    signals_.cancel();
    reset_signal_.cancel();
    end_timer_.cancel();
    stats_timer_.cancel();
  }
  // SIGUSR1 starts the statistics afresh: a benchmark measures from there.
  void arm_reset() {
    reset_signal_.async_wait([this](boost::system::error_code ec, int) {
      if (ec) return;
      for (auto& robot : robots_) robot->reset_stats();
      arm_reset();
    });
  }
  void arm_stats() {
    if (stats_interval_ <= 0.0) return;
    stats_timer_.expires_after(as_duration(stats_interval_));
    stats_timer_.async_wait([this](boost::system::error_code ec) {
      if (ec) return;
      print_totals(totals(robots_));
      arm_stats();
    });
  }
  // The control channel: a line at a time from stdin, until it closes.
  void read_control() {
    boost::asio::async_read_until(
        control_, control_buffer_, '\n', [this](boost::system::error_code ec, std::size_t n) {
          if (ec) return;
          std::istringstream line(std::string(
              boost::asio::buffers_begin(control_buffer_.data()),
              boost::asio::buffers_begin(control_buffer_.data()) + static_cast<std::ptrdiff_t>(n)));
          control_buffer_.consume(n);
          std::string verb;
          int lines = 0;
          line >> verb;
          for (auto& robot : robots_) {
            if (verb == "mute") robot->set_muted(true);
            if (verb == "unmute") robot->set_muted(false);
            if (verb == "malformed" && (line >> lines) && lines > 0) robot->send_malformed(lines);
          }
          read_control();
        });
  }

  std::vector<std::shared_ptr<EmulatedRobot>>& robots_;
  boost::asio::signal_set signals_;
  boost::asio::signal_set reset_signal_;
  boost::asio::steady_timer end_timer_;
  boost::asio::steady_timer stats_timer_;
  boost::asio::posix::stream_descriptor control_;
  boost::asio::streambuf control_buffer_{256};  // [bytes], a longer line ends the channel
  double stats_interval_ = 0.0;                 // [s]
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"ddrive-robot: emulated differential-drive robots for the ddrive robot bridge"};
  EmulatorFlags flags;
  flags.add_flags(app);
  CLI11_PARSE(app, argc, argv);
  flags.parsed(app);

  std::vector<RobotOptions> fleet;
  try {
    apply_physics(flags);
    fleet = fleet_options(flags, read_keys(flags));
  } catch (const Refusal& refusal) {
    std::cerr << "ddrive-robot: " << refusal.message << '\n';
    return 2;
  }

  raise_file_limit();
  boost::asio::io_context ioc;
  std::vector<std::shared_ptr<EmulatedRobot>> robots;
  for (RobotOptions& options : fleet) {
    robots.push_back(std::make_shared<EmulatedRobot>(ioc, std::move(options)));
  }
  for (auto& robot : robots) robot->start();
  FleetLoop loop(ioc, robots);
  loop.arm(flags.duration, flags.stats_interval, flags.control_stdin);

  std::vector<std::thread> pool;
  for (unsigned i = 1; i < flags.threads; ++i) pool.emplace_back([&ioc] { ioc.run(); });
  ioc.run();
  for (auto& thread : pool) thread.join();
  if (!flags.base.trace || flags.stats_interval > 0.0) print_totals(totals(robots));
  return 0;
}
