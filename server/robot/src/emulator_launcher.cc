#include "ddrive/robot/emulator_launcher.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>

namespace ddrive::robot {
namespace fs = std::filesystem;

EmulatorLauncher::~EmulatorLauncher() {
  for (const pid_t pid : pids_) {
    ::kill(pid, SIGTERM);
    ::waitpid(pid, nullptr, 0);
  }
}

std::string EmulatorLauncher::find_executable(const std::string& executable) {
  if (!executable.empty()) return executable;
  std::error_code error;
  const fs::path self = fs::read_symlink("/proc/self/exe", error).parent_path();
  for (const fs::path& candidate :
       {self / "ddrive-robot", self / "robot_emulator" / "ddrive-robot"}) {
    if (fs::exists(candidate, error)) return candidate.string();
  }
  return {};
}

std::optional<std::string> EmulatorLauncher::launch(const std::string& executable,
                                                    std::uint16_t port, int count,
                                                    const std::string& keys) {
  const int key_fd = ::memfd_create("ddrive-robot-keys", MFD_CLOEXEC);
  if (key_fd < 0 ||
      ::write(key_fd, keys.data(), keys.size()) != static_cast<ssize_t>(keys.size())) {
    if (key_fd >= 0) ::close(key_fd);
    return "cannot hand the emulated robots their keys";
  }
  // The report's motors (slope 13, L 100), so that a first session tracks well even
  // before a calibration; ddrive-robot --vary spreads them for a fleet of its own. Without
  // --id its robots are emu-1..emu-N, even for N = 1.
  std::vector<std::string> args = {executable,
                                   "--port",
                                   std::to_string(port),
                                   "--count",
                                   std::to_string(count),
                                   "--seed",
                                   std::to_string(::getpid()),
                                   "--key-file",
                                   "/dev/fd/3"};
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid == 0) {
    // The emulated robots end with the server, even a killed one.
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) ::_exit(0);
    // Their statistics would mix with the server's output.
    if (const int null = ::open("/dev/null", O_WRONLY); null >= 0) ::dup2(null, 1);
    // dup2 clears close-on-exec on the copy; a descriptor already at 3 keeps it, so clear it.
    if (key_fd == 3) {
      ::fcntl(3, F_SETFD, 0);
    } else {
      ::dup2(key_fd, 3);
    }
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  ::close(key_fd);
  if (pid < 0) return "cannot start " + executable;
  pids_.push_back(pid);
  return std::nullopt;
}

void EmulatorLauncher::stop() {
  for (const pid_t pid : pids_) ::kill(pid, SIGTERM);
}

}  // namespace ddrive::robot
