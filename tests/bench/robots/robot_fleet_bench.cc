// How many emulated robots one ddrive-server drives at 20 Hz with every command on time.
//
// For each fleet size N: a ddrive-server, one ddrive-robot process emulating N robots (on the
// same machine), N sessions each bound to a robot and started at 1x on a long trajectory.
// After a warm-up the emulators' statistics are reset (SIGUSR1) and a window is measured: a
// command is late when it arrives more than --late-ms after the previous one (75 ms = 1.5
// steps), and a robot is on time when none of its commands was late and its watchdog never
// fired. A size passes when every robot is on time and the commands add up to N x 20 Hz.
// With --streams M, the streaming load client runs beside the fleet on the same server: M
// simulated sessions at 1x with one WebSocket stream each, through the warm-up and the window
// (a supervised fleet with its dashboards open); its frames lost and lateness are reported.
// --rounds R runs each size R times (a size holds when it passes in every round).
//
//   robot_fleet_bench [--counts 100,250,500,750,1000] [--window 10] [--warmup 3]
//                     [--streams 0] [--rounds 1]
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "robot_test_util.h"

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using ddrive::test::Child;
using ddrive::test::http;
using nlohmann::json;

const std::string kToken = "fleet-bench-token-0123456789abcdef";

struct Outcome {
  int robots = 0;
  int connected = 0;
  long commands = 0;
  long expected = 0;
  long late_commands = 0;
  long late_robots = 0;
  long watchdog_trips = 0;
  double max_gap_ms = 0.0;
  long stream_frames = 0;  // of the streaming load beside the fleet, when there is one
  long stream_lost = 0;
  double stream_p99_ms = 0.0;
  bool ok = false;
};

// Seconds the streaming load needs to create its sessions and start every stream.
constexpr double kStreamStartup = 4.0;  // [s]

// The flags, as the usage above says.
struct Options {
  std::vector<int> counts = {100, 250, 500, 750, 1000};
  double window = 10.0;  // [s]
  double warmup = 3.0;   // [s]
  int streams = 0;
  int rounds = 1;
};

Options parse_options(int argc, char** argv) {
  Options options;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--counts") {
      options.counts.clear();
      std::stringstream in(argv[i + 1]);
      for (std::string item; std::getline(in, item, ',');)
        options.counts.push_back(std::stoi(item));
    } else if (flag == "--window") {
      options.window = std::stod(argv[i + 1]);
    } else if (flag == "--warmup") {
      options.warmup = std::stod(argv[i + 1]);
    } else if (flag == "--streams") {
      options.streams = std::stoi(argv[i + 1]);
    } else if (flag == "--rounds") {
      options.rounds = std::stoi(argv[i + 1]);
    }
  }
  return options;
}

json get(std::uint16_t port, const std::string& target) {
  return json::parse(http(port, "GET", target, kToken).body, nullptr, false);
}

// The server's two listening lines: its HTTP port (0 when it did not say) and its robot port
// (empty when it did not say).
std::pair<std::uint16_t, std::string> listening_ports(Child& server) {
  std::uint16_t port = 0;
  std::string robot_port;
  if (const auto line = server.line(10s); line && line->find("127.0.0.1:") != std::string::npos) {
    port = static_cast<std::uint16_t>(std::stoi(line->substr(line->find("127.0.0.1:") + 10)));
  }
  if (const auto line = server.line(5s); line && line->rfind(':') != std::string::npos) {
    robot_port = line->substr(line->rfind(':') + 1);
  }
  return {port, robot_port};
}

// How many robots are connected once `count` are, or a minute has passed.
int wait_connected(std::uint16_t port, int count) {
  int connected = 0;
  ddrive::test::eventually(
      [&] {
        connected = 0;
        const json robots = get(port, "/api/v1/robots");  // kept: the loop's range lives in it
        for (const auto& robot : robots["robots"]) {
          connected += robot.value("connected", false) ? 1 : 0;
        }
        return connected == count;
      },
      60s);
  return connected;
}

// A figure-8 session on each of emu-1 .. emu-<count>, bound and started at 1x; false (and a
// line on stderr) at the first refusal.
bool start_sessions(std::uint16_t port, int count) {
  json config;
  const json presets = get(port, "/api/v1/presets");
  for (const auto& p : presets["presets"]) {
    if (p["name"] == "figure8") config = p["config"];
  }
  config["duration"] = 600;  // runs through the whole window
  const std::string body = config.dump();
  for (int i = 1; i <= count; ++i) {
    const auto created = http(port, "POST", "/api/v1/sessions", kToken, body);
    const std::string id = json::parse(created.body, nullptr, false).value("id", "");
    const std::string robot = "emu-" + std::to_string(i);
    const auto bound = http(port, "POST", "/api/v1/sessions/" + id + "/bind", kToken,
                            json{{"robot", robot}}.dump());
    const auto started = http(port, "POST", "/api/v1/sessions/" + id + "/start", kToken, "{}");
    if (created.status != 201 || bound.status != 200 || started.status != 200) {
      std::fprintf(stderr, "session %d: %d %d %d %s\n", i, created.status, bound.status,
                   started.status, bound.body.c_str());
      return false;
    }
  }
  return true;
}

