// The real ddrive-server and ddrive-robot processes of the robot tests: a server on a free
// port with its data directory, emulated robots with their traces, enrollment.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "robot_test_util.h"

namespace ddrive::test {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using nlohmann::json;

inline const std::string kServerExe = DDRIVE_SERVER_EXE;
inline const std::string kRobotExe = DDRIVE_ROBOT_EXE;
inline const std::string kToken = "robot-test-token-0123456789abcdef";
inline constexpr double kStep = 50.0;  // [ms], the sessions' Ts

class TempDir {
 public:
  TempDir() {
    std::random_device random;
    path_ = fs::temp_directory_path() /
            ("ddrive-robots-" + std::to_string(::getpid()) + "-" + std::to_string(random()));
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

class Server {
 public:
  // With `--robot-auth required` unless `extra` says otherwise: robots prove their keys, as in
  // a lab where the bridge listens on the network.
  // With `with_log`, the server's log comes through process().line() after the startup lines.
  Server(const fs::path& data, std::uint16_t robot_port,
         std::vector<std::string> extra = {"--robot-auth", "required"}, bool with_log = false)
      : child_(args(data, robot_port, std::move(extra)), with_log) {
    if (const auto line = child_.line(10s)) {
      const auto at = line->find("127.0.0.1:");
      if (at != std::string::npos)
        port_ = static_cast<std::uint16_t>(std::stoi(line->substr(at + 10)));
    }
    if (const auto line = child_.line(5s)) bridge_line_ = *line;
  }
  std::uint16_t port() const { return port_; }
  const std::string& bridge_line() const { return bridge_line_; }
  Child& process() { return child_; }

  HttpResponse get(const std::string& target) { return http(port_, "GET", target, kToken); }
  HttpResponse post(const std::string& target, const std::string& body = "{}") {
    return http(port_, "POST", target, kToken, body);
  }
  HttpResponse put(const std::string& target, const std::string& body) {
    return http(port_, "PUT", target, kToken, body);
  }
  HttpResponse del(const std::string& target) { return http(port_, "DELETE", target, kToken); }
  json get_json(const std::string& target) {
    const auto r = get(target);
    return json::parse(r.body, nullptr, false);
  }

  // Enrolls `robot` (POST /api/v1/robots/{id}/key): its key, or "" when refused.
  std::string enroll(const std::string& robot) {
    const auto r = http(port_, "POST", "/api/v1/robots/" + robot + "/key", kToken, "");
    EXPECT_TRUE(r.status == 201 || r.status == 200) << r.status << " " << r.body;
    return json::parse(r.body, nullptr, false).value("key", "");
  }

  // A session on the sinusoidal waypoint path, bound to `robot`; its id.
  std::string sine_session(const std::string& robot, double duration = 60.0) {
    const json presets = get_json("/api/v1/presets");
    json config;
    for (const auto& p : presets["presets"]) {
      if (p["name"] == "sine_path") config = p["config"];
    }
    config["duration"] = duration;
    const auto created = post("/api/v1/sessions", config.dump());
    EXPECT_EQ(created.status, 201) << created.body;
    const std::string id = json::parse(created.body)["id"];
    const auto bound = post("/api/v1/sessions/" + id + "/bind", json{{"robot", robot}}.dump());
    EXPECT_EQ(bound.status, 200) << bound.body;
    return id;
  }

 private:
  // The test's flags, and the defaults of those it does not give.
  static std::vector<std::string> args(const fs::path& data, std::uint16_t robot_port,
                                       std::vector<std::string> extra) {
    const std::vector<std::pair<std::string, std::string>> defaults = {
        {"--port", "0"},         {"--robot-port", std::to_string(robot_port)},
        {"--token", kToken},     {"--data-dir", data.string()},
        {"--log-level", "warn"}, {"--threads", "2"}};
    std::vector<std::string> a = {kServerExe};
    for (const auto& [flag, value] : defaults) {
      if (std::find(extra.begin(), extra.end(), flag) == extra.end())
        a.insert(a.end(), {flag, value});
    }
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  }

  Child child_;
  std::uint16_t port_ = 0;
  std::string bridge_line_;
};

// A key file for ddrive-robot --key-file, owner-only as a key file should be.
inline std::string write_key_file(const fs::path& dir, const std::string& robot,
                                  const std::string& key) {
  const fs::path file = dir / (robot + ".key");
  {
    std::ofstream out(file);
    out << key << "\n";
  }
  fs::permissions(file, fs::perms::owner_read | fs::perms::owner_write);
  return file.string();
}

inline std::vector<std::string> robot_args(std::uint16_t port, const std::string& id,
                                           std::vector<std::string> extra = {}) {
  std::vector<std::string> args = {kRobotExe, "--port",  std::to_string(port), "--id",
                                   id,        "--trace", "--reconnect-ms",     "100"};
  args.insert(args.end(), extra.begin(), extra.end());
  return args;
}

// A command as the emulator's trace shows it.
struct TracedCommand {
  double at = 0.0;  // [ms], CLOCK_MONOTONIC
  long seq = 0;
  int left = 0;
  int right = 0;
  bool zero() const { return left == 0 && right == 0; }
};

inline std::optional<TracedCommand> next_command(Child& robot, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    const auto line =
        robot.line_with(" cmd ", std::chrono::duration_cast<std::chrono::milliseconds>(
                                     end - std::chrono::steady_clock::now()));
    if (!line) return std::nullopt;
    const auto f = fields(*line);
    if (f.size() != 6 || f[2] != "cmd") continue;  // e.g. "stopped cmd pose ..."
    return TracedCommand{std::stod(f[0]), std::stol(f[3]), std::stoi(f[4]), std::stoi(f[5])};
  }
  return std::nullopt;
}

// Waits for a moving command, then for the first 0 0 after it.
inline std::optional<TracedCommand> next_moving(Child& robot,
                                                std::chrono::milliseconds timeout = 5s) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    auto c = next_command(robot, 1s);
    if (c && !c->zero()) return c;
  }
  return std::nullopt;
}
inline std::optional<TracedCommand> next_zero(Child& robot,
                                              std::chrono::milliseconds timeout = 2s) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    auto c = next_command(robot, timeout);
    if (c && c->zero()) return c;
  }
  return std::nullopt;
}

}  // namespace ddrive::test
