// The robot bridge over real sockets and pseudo-terminals, against real ddrive-robot processes.
#include <gtest/gtest.h>

#include <atomic>
#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <mutex>
#include <optional>
#include <set>
#include <thread>

#include "../api/openapi_routes.h"
#include "ddrive/api/problem.h"
#include "ddrive/core/identification.h"
#include "ddrive/robot/calibration_job.h"
#include "ddrive/robot/identification_routes.h"
#include "ddrive/robot/link_clock.h"
#include "ddrive/robot/odometry.h"
#include "ddrive/robot/robot_acceptor.h"
#include "ddrive/robot/robot_plant.h"
#include "ddrive/robot/robot_registry.h"
#include "ddrive/robot/robot_routes.h"
#include "ddrive/robot/serial_connector.h"
#include "robot_test_util.h"

namespace ddrive::robot {
namespace {

using namespace std::chrono_literals;
using test::Child;
using test::eventually;

const std::string kRobotExe = DDRIVE_ROBOT_EXE;

// A robot sending every 50 ms over a link of 2 ms: how old (now - sent) each line reads when
// its clock runs at `rate` of ours, through `seconds` of our time.
double worst_age_ms(double rate, double seconds) {
  LinkClock clock;
  const LinkClock::Clock::time_point start{std::chrono::hours(1)};
  double worst = 0.0;
  for (int k = 0; k * 0.05 <= seconds; ++k) {
    const double t = k * 0.05;  // [s], ours
    const auto t_ms = static_cast<std::int64_t>(std::llround(1000.0 * t * rate));
    const LinkClock::Clock::time_point now =
        start + std::chrono::microseconds(std::llround(1e6 * t)) + std::chrono::milliseconds(2);
    const double age =
        std::chrono::duration<double, std::milli>(now - clock.sent(t_ms, now)).count();
    worst = std::max(worst, age);
  }
  return worst;
}

TEST(LinkClock, ARobotClockHalfAPercentSlowReadsOnTimeThroughAnHour) {
  // A ceramic resonator's 0.5 %: the stamps fall behind ours by 18 s in an hour. The estimate
  // of the link's delay may rise 5 % of the time between lines (2.5 ms each 50 ms), ten times
  // the 0.25 ms the clock loses in that time, so each line reads on time (within the stamps'
  // rounding to 1 ms).
  // An allowance of 0.1 % would read 14.4 s old at the end: every robot faulted as silent.
  EXPECT_LT(worst_age_ms(0.995, 3600.0), 1.5);
  EXPECT_LT(worst_age_ms(1.005, 3600.0), 1.5);  // a fast clock: the least delay follows down
  EXPECT_LT(worst_age_ms(0.96, 600.0), 1.5);    // 4 % slow, still inside the allowance
}

TEST(LinkClock, ALineThatWaitedReadsAsOldAsItsWait) {
  LinkClock clock;
  const LinkClock::Clock::time_point start{std::chrono::hours(1)};
  for (int k = 0; k < 100; ++k) {  // 5 s of lines, 2 ms on the link
    const auto now = start + k * std::chrono::milliseconds(50) + std::chrono::milliseconds(2);
    EXPECT_EQ(clock.sent(50 * k, now), now);  // the least delay is the link's own
  }
  // The next line (stamped at 5,000 ms) is read 300 ms late. The estimate may rise by 5 % of the
  // 350 ms since the last line, 17.5 ms: the line reads 300 - 17.5 = 282.5 ms old.
  const auto late = start + std::chrono::milliseconds(5000 + 2 + 300);
  EXPECT_EQ(late - clock.sent(5000, late), std::chrono::microseconds(282500));
  // A restarted robot's clock starts from zero: after reset() its first line is on time.
  clock.reset();
  const auto after = late + std::chrono::seconds(1);
  EXPECT_EQ(clock.sent(0, after), after);
}

// The bridge in this process: a registry, an acceptor on a free port, two I/O threads (or as
// many as asked: the server runs its bridge on one). Its
// authentication is off, the policy of a loopback bind: these tests are about the link itself;
// robot_auth_server_test.cc drives the real server with keys.
class Bridge {
 public:
  explicit Bridge(int threads = 2)
      : work_(boost::asio::make_work_guard(ioc_)),
        registry_(ioc_, hooks()),
        acceptor_(std::make_shared<RobotAcceptor>(
            ioc_, registry_,
            boost::asio::ip::tcp::endpoint(boost::asio::ip::make_address("127.0.0.1"), 0))) {
    acceptor_->run();
    for (int i = 0; i < threads; ++i) threads_.emplace_back([this] { ioc_.run(); });
  }
  ~Bridge() {
    acceptor_->stop();
    registry_.stop_all("test over");
    std::this_thread::sleep_for(20ms);
    ioc_.stop();
    for (auto& t : threads_) t.join();
  }