// The emulators' last statistics line of the window (printed once a second, counted from the
// reset), into `outcome`.
void measure_window(Child& fleet, double window, Outcome& outcome) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(window);
  std::string last;
  while (std::chrono::steady_clock::now() < end) {
    if (auto line = fleet.line(std::chrono::duration_cast<std::chrono::milliseconds>(
            end - std::chrono::steady_clock::now()))) {
      last = *line;
    }
  }
  const json stats = json::parse(last, nullptr, false);
  if (stats.is_object()) {
    outcome.commands = stats.value("commands", 0L);
    outcome.late_commands = stats.value("late_commands", 0L);
    outcome.late_robots = stats.value("late_robots", 0L);
    outcome.watchdog_trips = stats.value("watchdog_trips", 0L);
    outcome.max_gap_ms = stats.value("max_gap_ms", 0.0);
  }
}

// The streaming load's report line (the first with "frames"), into `outcome`.
void read_load_report(Child& load, Outcome& outcome) {
  while (auto line = load.line(60s)) {
    const json report = json::parse(*line, nullptr, false);
    if (!report.is_object() || !report.contains("frames")) continue;
    outcome.stream_frames = report.value("frames", 0L);
    outcome.stream_lost = report.value("lost", 0L) + report.value("missing", 0L);
    if (report.contains("lateness_ms")) {
      outcome.stream_p99_ms = report["lateness_ms"].value("p99", 0.0);
    }
    break;
  }
}

Outcome run(int count, double warmup, double window, int streams) {
  Outcome outcome;
  outcome.robots = count;
  std::random_device random;
  const fs::path dir = fs::temp_directory_path() / ("ddrive-fleet-" + std::to_string(random()));
  fs::create_directories(dir);
  Child server({DDRIVE_SERVER_EXE, "--port", "0", "--robot-port", "0", "--token", kToken,
                "--data-dir", (dir / "data").string(), "--log-level", "warn", "--max-sessions",
                std::to_string(count + streams + 10), "--max-connections",
                std::to_string(count + streams + 100), "--rate-limit", "0"});
  const auto [port, robot_port] = listening_ports(server);
  if (port == 0 || robot_port.empty()) {
    std::fprintf(stderr, "the server did not start\n");
    return outcome;
  }
  Child fleet({DDRIVE_ROBOT_EXE, "--port", robot_port, "--count", std::to_string(count),
               "--stats-interval", "1", "--late-ms", "75", "--reconnect-ms", "200"});
  outcome.connected = wait_connected(port, count);
  if (outcome.connected != count) {
    std::fprintf(stderr, "only %d of %d robots connected\n", outcome.connected, count);
    return outcome;
  }
  if (!start_sessions(port, count)) return outcome;
  std::unique_ptr<Child> load;
  if (streams > 0) {
    // Its sessions run through the warm-up and the window and end a second after it.
    const double duration = kStreamStartup + warmup + window + 1.0;
    load = std::make_unique<Child>(std::vector<std::string>{
        DDRIVE_STREAM_LOAD_EXE, "--port", std::to_string(port), "--token", kToken, "--sessions",
        std::to_string(streams), "--duration", std::to_string(duration), "--server-pid",
        std::to_string(server.pid())});
    std::this_thread::sleep_for(std::chrono::duration<double>(kStreamStartup));
  }
  std::this_thread::sleep_for(std::chrono::duration<double>(warmup));
  fleet.kill(SIGUSR1);
  measure_window(fleet, window, outcome);
  // The last statistics line was printed up to a second before the window's end.
  outcome.expected = static_cast<long>(count * 20.0 * (window - 1.0));
  outcome.ok = outcome.late_commands == 0 && outcome.watchdog_trips == 0 &&
               outcome.commands >= outcome.expected;
  if (load) read_load_report(*load, outcome);
  fleet.kill(SIGTERM);
  fleet.wait();
  server.kill(SIGTERM);
  server.wait(20s);
  fs::remove_all(dir);
  return outcome;
}

}  // namespace

int main(int argc, char** argv) {
  const Options options = parse_options(argc, argv);
  std::printf("%5s %8s %10s %10s %8s %11s %9s %10s %14s %11s %13s %6s\n", "round", "robots",
              "commands", "expected", "late", "late_robots", "watchdog", "max_gap_ms",
              "stream_frames", "stream_lost", "stream_p99_ms", "ok");
  int best = 0;
  for (const int count : options.counts) {
    bool held = true;
    for (int round = 1; round <= options.rounds; ++round) {
      const Outcome o = run(count, options.warmup, options.window, options.streams);
      std::printf("%5d %8d %10ld %10ld %8ld %11ld %9ld %10.2f %14ld %11ld %13.2f %6s\n", round,
                  o.robots, o.commands, o.expected, o.late_commands, o.late_robots,
                  o.watchdog_trips, o.max_gap_ms, o.stream_frames, o.stream_lost, o.stream_p99_ms,
                  o.ok ? "yes" : "no");
      std::fflush(stdout);
      held = held && o.ok;
    }
    if (held) best = count;
  }
  std::printf(
      "{\"largest_fleet_on_time\": %d, \"rate_hz\": 20, \"late_gap_ms\": 75, \"streams\": %d, "
      "\"rounds\": %d}\n",
      best, options.streams, options.rounds);
  return 0;
}
