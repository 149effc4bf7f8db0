// The fixture of the tests that drive enrolled emulated robots through a real ddrive-server
// (robot_server_test's safety cases, robot_identification_test, robot_twin_test,
// robot_model_test): a server
// with `--robot-auth required` on a free robot port, robots enrolled once each and connected,
// and the arguments that give a robot a hidden truth.
#pragma once

#include <gtest/gtest.h>

#include <array>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "robot_server_fixture.h"

namespace ddrive::test {

// The ddrive-robot arguments of a hidden truth: the dead time from a CMD's arrival to the
// motors [ms], each motor's lag [s], the four motor maps "SLOPE:L" (left forward, left reverse,
// right forward, right reverse), 0.03 rad/s of speed noise, a 1440-count encoder and no battery
// sag. The values are passed as the test spells them.
inline std::vector<std::string> hidden_truth_args(const std::string& latency_ms,
                                                  const std::string& lag_left,
                                                  const std::string& lag_right,
                                                  const std::array<std::string, 4>& maps) {
  return {"--latency-ms",
          latency_ms,
          "--left-time-constant",
          lag_left,
          "--right-time-constant",
          lag_right,
          "--left-forward",
          maps[0],
          "--left-reverse",
          maps[1],
          "--right-forward",
          maps[2],
          "--right-reverse",
          maps[3],
          "--noise",
          "0.03",
          "--ticks-per-rev",
          "1440",
          "--battery-sag",
          "0"};
}

// A figure-eight the robot can follow: x = 0.6 sin(0.3 t), y = 0.3 sin(0.6 t), at most
// 0.6 * 0.3 * sqrt(2) = 0.25 m/s, below the wheels' 0.39 m/s; the robot starts on the curve,
// facing along it (atan2(0.18, 0.18) = pi/4).
inline nlohmann::json figure_eight_config(double duration) {
  return nlohmann::json{{"mode", "trajectory"},
                        {"duration", duration},
                        {"initial_pose", {{"x", 0}, {"y", 0}, {"theta", 0.7853981633974483}}},
                        {"trajectory",
                         {{"x", {{"curve", "sin"}, {"amplitude", 0.6}, {"frequency", 0.3}}},
                          {"y", {{"curve", "sin"}, {"amplitude", 0.3}, {"frequency", 0.6}}}}}};
}

class EnrolledRobotsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    robot_port_ = free_port();
    server_ = std::make_unique<Server>(dir_.path(), robot_port_);
    ASSERT_NE(server_->port(), 0);
  }
  // The arguments of an emulated robot `id`, enrolled (once) with its key file.
  std::vector<std::string> enrolled_args(const std::string& id,
                                         std::vector<std::string> extra = {}) {
    if (!keys_.contains(id)) keys_[id] = write_key_file(dir_.path(), id, server_->enroll(id));
    extra.insert(extra.end(), {"--key-file", keys_[id]});
    return robot_args(robot_port_, id, std::move(extra));
  }
  // An emulated robot, enrolled and connected, its 0 0 greeting read.
  std::unique_ptr<Child> robot(const std::string& id, std::vector<std::string> extra = {}) {
    auto child = std::make_unique<Child>(enrolled_args(id, std::move(extra)));
    EXPECT_TRUE(eventually(
        [&] { return server_->get_json("/api/v1/robots/" + id).value("connected", false); }));
    const auto greeting = next_command(*child, 2s);
    EXPECT_TRUE(greeting && greeting->zero());
    return child;
  }
  // Reads what the robot traced so far (its pipe must not fill while a run goes on).
  virtual void drain(Child& robot) {
    // 5 ms: the reader rounds what is left of its timeout down to whole milliseconds.
    while (robot.line(5ms)) {
    }
  }
  // A 20 s identification of robot `id` through the server, to its end (done).
  void identify(const std::string& id, Child& robot) {
    ASSERT_EQ(
        server_->post("/api/v1/robots/" + id + "/identification", R"({"duration": 20})").status,
        202);
    nlohmann::json job;
    ASSERT_TRUE(eventually(
        [&] {
          drain(robot);
          job = server_->get_json("/api/v1/robots/" + id + "/identification/job");
          const std::string state = job.value("state", "");
          return state == "done" || state == "failed";
        },
        40s));
    ASSERT_EQ(job["state"], "done") << job.dump().substr(0, 2000);
  }
  // A new server process on the same data directory and robot port.
  void restart_server() {
    server_.reset();
    server_ = std::make_unique<Server>(dir_.path(), robot_port_);
    ASSERT_NE(server_->port(), 0);
  }

  TempDir dir_;
  std::uint16_t robot_port_ = 0;
  std::unique_ptr<Server> server_;
  std::map<std::string, std::string> keys_;  // key files by robot id
};

}  // namespace ddrive::test