  std::uint16_t port() const { return acceptor_->port(); }
  RobotRegistry& registry() { return registry_; }
  boost::asio::io_context& ioc() { return ioc_; }
  std::shared_ptr<Robot> connected_robot(const std::string& id,
                                         std::chrono::milliseconds wait = 5s) {
    std::shared_ptr<Robot> robot;
    eventually(
        [&] {
          robot = registry_.find(id);
          return robot && robot->connected() && robot->reading().last_enc.has_value();
        },
        wait);
    return robot && robot->connected() ? robot : nullptr;
  }
  std::vector<std::string> events() {
    std::lock_guard lock(mutex_);
    return events_;
  }
  int saved() {
    std::lock_guard lock(mutex_);
    return saved_;
  }
  void fail_saves() {
    std::lock_guard lock(mutex_);
    fail_saves_ = true;
  }

 private:
  RegistryHooks hooks() {
    RegistryHooks h;
    h.event = [this](const std::string& message) {
      std::lock_guard lock(mutex_);
      events_.push_back(message);
    };
    h.save_calibration = [this](const std::string&, const CalibrationResult&, std::int64_t,
                                const std::string&) -> std::int64_t {
      std::lock_guard lock(mutex_);
      if (fail_saves_) throw std::runtime_error("disk full");
      return ++saved_;
    };
    return h;
  }

