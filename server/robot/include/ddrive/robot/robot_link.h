// What a robot's connection offers the rest of the bridge, whatever carries it (TCP, serial).
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace ddrive::robot {

// Link figures, counted by the link's reader and writer, read from anywhere.
struct LinkCounters {
  std::atomic<std::uint64_t> lines{0};      // well-formed lines received
  std::atomic<std::uint64_t> malformed{0};  // malformed, overlong, binary or unexpected lines
  std::atomic<std::uint64_t> bytes_in{0};
  std::atomic<std::uint64_t> commands{0};  // CMD lines queued
  std::atomic<std::uint64_t> dropped{0};   // lines not sent because the write queue was full
};

class RobotLink {
 public:
  virtual ~RobotLink() = default;
  // Queues one line for the robot; thread-safe, never blocks.
  virtual void send(std::string line) = 0;
  // Closes the link after what is queued has been written (at most a short grace period);
  // thread-safe.
  virtual void close() = 0;
  virtual std::string_view transport() const = 0;  // "tcp" or "serial"
  virtual std::string peer() const = 0;            // address:port or device
  // [bytes] that arrived from the robot and wait, not read yet by the bridge (its thread
  // behind its queue); thread-safe, never blocks. 0 when closed or not known.
  virtual std::size_t unread() const noexcept { return 0; }
  LinkCounters& counters() { return counters_; }

 private:
  LinkCounters counters_;
};

}  // namespace ddrive::robot
