// Everything robot-related in ddrive-server, in one object main() owns: robots, calibrations
// and saved configs in the store main() opens, the registry with its TCP acceptor and serial
// links, the REST routes, the plant factory for session binding, the fleet events, the
// software stop for robots, and optionally a fleet of emulated robots for a first run.
#pragma once

#include <boost/asio/io_context.hpp>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "ddrive/persistence/store.h"
#include "ddrive/robot/emulator_launcher.h"
#include "ddrive/robot/robot_acceptor.h"
#include "ddrive/robot/robot_registry.h"
#include "ddrive/robot/serial_connector.h"
#include "ddrive/robot/session_hooks.h"

namespace ddrive::api {
class RouteTable;
struct Context;
}  // namespace ddrive::api

namespace ddrive::robot {

struct RobotServiceOptions {
  std::string bind = "127.0.0.1";
  std::uint16_t port = 9000;        // 0 picks a free port
  std::vector<std::string> serial;  // DEVICE or DEVICE@BAUD
  unsigned baud = 115200;           // for devices named without one
  int emulate = 0;                  // emulated robots to start (ddrive-robot processes)
  std::string emulator;             // the ddrive-robot executable; empty: next to the server
  // Whether robots dialling in must prove their key: "required" or "off"; empty: required
  // unless the bridge binds to loopback. "off" on any other address is refused at start.
  std::string robot_auth;
  std::string serial_auth = "off";       // the same for serial links: a cable is its own credential
  double auth_failures_per_minute = 10;  // wrong answers per address before refusals (0: no limit)

  // Adds --robot-bind, --robot-port, --serial, --baud, --emulate, --emulator,
  // --robot-auth, --serial-auth and --robot-auth-failures to a CLI11 app.
  template <class App>
  void add_flags(App& app) {
    app.add_option("--robot-bind", bind, "Address the robot bridge listens on")
        ->capture_default_str();
    app.add_option("--robot-port", port, "TCP port robots dial in on (0 picks a free one)")
        ->capture_default_str();
    app.add_option("--serial", serial, "Serial device of a robot, DEVICE[@BAUD] (repeatable)");
    app.add_option("--baud", baud, "Default serial baud rate")->capture_default_str();
    app.add_option("--emulate", emulate, "Start this many emulated robots (ddrive-robot)")
        ->capture_default_str();
    app.add_option("--emulator", emulator, "The ddrive-robot executable for --emulate");
    app.add_option("--robot-auth", robot_auth,
                   "required|off: robots must answer the challenge with their key (default: "
                   "required unless --robot-bind is loopback; off only on loopback)");
    app.add_option("--serial-auth", serial_auth, "required|off: the same for serial links")
        ->capture_default_str();
    app.add_option("--robot-auth-failures", auth_failures_per_minute,
                   "Wrong answers per address and minute before its connections are refused "
                   "(0: no limit)")
        ->capture_default_str();
  }
};

class RobotService {
 public:
  // What it plugs into: the sessions (plants for bound robots, the software stop, fleet
  // events), the route table (before it is frozen) and the API context (its /metrics text).
  // `sessions` outlives the service.
  RobotService(boost::asio::io_context& io, SessionHooks& sessions, api::RouteTable& routes,
               api::Context& context, RobotServiceOptions options);
  ~RobotService();
  RobotService(const RobotService&) = delete;
  RobotService& operator=(const RobotService&) = delete;

  // Restores what `store` holds (it outlives the service), adds the routes (before the route
  // table is frozen), plugs into the session manager, starts listening and emulating.
  // @throws persistence::SqliteError, std::runtime_error, boost::system::system_error.
  // A port already in use leaves the bridge off (announced, not fatal): the dashboard and the
  // simulated sessions still work.
  void start(persistence::Store& store);
  // After the server's startup line: the bridge's own line ("ddrive-server robot bridge on
  // ADDR:PORT") and what start() found, so that nothing precedes the startup line.
  void announce();
  // On SIGTERM, after the sessions stopped: every robot gets 0 0 now, the links close once
  // that is written, the emulated robots end.
  void shutdown();

  std::uint16_t port() const { return acceptor_ ? acceptor_->port() : 0; }
  RobotRegistry& registry() { return *registry_; }
  persistence::Store* store() { return store_; }

 private:
  RegistryHooks make_hooks();
  void configure_auth();
  void restore();
  // The key of `id`: its key among `stored` (id -> hex), or a new one, stored and enrolled.
  std::string enroll(const std::string& id, const std::map<std::string, std::string>& stored);
  void add_metrics();
  void spawn_emulators();

  boost::asio::io_context& io_;
  SessionHooks& sessions_;
  api::RouteTable& routes_;
  api::Context& context_;
  RobotServiceOptions options_;
  persistence::Store* store_ = nullptr;
  std::unique_ptr<RobotRegistry> registry_;
  std::shared_ptr<RobotAcceptor> acceptor_;
  std::vector<std::shared_ptr<SerialConnector>> serial_;
  std::vector<std::string> notes_;     // info lines for announce()
  std::vector<std::string> warnings_;  // warning lines for announce()
  std::string bridge_error_;
  EmulatorLauncher emulators_;  // last: its processes end first
};

}  // namespace ddrive::robot