  boost::asio::io_context ioc_;
  boost::asio::executor_work_guard<boost::asio::io_context::executor_type> work_;
  std::mutex mutex_;
  std::vector<std::string> events_;
  int saved_ = 0;
  bool fail_saves_ = false;
  RobotRegistry registry_;
  std::shared_ptr<RobotAcceptor> acceptor_;
  std::vector<std::thread> threads_;
};

std::vector<std::string> robot_args(std::uint16_t port, const std::string& id,
                                    std::vector<std::string> extra = {}) {
  std::vector<std::string> args = {kRobotExe, "--port", std::to_string(port),
                                   "--id",    id,       "--trace"};
  args.insert(args.end(), extra.begin(), extra.end());
  return args;
}

TEST(RobotOdometry, IntegratesStraightLinesAndTurns) {
  const RobotGeometry geometry{0.0325, 0.063};
  Odometry odometry(1000, geometry);
  odometry.update(api::EncMessage{0, 0, 0, std::nullopt});
  // One revolution of both wheels: 2 pi r straight ahead, over 1 s.
  for (int i = 1; i <= 50; ++i)
    odometry.update(api::EncMessage{i * 20, i * 20, i * 20, std::nullopt});
  EXPECT_NEAR(odometry.pose().x, 2 * M_PI * geometry.wheel_radius, 1e-9);
  EXPECT_NEAR(odometry.pose().y, 0.0, 1e-12);
  EXPECT_NEAR(odometry.speeds().left, 2 * M_PI, 1e-9);
  // Wheels opposite: a turn in place of r * phi / R.
  odometry.update(api::EncMessage{1020, 1000 - 100, 1000 + 100, std::nullopt});
  const double phi = 2 * M_PI * 100 / 1000.0;
  EXPECT_NEAR(odometry.pose().theta, geometry.wheel_radius * phi / geometry.half_track, 1e-9);
  EXPECT_NEAR(odometry.pose().x, 2 * M_PI * geometry.wheel_radius, 1e-9);
  // A sample from the past is dropped.
  EXPECT_FALSE(odometry.update(api::EncMessage{10, 0, 0, std::nullopt}));
  // Counters restarted by the firmware: no teleport, integration goes on from there.
  const Pose before = odometry.pose();
  odometry.update(api::EncMessage{1040, 0, 0, std::nullopt});
  EXPECT_EQ(odometry.jumps(), 1u);
  EXPECT_EQ(odometry.pose().x, before.x);
  odometry.update(api::EncMessage{1060, 10, 10, std::nullopt});
  EXPECT_GT(odometry.pose().x, before.x);
}

TEST(RobotBridge, AnEmulatedRobotConnectsAndGetsZeroFirst) {
  Bridge bridge;
  Child robot(robot_args(bridge.port(), "emu-a"));
  const auto first = robot.line_with(" cmd ", 5s);
  ASSERT_TRUE(first.has_value());
  const auto f = test::fields(*first);
  ASSERT_EQ(f.size(), 6u);
  EXPECT_EQ(f[3], "0");  // seq 0
  EXPECT_EQ(f[4], "0");
  EXPECT_EQ(f[5], "0");
  auto r = bridge.connected_robot("emu-a");
  ASSERT_TRUE(r);
  std::this_thread::sleep_for(1500ms);
  const auto status = r->status_json();
  EXPECT_EQ(status["transport"], "tcp");
  EXPECT_EQ(status["ticks_per_rev"], 1440);
  EXPECT_TRUE(status["geometry"]["announced"].get<bool>());
  EXPECT_NEAR(status["link"]["line_rate"].get<double>(), 50.0, 10.0);
  EXPECT_EQ(status["link"]["malformed"], 0);
  EXPECT_FALSE(status["link"]["command_latency_ms"].is_null());  // the 0 0 was echoed
  robot.kill(SIGKILL);
  EXPECT_TRUE(eventually([&] { return !r->connected(); }));
  EXPECT_FALSE(bridge.registry().find("emu-a") == nullptr);  // known, disconnected
}

TEST(RobotBridge, MalformedOverlongAndBinaryLinesAreCountedAndDropped) {
  Bridge bridge;
  test::RawRobot raw(bridge.port());
  ASSERT_TRUE(raw.connected());
  EXPECT_EQ(raw.challenge().size(), 32u);  // the bridge speaks first
  ASSERT_TRUE(raw.send("ENC 1 2 3\n"));    // before HELLO: dropped
  ASSERT_TRUE(raw.send("HELLO raw-1 100\n"));
  const auto zero = raw.line(2s);
  ASSERT_TRUE(zero.has_value());
  EXPECT_EQ(*zero, "CMD 0 0 0");
  raw.send("ENC 0 0 0\n");
  raw.send("garbage\n");
  raw.send("ENC 20 1 x\n");
  raw.send("CMD 1 2 3\n");                                   // the wrong way
  raw.send("HELLO raw-1 100\n");                             // a second HELLO
  raw.send("CHALLENGE 00112233445566778899aabbccddeeff\n");  // the wrong way
  raw.send(std::string(100000, 'z') + "\n");                 // overlong: counted once
  raw.send(std::string("ENC 40 \x00\xff\x01 5\n", 14));      // binary
  raw.send("POSE 60 nan 0 0\n");                             // not finite
  raw.send("\n");                                            // empty
  raw.send("ENC 80 100 100\r\n");                            // still alive and well-formed
  auto robot = bridge.registry().find("raw-1");
  ASSERT_TRUE(robot);
  ASSERT_TRUE(eventually([&] {
    const auto e = robot->reading().last_enc;
    return e && e->t_ms == 80;
  }));
  const auto status = robot->status_json();
  EXPECT_EQ(status["link"]["malformed"], 10) << status.dump();
  EXPECT_TRUE(robot->connected());
  EXPECT_GT(robot->reading().pose.x, 0.0);  // the ENC after the garbage moved it
}

TEST(RobotBridge, ASecondConnectionWithAConnectedIdIsRefused) {
  Bridge bridge;
  test::RawRobot first(bridge.port());
  first.send("HELLO twin 100\n");
  ASSERT_FALSE(first.challenge().empty());
  ASSERT_EQ(first.line(2s).value_or(""), "CMD 0 0 0");
  test::RawRobot second(bridge.port());
  second.send("HELLO twin 100\n");
  ASSERT_FALSE(second.challenge().empty());
  EXPECT_FALSE(second.line(2s).has_value());
  EXPECT_TRUE(second.eof());  // closed without a command
  EXPECT_EQ(bridge.registry().refused(), 1u);
  auto robot = bridge.registry().find("twin");
  ASSERT_TRUE(robot && robot->connected());
  EXPECT_TRUE(robot->command(10, 20));  // the first link still drives it
  EXPECT_EQ(first.line(2s).value_or(""), "CMD 1 10 20");
  // Once the first is gone, the id is free again, and the newcomer gets 0 0 first.
  first.close();
  ASSERT_TRUE(eventually([&] { return !robot->connected(); }));
  test::RawRobot third(bridge.port());
  third.send("HELLO twin 100\n");
  ASSERT_FALSE(third.challenge().empty());
  EXPECT_EQ(third.line(2s).value_or(""), "CMD 2 0 0");
}

TEST(RobotBridge, EmulatorWatchdogStopsTheMotorsWhenCommandsStop) {
  // The test plays the server: one command, then silence on an open connection.
  test::RawListener server;
  Child robot(robot_args(server.port(), "dog"));
  ASSERT_TRUE(server.accept(5s));
  ASSERT_TRUE(server.line(2s).value_or("").starts_with("HELLO dog 1440"));
  server.send("CMD 1 200 200\n");
  const auto cmd = robot.line_with(" cmd 1 ", 2s);
  ASSERT_TRUE(cmd);
  const double applied = std::stod(test::fields(*cmd)[0]);
  const auto stopped = robot.line_with(" stopped ", 2s);
  ASSERT_TRUE(stopped);
  EXPECT_NE(stopped->find("watchdog"), std::string::npos);
  const double after = std::stod(test::fields(*stopped)[0]) - applied;
  std::printf("watchdog: motors stopped %.1f ms after the last command\n", after);
  EXPECT_GE(after, 249.0);
  EXPECT_LE(after, 300.0);
}

// Known motors, different per wheel and direction.
const std::vector<std::string> kKnownMotors = {
    "--left-forward",  "12:90",    "--left-reverse", "14:110", "--right-forward", "13.5:95",
    "--right-reverse", "12.5:105", "--battery-sag",  "0",      "--noise",         "0.03"};

CalibrationOptions quick_options() {
  CalibrationOptions options;
  options.settle_time = 0.2;
  options.measure_time = 0.3;
  return options;
}

TEST(RobotCalibration, RecoversKnownDeadbandAndSlopePerWheelAndDirection) {
  Bridge bridge;
  Child emulator(robot_args(bridge.port(), "cal", kKnownMotors));
  auto robot = bridge.connected_robot("cal");
  ASSERT_TRUE(robot);
  auto job = bridge.registry().start_calibration("cal", quick_options());
  EXPECT_THROW(bridge.registry().start_calibration("cal", quick_options()), api::ApiError);
  EXPECT_TRUE(robot->driver().has_value());
  ASSERT_TRUE(eventually([&] { return job->finished(); }, 60s));
  const auto status = job->status_json();
  ASSERT_EQ(status["state"], "done") << status.dump();
  EXPECT_EQ(status["progress"], 1.0);
  EXPECT_EQ(bridge.saved(), 1);
  EXPECT_FALSE(robot->driver().has_value());
  const auto calibration = robot->calibration();
  ASSERT_TRUE(calibration.has_value());
  EXPECT_EQ(calibration->id, 1);
  struct Expected {
    const char* name;
    const DirectionCalibration& got;
    double slope;
    double deadband;
  };
  const auto& r = calibration->result;
  for (const Expected& e : {Expected{"left forward", r.left.forward, 12, 90},
                            Expected{"left reverse", r.left.reverse, 14, 110},
                            Expected{"right forward", r.right.forward, 13.5, 95},
                            Expected{"right reverse", r.right.reverse, 12.5, 105}}) {
    std::printf(
        "%-13s  L %6.1f (true %5.1f, error %+4.1f)  slope %6.3f (true %5.2f, error %+5.2f%%)"
        "  omega_255 %.3f  residual %.4f\n",
        e.name, e.got.deadband, e.deadband, e.got.deadband - e.deadband, e.got.slope, e.slope,
        100.0 * (e.got.slope - e.slope) / e.slope, e.got.omega_255, e.got.residual);
    EXPECT_NEAR(e.got.deadband, e.deadband, 3.0) << e.name;
    EXPECT_NEAR(e.got.slope, e.slope, 0.03 * e.slope) << e.name;
  }
  bool saw_progress = false;
  for (const auto& event : bridge.events()) {
    saw_progress |= event.find("\"event\":\"calibration\"") != std::string::npos;
  }
  EXPECT_TRUE(saw_progress);
}

TEST(RobotCalibration, FailsWithAReasonAndKeepsThePreviousCalibration) {
  Bridge bridge;
  {
    Child emulator(robot_args(bridge.port(), "flaky"));
    auto robot = bridge.connected_robot("flaky");
    ASSERT_TRUE(robot);
    const RobotCalibration previous{41, 1000, {}};
    robot->set_calibration(previous);
    auto job = bridge.registry().start_calibration("flaky", quick_options());
    std::this_thread::sleep_for(600ms);
    emulator.kill(SIGKILL);
    ASSERT_TRUE(eventually([&] { return job->finished(); }, 5s));
    EXPECT_EQ(job->status_json()["state"], "failed");
    EXPECT_NE(job->status_json()["reason"].get<std::string>().find("disconnected"),
              std::string::npos);
    EXPECT_EQ(robot->calibration()->id, 41);
    EXPECT_FALSE(robot->driver().has_value());
  }
  // A wheel that never moves: L = 254 leaves 1/13 rad/s at full command.
  Child stuck(robot_args(bridge.port(), "stuck", {"--deadband", "254"}));
  auto robot = bridge.connected_robot("stuck");
  ASSERT_TRUE(robot);
  auto job = bridge.registry().start_calibration("stuck", quick_options());
  ASSERT_TRUE(eventually([&] { return job->finished(); }, 10s));
  EXPECT_EQ(job->status_json()["state"], "failed");
  EXPECT_NE(job->status_json()["reason"].get<std::string>().find("never moves"), std::string::npos)
      << job->status_json().dump();
  EXPECT_FALSE(robot->calibration().has_value());
}

TEST(RobotCalibration, AFailedSaveIsNotAcknowledged) {
  Bridge bridge;
  bridge.fail_saves();
  Child emulator(robot_args(bridge.port(), "nodisk"));
  auto robot = bridge.connected_robot("nodisk");
  ASSERT_TRUE(robot);
  CalibrationOptions options = quick_options();
  options.fit_points = 2;
  auto job = bridge.registry().start_calibration("nodisk", options);
  ASSERT_TRUE(eventually([&] { return job->finished(); }, 60s));
  EXPECT_EQ(job->status_json()["state"], "failed");
  EXPECT_NE(job->status_json()["reason"].get<std::string>().find("disk full"), std::string::npos);
  EXPECT_FALSE(robot->calibration().has_value());
}

TEST(RobotSafety, StopAllZeroesEveryRobotAndLatches) {
  Bridge bridge;
  Child emulator(robot_args(bridge.port(), "latch"));
  auto robot = bridge.connected_robot("latch");
  ASSERT_TRUE(robot);
  auto job = bridge.registry().start_calibration("latch", quick_options());
  ASSERT_TRUE(emulator.line_with(" cmd 1 255 255", 2s));  // full speed
  const double engaged = test::monotonic_ms();
  bridge.registry().set_latched(true);
  const auto stopped = emulator.line_with(" stopped ", 2s);
  ASSERT_TRUE(stopped);
  const double took = std::stod(test::fields(*stopped)[0]) - engaged;
  std::printf("software stop: 0 0 applied %.2f ms after the latch\n", took);
  EXPECT_LT(took, 50.0);  // within one 20 Hz step
  ASSERT_TRUE(eventually([&] { return job->finished(); }, 2s));
  EXPECT_NE(job->status_json()["reason"].get<std::string>().find("software stop"),
            std::string::npos);
  EXPECT_THROW(bridge.registry().start_calibration("latch", quick_options()), api::ApiError);
  while (emulator.line(200ms)) {
  }                                      // the stops that followed
  bridge.registry().set_latched(false);  // releasing starts nothing
  EXPECT_FALSE(emulator.line_with(" cmd ", 300ms).has_value());
  EXPECT_NO_THROW(bridge.registry().start_calibration("latch", quick_options()));
}

// A raw robot admitted by a bridge and claimed by a session's plant, which is reset: the
// admission's "CMD 0 0 0" and the reset's "CMD 1 0 0" are read, the next line is the plant's.
struct AdmittedRawRobot {
  explicit AdmittedRawRobot(Bridge& bridge) : raw(bridge.port()) {}

