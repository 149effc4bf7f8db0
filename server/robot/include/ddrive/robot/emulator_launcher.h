// Starts emulated robots (ddrive-robot processes) beside the server for a first run: they
// dial the bridge, get their keys through an inherited in-memory file, and end with the
// server, even a killed one.
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace ddrive::robot {

class EmulatorLauncher {
 public:
  EmulatorLauncher() = default;
  // Ends every process started (SIGTERM) and waits for each.
  ~EmulatorLauncher();
  EmulatorLauncher(const EmulatorLauncher&) = delete;
  EmulatorLauncher& operator=(const EmulatorLauncher&) = delete;

  // `executable`, or when empty the ddrive-robot next to this program (or in its
  // robot_emulator/ folder); empty when there is none.
  static std::string find_executable(const std::string& executable);

  // Runs `executable` with `count` robots dialling the bridge on `port` of loopback, their keys
  // ("ID KEYHEX" lines) on descriptor 3: never on a command line (visible to every user in
  // ps) and never on disk. Its output goes to /dev/null. Nothing, or why it could not start.
  std::optional<std::string> launch(const std::string& executable, std::uint16_t port, int count,
                                    const std::string& keys);

  // SIGTERM to every process started, without waiting.
  void stop();

 private:
  std::vector<pid_t> pids_;
};

}  // namespace ddrive::robot
