#pragma once
// The priority of the server's background threads: the ones whose work has a deadline far
// away (the recording writer's batch, the fleet map's tick, SQLite writes, comparison and
// tuning jobs) next to the ones whose work is due now (the control steps, the streams).

#include <sys/resource.h>
#include <unistd.h>

namespace ddrive::threads {

// The nice value of a background thread: about a tenth of a normal thread's CPU weight when
// both want a core (the kernel's weights fall by 1.25x a step: 1024 at 0, 110 at 10).
inline constexpr int kBackgroundNice = 10;

// Lowers the calling thread, and only it, to kBackgroundNice: Linux nice values are per
// thread (the thread id, not the process's). Returns false where that is not allowed (a
// sandbox, a seccomp filter); the thread then runs at its creator's priority, which is
// correct, only less polite.
inline bool lower_this_threads_priority() noexcept {
  return ::setpriority(PRIO_PROCESS, static_cast<id_t>(::gettid()), kBackgroundNice) == 0;
}

}  // namespace ddrive::threads
