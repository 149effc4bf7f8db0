// The fixture of the tests that drive enrolled emulated robots through a real ddrive-server
// (robot_server_test's safety cases, robot_identification_test, robot_twin_test): a server
// with `--robot-auth required` on a free robot port, robots enrolled once each and connected,
// and the arguments that give a robot a hidden truth.
#pragma once

#include <gtest/gtest.h>

#include <array>
#include <map>
#include <memory>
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
