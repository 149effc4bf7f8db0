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
#include <variant>
#include <vector>

#include "ddrive/robot/challenge.h"
#include "emulated_robot.h"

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

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"ddrive-robot: emulated differential-drive robots for the ddrive robot bridge"};
  RobotOptions base;
  int count = 1;
  int first_index = 1;
  unsigned threads = 1;
  double duration = 0.0;        // [s], 0 = until SIGINT/SIGTERM
  double stats_interval = 0.0;  // [s], 0 = only at exit
  double vary = 0.0;            // [fraction]
  double slope = 13.0;
  double deadband = 100.0;
  std::string left_forward, left_reverse, right_forward, right_reverse;
  double noise = base.left.noise;
  double sag = base.left.battery_sag;
  double tau = base.left.time_constant;
  std::optional<double> left_tau;
  std::optional<double> right_tau;
  double latency_ms = 0.0;
  std::int64_t ticks_per_rev = base.left.ticks_per_rev;
  int watchdog_ms = 250;
  int reconnect_ms = 300;
  std::string key;
  std::string key_file;
  bool control_stdin = false;

  app.add_option("--id", base.id, "robot id; with --count N the ids are ID-1..ID-N")
      ->default_str("emu");
  app.add_option("--host", base.host, "bridge address")->capture_default_str();
  app.add_option("--port", base.port, "bridge TCP port")->capture_default_str();
  app.add_option("--serial", base.serial, "serial device instead of TCP (e.g. /dev/ttyUSB0)");
  app.add_option("--key", key, "enrollment key (hex) of the one robot: answer the challenge");
  app.add_option("--key-file", key_file,
                 "file with the key of the one robot, or lines 'ID KEY' for --count N");
  app.add_option("--baud", base.baud, "serial baud rate")->capture_default_str();
  app.add_option("--count", count, "robots in this process")->check(CLI::Range(1, 100000));
  app.add_option("--first-index", first_index, "index of the first robot id")
      ->capture_default_str();
  app.add_option("--threads", threads, "I/O threads")->check(CLI::Range(1u, 64u));
  app.add_option("--slope", slope, "[counts per rad/s] every wheel and direction")
      ->capture_default_str();
  app.add_option("--deadband", deadband, "L [counts] every wheel and direction")
      ->capture_default_str();
  app.add_option("--left-forward", left_forward, "SLOPE:L for the left wheel turning forward");
  app.add_option("--left-reverse", left_reverse, "SLOPE:L for the left wheel in reverse");
  app.add_option("--right-forward", right_forward, "SLOPE:L for the right wheel forward");
  app.add_option("--right-reverse", right_reverse, "SLOPE:L for the right wheel in reverse");
  app.add_option("--vary", vary, "[fraction] spread slopes and deadbands randomly per robot")
      ->check(CLI::Range(0.0, 0.3));
  app.add_option("--ticks-per-rev", ticks_per_rev, "encoder resolution")->capture_default_str();
  app.add_option("--noise", noise, "[rad/s] wheel speed noise (std dev)")->capture_default_str();
  app.add_option("--battery-sag", sag, "[fraction per hour of driving]")->capture_default_str();
  app.add_option("--time-constant", tau, "[s] motor lag")->capture_default_str();
  app.add_option("--left-time-constant", left_tau,
                 "[s] the left motor's lag (else --time-constant)")
      ->check(CLI::Range(0.0, 10.0));
  app.add_option("--right-time-constant", right_tau, "[s] the right motor's lag")
      ->check(CLI::Range(0.0, 10.0));
  app.add_option("--latency-ms", latency_ms, "[ms] dead time from a CMD's arrival to the motors")
      ->check(CLI::Range(0.0, 2000.0));
  app.add_option("--slip", base.slip, "[fraction] at most this share of wheel motion is lost")
      ->check(CLI::Range(0.0, 0.9));
  app.add_option("--stall-after", base.stall_after,
                 "[s] the left wheel stalls this long after the first moving command");
  app.add_option("--slip-at", base.slip_at,
                 "[s] the left wheel slips from this long after the first moving command");
  app.add_option("--slip-factor", base.slip_step, "[fraction] of its ground motion then lost")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  app.add_option("--wheel-radius", base.geometry.wheel_radius, "[m]")->capture_default_str();
  app.add_option("--half-track", base.geometry.half_track, "[m]")->capture_default_str();
  app.add_option("--enc-rate", base.enc_rate, "[Hz] ENC lines")->check(CLI::Range(1.0, 1000.0));
  app.add_option("--watchdog-ms", watchdog_ms, "[ms] command watchdog")->capture_default_str();
  app.add_option("--reconnect-ms", reconnect_ms, "[ms] wait before reconnecting")
      ->capture_default_str();
  app.add_flag("--pose", base.send_pose, "also send POSE lines (ground truth, as from a tracker)");
  app.add_flag("--trace", base.trace, "print events and every command on stdout");
  app.add_option("--mute-after", base.mute_after,
                 "[s] stop sending ENC lines this long after connecting (an encoder fault)");
  app.add_flag("--control-stdin", control_stdin,
               "read faults from stdin, one a line: mute, unmute, malformed N");
  app.add_option("--late-ms", base.late_gap, "[s] a command gap longer than this is late")
      ->transform([](std::string s) { return std::to_string(std::stod(s) / 1000.0); })
      ->default_str("75");
  app.add_option("--duration", duration, "[s] exit after this long (0: on SIGINT/SIGTERM)");
  app.add_option("--stats-interval", stats_interval, "[s] print fleet statistics this often");
  app.add_option("--seed", base.seed, "random seed")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  ddrive::WheelMotor motor{{slope, deadband}, {slope, deadband}};
  if (ddrive::check_motor_direction(motor.forward)) {
    std::cerr << "ddrive-robot: --slope/--deadband: "
              << ddrive::check_motor_direction(motor.forward)->reason << '\n';
    return 2;
  }
  ddrive::WheelMotor left = motor;
  ddrive::WheelMotor right = motor;
  for (auto [text, target, name] :
       {std::tuple{&left_forward, &left.forward, "--left-forward"},
        std::tuple{&left_reverse, &left.reverse, "--left-reverse"},
        std::tuple{&right_forward, &right.forward, "--right-forward"},
        std::tuple{&right_reverse, &right.reverse, "--right-reverse"}}) {
    if (!text->empty() && !parse_direction(*text, *target)) {
      std::cerr << "ddrive-robot: " << name << ": expected SLOPE:L with slope > 0, 0 <= L < 255\n";
      return 2;
    }
  }
  if (ticks_per_rev <= 0 || ticks_per_rev > ddrive::api::kMaxTicksPerRev) {
    std::cerr << "ddrive-robot: --ticks-per-rev out of range\n";
    return 2;
  }
  if (!base.serial.empty() && count != 1) {
    std::cerr << "ddrive-robot: --serial drives one robot (--count 1)\n";
    return 2;
  }
  for (auto* physics : {&base.left, &base.right}) {
    physics->noise = noise;
    physics->battery_sag = sag;
    physics->time_constant = tau;
    physics->ticks_per_rev = ticks_per_rev;
  }
  if (left_tau) base.left.time_constant = *left_tau;
  if (right_tau) base.right.time_constant = *right_tau;
  base.latency = latency_ms / 1000.0;
  base.left.motor = left;
  base.right.motor = right;
  base.watchdog = std::chrono::milliseconds(watchdog_ms);
  base.reconnect_delay = std::chrono::milliseconds(reconnect_ms);
  const bool id_given = app.count("--id") > 0;
  const std::string prefix = id_given ? base.id : "emu";
  // Keys by robot id; "" is the key of a single robot.
  std::map<std::string, std::string> keys;
  if (!key.empty() && !key_file.empty()) {
    std::cerr << "ddrive-robot: --key or --key-file, not both\n";
    return 2;
  }
  if (!key.empty()) keys[""] = key;
  if (!key_file.empty()) {
    auto read = read_key_file(key_file);
    if (const auto* error = std::get_if<std::string>(&read)) {
      std::cerr << "ddrive-robot: --key-file: " << *error << '\n';
      return 2;
    }
    keys = std::get<0>(std::move(read));
  }
  if (keys.contains("") && count != 1) {
    std::cerr << "ddrive-robot: one key is one robot's: with --count N give a --key-file with "
                 "lines 'ID KEY'\n";
    return 2;
  }

  // One socket per robot: a fleet needs more descriptors than the usual soft limit.
  if (rlimit limit{}; ::getrlimit(RLIMIT_NOFILE, &limit) == 0 && limit.rlim_cur < limit.rlim_max) {
    limit.rlim_cur = limit.rlim_max;
    ::setrlimit(RLIMIT_NOFILE, &limit);
  }
  boost::asio::io_context ioc;
  std::vector<std::shared_ptr<EmulatedRobot>> robots;
  std::mt19937_64 spread(base.seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int i = 0; i < count; ++i) {
    RobotOptions options = base;
    options.id = (id_given && count == 1) ? prefix : prefix + '-' + std::to_string(first_index + i);
    options.seed = base.seed * 7919 + static_cast<std::uint64_t>(i);
    if (!keys.empty()) {
      auto it = keys.find(options.id);
      if (it == keys.end()) it = keys.find("");
      if (it == keys.end()) {
        std::cerr << "ddrive-robot: no key for " << options.id << " in " << key_file << '\n';
        return 2;
      }
      options.key = ddrive::robot::decode_key(it->second);
      if (!options.key) {
        std::cerr << "ddrive-robot: the key of " << options.id
                  << " is not hex of at least 16 bytes\n";
        return 2;
      }
    }
    if (vary > 0.0) {
      for (auto* direction : {&options.left.motor.forward, &options.left.motor.reverse,
                              &options.right.motor.forward, &options.right.motor.reverse}) {
        direction->slope *= 1.0 + vary * unit(spread);
        direction->deadband =
            std::clamp(direction->deadband * (1.0 + vary * unit(spread)), 0.0, 250.0);
      }
    }
    robots.push_back(std::make_shared<EmulatedRobot>(ioc, std::move(options)));
  }
  for (auto& robot : robots) robot->start();

  boost::asio::signal_set signals(ioc, SIGINT, SIGTERM);
  boost::asio::signal_set reset_signal(ioc, SIGUSR1);
  boost::asio::steady_timer end_timer(ioc);
  boost::asio::steady_timer stats_timer(ioc);
  boost::asio::posix::stream_descriptor control(ioc);
  boost::asio::streambuf control_buffer(256);  // [bytes], a longer line ends the channel
  auto finish = [&] {
    for (auto& robot : robots) robot->stop();
    boost::system::error_code ignored;
    control.close(ignored);
    signals.cancel();
    reset_signal.cancel();
    end_timer.cancel();
    stats_timer.cancel();
  };
  signals.async_wait([&](boost::system::error_code ec, int) {
    if (!ec) finish();
  });
  if (duration > 0.0) {
    end_timer.expires_after(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(duration)));
    end_timer.async_wait([&](boost::system::error_code ec) {
      if (!ec) finish();
    });
  }
  // SIGUSR1 starts the statistics afresh: a benchmark measures from there.
  std::function<void()> arm_reset = [&] {
    reset_signal.async_wait([&](boost::system::error_code ec, int) {
      if (ec) return;
      for (auto& robot : robots) robot->reset_stats();
      arm_reset();
    });
  };
  arm_reset();
  std::function<void()> arm_stats = [&] {
    if (stats_interval <= 0.0) return;
    stats_timer.expires_after(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(stats_interval)));
    stats_timer.async_wait([&](boost::system::error_code ec) {
      if (ec) return;
      print_totals(totals(robots));
      arm_stats();
    });
  };
  arm_stats();

  // The control channel: a line at a time from stdin, until it closes.
  std::function<void()> read_control = [&] {
    boost::asio::async_read_until(
        control, control_buffer, '\n', [&](boost::system::error_code ec, std::size_t n) {
          if (ec) return;
          std::istringstream line(std::string(
              boost::asio::buffers_begin(control_buffer.data()),
              boost::asio::buffers_begin(control_buffer.data()) + static_cast<std::ptrdiff_t>(n)));
          control_buffer.consume(n);
          std::string verb;
          int lines = 0;
          line >> verb;
          for (auto& robot : robots) {
            if (verb == "mute") robot->set_muted(true);
            if (verb == "unmute") robot->set_muted(false);
            if (verb == "malformed" && (line >> lines) && lines > 0) robot->send_malformed(lines);
          }
          read_control();
        });
  };
  if (control_stdin) {
    control.assign(::dup(STDIN_FILENO));
    read_control();
  }

  std::vector<std::thread> pool;
  for (unsigned i = 1; i < threads; ++i) pool.emplace_back([&ioc] { ioc.run(); });
  ioc.run();
  for (auto& thread : pool) thread.join();
  if (!base.trace || stats_interval > 0.0) print_totals(totals(robots));
  return 0;
}
