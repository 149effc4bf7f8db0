// ddrive-server's own flags, beside the config they fill (the robot bridge's are
// RobotServiceOptions::add_flags, the run recorder's RunRecorderOptions::add_flags).
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "server_config.h"

namespace ddrive::app {

struct ServerFlags {
  server::ServerConfig config;
  std::string token_file;  // its first line is the token
  // The timeouts as given [s]; apply() puts them into config.limits.
  double read_timeout = 10.0;
  double idle_timeout = 60.0;
  double ws_stuck_timeout = 5.0;
  double ws_idle_timeout = 30.0;

  // Adds --config, --bind, --port, --token, --token-file, --web, --data-dir, --tls-cert,
  // --tls-key, --host, --allow-origin, --threads, --log-level and the limits' flags.
  void add_flags(CLI::App& app);
  // After parsing: the timeouts into config.limits.
  void apply();
};

}  // namespace ddrive::app