  void admit(Bridge& bridge, const std::string& id) {
    raw.send("HELLO " + id + " 1000\n");
    ASSERT_FALSE(raw.challenge().empty());
    ASSERT_EQ(raw.line(2s).value_or(""), "CMD 0 0 0");  // admitted
    raw.send("ENC 0 0 0\n");
    robot = bridge.registry().find(id);
    ASSERT_TRUE(robot && robot->claim("session"));
    plant.emplace(robot, "session");
    plant->reset(config);
    ASSERT_EQ(raw.line(2s).value_or(""), "CMD 1 0 0");  // reset stands the robot still
  }

  test::RawRobot raw;
  std::shared_ptr<Robot> robot;
  std::optional<RobotPlant> plant;
  RunConfig config;
};

TEST(RobotSafety, ANonFiniteCommandNeverLeavesTheServer) {
  Bridge bridge;
  AdmittedRawRobot admitted(bridge);
  ASSERT_NO_FATAL_FAILURE(admitted.admit(bridge, "nan-1"));
  test::RawRobot& raw = admitted.raw;
  RobotPlant& plant = *admitted.plant;
  const RunConfig& config = admitted.config;
  Frame frame;
  frame.v = 0.2;
  frame.omega_left = 6.0;
  frame.omega_right = 6.5;
  plant.apply(frame, config);
  EXPECT_EQ(raw.line(2s).value_or(""), "CMD 2 178 185");  // through the report's motor map
  frame.omega_right = std::nan("");
  plant.apply(frame, config);
  EXPECT_EQ(raw.line(2s).value_or(""), "CMD 3 0 0");  // 0 0 in its place
  ASSERT_TRUE(plant.fault().has_value());
  EXPECT_NE(plant.fault()->find("non-finite"), std::string::npos);
  frame.omega_right = std::numeric_limits<double>::infinity();
  plant.apply(frame, config);  // a faulted plant sends nothing more
  EXPECT_FALSE(raw.line(200ms).has_value());
}

// An emulated robot driven as a session's run loop drives it, from this thread: a plant on the
// robot, stepped with 0 0 at the config's period (the link's traffic without moving), the
// emulator's trace read as it goes.
class SteppedRobot {
 public:
  // Emulator `id` on `bridge`, connected and claimed by the plant, which is reset; then
  // stepped for 0.5 s without a fault.
  void start(Bridge& bridge, const std::string& id) {
    emulator_.emplace(robot_args(bridge.port(), id));
    robot_ = bridge.connected_robot(id);
    ASSERT_TRUE(robot_ && robot_->claim("session"));
    plant_.emplace(robot_, "session");
    plant_->reset(config_);
    const auto before = step_for(500ms);
    ASSERT_FALSE(before.has_value()) << *before;
  }
  // Steps at the config's period for `span`; the first fault, if any.
  std::optional<std::string> step_for(std::chrono::milliseconds span) {
    const auto end = std::chrono::steady_clock::now() + span;
    while (std::chrono::steady_clock::now() < end) {
      if (auto fault = plant_->fault()) return fault;
      plant_->apply(still_, config_);
      while (emulator_->line(0ms)) {
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return std::nullopt;
  }
  Child& emulator() { return *emulator_; }
  Robot& robot() { return *robot_; }

 private:
  std::optional<Child> emulator_;
  std::shared_ptr<Robot> robot_;
  std::optional<RobotPlant> plant_;
  RunConfig config_;
  const Frame still_;
};

// A robot's silence counts only while the bridge listens: its threads held for 0.6 s (over
// the 0.35 s encoder timeout) while the robot goes on sending, a plant stepped on time on
// another thread (a session's) finds no fault; once the bridge runs, the lines that waited in
// the socket are read. Without the bridge's heartbeat the plant faults 0.35 s into the hold.
TEST(RobotSafety, ABridgeHeldUpDoesNotFaultARobotThatKeptSending) {
  Bridge bridge;
  SteppedRobot stepped;
  ASSERT_NO_FATAL_FAILURE(stepped.start(bridge, "held-1"));
  // Both of the bridge's threads held up, as by a burst of other work on them.
  for (int i = 0; i < 2; ++i) {
    boost::asio::post(bridge.ioc(), [] { std::this_thread::sleep_for(600ms); });
  }
  const auto held = stepped.step_for(1500ms);
  EXPECT_FALSE(held.has_value()) << *held;
  // A robot that does fall silent is still found out, the bridge listening.
  stepped.emulator().kill(SIGSTOP);
  const auto fault = stepped.step_for(2s);
  stepped.emulator().kill(SIGCONT);
  ASSERT_TRUE(fault.has_value());
  EXPECT_EQ(fault->rfind("no encoder data from the robot", 0), 0u) << *fault;
}

// The bridge's one thread behind its queue: a burst of short handlers, each putting itself
// back at the queue's end, so that every pass through the queue takes kPass. The heartbeat
// runs once a pass, on time by its own measure, while a read goes through the queue twice (the
// reactor's pass, then the link's strand) and its lines come out up to two passes old by their
// stamps. A plant stepped on another thread (a session's) must not blame the robot for the
// lines that wait in the socket; without the link's unread bytes counted it faults within the
// first second (age up to 2 kPass = 0.8 s against the 0.35 s timeout). A robot that does fall
// silent has nothing waiting and is still faulted, later by at most the bridge's own delay.
TEST(RobotSafety, ALinkWithBytesWaitingIsNotSilentWhileTheBridgeRunsBehind) {
  Bridge bridge(1);
  SteppedRobot stepped;
  ASSERT_NO_FATAL_FAILURE(stepped.start(bridge, "behind-1"));

  auto lines = [&] { return stepped.robot().status_json()["link"]["lines"].get<std::uint64_t>(); };
  const std::uint64_t lines_before = lines();
  // 40 handlers of 10 ms: a pass of 0.4 s, longer than the encoder timeout.
  constexpr int kHandlers = 40;
  constexpr auto kHandlerWork = 10ms;
  std::atomic<bool> busy{true};
  std::function<void()> work = [&] {
    if (!busy.load()) return;
    std::this_thread::sleep_for(kHandlerWork);
    boost::asio::post(bridge.ioc(), work);
  };
  for (int i = 0; i < kHandlers; ++i) boost::asio::post(bridge.ioc(), work);
  const auto behind = stepped.step_for(3s);
  EXPECT_FALSE(behind.has_value()) << *behind;
  // Lines were read through it, late: the robot was heard, not only excused.
  EXPECT_GT(lines(), lines_before);

  // Silent under the same load: faulted, naming the encoders.
  stepped.emulator().kill(SIGSTOP);
  const auto fault = stepped.step_for(3s);
  stepped.emulator().kill(SIGCONT);
  busy.store(false);
  ASSERT_TRUE(fault.has_value());
  EXPECT_EQ(fault->rfind("no encoder data from the robot", 0), 0u) << *fault;
  // The last handlers run out before `work` goes out of scope.
  std::this_thread::sleep_for(3 * kHandlers * kHandlerWork);
}

// A fault's 0 0 leaves from the thread that found the fault (a session's), not from the
// bridge's queue: with the bridge's one thread held (as behind a queue of other work), the
// commands, the stop among them, reach the robot while it is still held. Without the direct
// write they wait for the bridge, here until the hold ends after the read has given up.
TEST(RobotSafety, AStopReachesTheRobotWhileTheBridgeIsHeldUp) {
  Bridge bridge(1);
  AdmittedRawRobot admitted(bridge);
  ASSERT_NO_FATAL_FAILURE(admitted.admit(bridge, "held-stop"));
  test::RawRobot& raw = admitted.raw;
  const std::shared_ptr<Robot>& robot = admitted.robot;
  RobotPlant& plant = *admitted.plant;
  const RunConfig& config = admitted.config;

  std::mutex mutex;
  std::condition_variable changed;
  bool holding = false;
  bool released = false;
  boost::asio::post(bridge.ioc(), [&] {
    std::unique_lock lock(mutex);
    holding = true;
    changed.notify_all();
    changed.wait_for(lock, 10s, [&] { return released; });  // the cap: never a hung test
  });
  {
    std::unique_lock lock(mutex);
    ASSERT_TRUE(changed.wait_for(lock, 5s, [&] { return holding; }));
  }
  Frame frame;
  frame.omega_left = 6.0;
  frame.omega_right = 6.5;
  plant.apply(frame, config);  // a step's command
  plant.halt();                // the fault's 0 0 (TrackingSession::end_run_locked)
  const auto moving = raw.line(3s);
  const auto stop = raw.line(3s);
  {
    std::lock_guard lock(mutex);
    released = true;
  }
  changed.notify_all();
  EXPECT_EQ(moving.value_or("nothing while held"), "CMD 2 178 185");
  EXPECT_EQ(stop.value_or("nothing while held"), "CMD 3 0 0");
  // Once the bridge runs again the link goes on as before: its reads, then a command.
  auto lines = [&] { return robot->status_json()["link"]["lines"].get<std::uint64_t>(); };
  const std::uint64_t lines_before = lines();
  raw.send("ENC 10 0 0\n");
  ASSERT_TRUE(eventually([&] { return lines() > lines_before; }, 2s));
  robot->stop();
  EXPECT_EQ(raw.line(2s).value_or(""), "CMD 4 0 0");
}

// api/openapi.yaml and the robot service's routes (its own and identification's) name the same
// robot, config and run routes.
TEST(RobotRoutes, SpecAndRouteTableAgree) {
  std::ifstream in(DDRIVE_OPENAPI_FILE);
  const std::string yaml{std::istreambuf_iterator<char>(in), {}};
  std::set<std::string> spec;
  for (const std::string& route : test::openapi_routes(yaml)) {
    const std::string path = route.substr(route.find(' ') + 1);
    if (path.starts_with("/api/v1/robots") || path.starts_with("/api/v1/configs") ||
        path.starts_with("/api/v1/runs")) {
      spec.insert(route);
    }
  }
  boost::asio::io_context ioc;
  RobotRegistry registry(ioc, {});
  api::RouteTable table;
  add_robot_routes(table, registry, nullptr);
  add_identification_routes(table, registry, nullptr);
  std::set<std::string> routes;
  for (const auto& route : table.routes()) {
    routes.insert(std::string(api::method_name(route.method)) + " " + route.pattern);
  }
  EXPECT_EQ(spec, routes);
  EXPECT_EQ(routes.size(), 25u);  // 19, and the 6 of identification
}

TEST(RobotBridge, SerialLinkThroughAPseudoTerminalPair) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("ddrive-pty-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string a = (dir / "bridge").string();
  const std::string b = (dir / "robot").string();
  Child socat({"/usr/bin/socat", "pty,raw,echo=0,link=" + a, "pty,raw,echo=0,link=" + b});
  ASSERT_TRUE(eventually([&] { return std::filesystem::exists(a) && std::filesystem::exists(b); }));
  Bridge bridge;
  auto connector = std::make_shared<SerialConnector>(bridge.ioc(), bridge.registry(), a, 115200);
  connector->run();
  Child robot({kRobotExe, "--serial", b, "--id", "uart-1", "--trace"});
  auto r = bridge.connected_robot("uart-1");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status_json()["transport"], "serial");
  EXPECT_TRUE(robot.line_with(" cmd 0 0 0", 2s).has_value());
  ASSERT_TRUE(r->command(180, -180));
  EXPECT_TRUE(robot.line_with(" cmd 1 180 -180", 2s).has_value());
  ASSERT_TRUE(eventually([&] { return r->reading().speeds.left > 4.0; }, 2s));
  EXPECT_LT(r->reading().speeds.right, -4.0);
  connector->stop();
  ASSERT_TRUE(eventually([&] { return !r->connected(); }, 3s));
  std::filesystem::remove_all(dir);
}

// A hidden truth for ddrive-robot: 80 ms from a CMD's arrival to the motors, lags of 0.2 s
// and 0.1 s, every wheel and direction its own map.
const std::vector<std::pair<std::string, std::string>> kHiddenTruth = {
    {"--latency-ms", "80"},
    {"--left-time-constant", "0.2"},
    {"--right-time-constant", "0.1"},
    {"--left-forward", "12:90"},
    {"--left-reverse", "14:115"},
    {"--right-forward", "11:125"},
    {"--right-reverse", "16:70"},
    {"--noise", "0.03"},
    {"--battery-sag", "0"}};

// The excitation `commands` sent to `robot` through the bridge, one every 50 ms, then 0 0, into
// `record` as they left [s on this clock], and the ENC lines (50 Hz, the robot's clock) read
// back meanwhile into its speeds. The robot's clock maps onto this one by the least
// (arrival - robot time) over the samples. The robot is stopped and released at the end.
void drive_excitation(Robot& robot, const std::vector<std::array<int, 2>>& commands,
                      IdentificationRecord& record) {
  std::vector<TickSample> ticks;
  double offset = std::numeric_limits<double>::infinity();  // [s], host time - robot time
  std::int64_t last_ms = -1;
  double radians_per_tick = 0.0;
  const auto start = Clock::now();
  const auto seconds = [&](Clock::time_point t) {
    return std::chrono::duration<double>(t - start).count();
  };
  const auto read = [&] {
    const RobotReading reading = robot.reading();
    radians_per_tick = reading.radians_per_tick;
    if (!reading.last_enc || !reading.last_sample || reading.last_enc->t_ms == last_ms) return;
    last_ms = reading.last_enc->t_ms;
    const double robot_t = static_cast<double>(last_ms) / 1000.0;
    offset = std::min(offset, seconds(*reading.last_sample) - robot_t);
    ticks.push_back({robot_t, reading.last_enc->left_ticks, reading.last_enc->right_ticks});
  };
  for (std::size_t k = 0; k <= commands.size(); ++k) {
    const auto due = start + std::chrono::milliseconds(50 * static_cast<int>(k));
    while (Clock::now() < due) {
      read();
      std::this_thread::sleep_for(1ms);
    }
    const std::array<int, 2> n = k < commands.size() ? commands[k] : std::array<int, 2>{0, 0};
    const double sent = seconds(Clock::now());
    ASSERT_TRUE(robot.command(n[0], n[1]));
    record.commands.push_back({sent, n[0], n[1]});
  }
  robot.stop();
  robot.release("identification");
  for (TickSample& sample : ticks) sample.t += offset;
  ASSERT_GT(radians_per_tick, 0.0);
  const int ticks_per_revolution = static_cast<int>(std::lround(2.0 * M_PI / radians_per_tick));
  record.speeds = speeds_from_ticks(ticks, ticks_per_revolution);
}

TEST(RobotBridge, AnEmulatedRobotsLagAndDeadTimeAreIdentifiedThroughTheLink) {
  // ddrive-robot with kHiddenTruth. The excitation goes out every 50 ms through the bridge;
  // the ENC lines are read back.
  Bridge bridge;
  std::vector<std::string> args = {kRobotExe, "--port", std::to_string(bridge.port()), "--id",
                                   "sysid"};
  for (const auto& [flag, value] : kHiddenTruth) args.insert(args.end(), {flag, value});
  Child emulator(args);
  const std::shared_ptr<Robot> robot = bridge.connected_robot("sysid");
  ASSERT_TRUE(robot);
  ASSERT_TRUE(robot->claim("identification"));
  ExcitationOptions excitation;
  excitation.duration = 20.0;
  IdentificationRecord record;
  ASSERT_NO_FATAL_FAILURE(
      drive_excitation(*robot, make_excitation(excitation, MotorModel{}, 0.05), record));
  ASSERT_GT(record.speeds.size(), 900u);  // 50 Hz for 20 s
  const IdentificationResult result = identify(record);
  EXPECT_TRUE(result.ok) << (result.messages.empty() ? "" : result.messages.front());
  // The link on one machine adds well under a millisecond; the goal's 10 ms holds.
  EXPECT_NEAR(result.latency, 0.080, 0.010);
  EXPECT_NEAR(result.left.time_constant, 0.2, 0.02);
  EXPECT_NEAR(result.right.time_constant, 0.1, 0.01);
  EXPECT_NEAR(result.left.forward.slope, 12.0, 0.24);
  EXPECT_NEAR(result.left.reverse.deadband, 115.0, 3.0);
  EXPECT_NEAR(result.right.forward.deadband, 125.0, 3.0);
  EXPECT_NEAR(result.right.reverse.slope, 16.0, 0.32);
  std::printf("through the bridge: latency %.1f ms, lags %.3f %.3f s, r2 %.4f\n",
              1e3 * result.latency, result.left.time_constant, result.right.time_constant,
              result.r2);
}

}  // namespace
}  // namespace ddrive::robot
