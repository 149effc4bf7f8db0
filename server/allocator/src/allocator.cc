#include "ddrive/allocator/allocator.h"

#ifdef DDRIVE_MIMALLOC
#include <mimalloc.h>

#include <cstdlib>
#endif

namespace ddrive::server {

#ifdef DDRIVE_MIMALLOC
namespace {

// mimalloc read its options at load, the environment's MIMALLOC_<NAME> among them: a value
// set there is left alone.
void set_unless_in_environment(const char* name, mi_option_t option, long value) {
  if (std::getenv(name) == nullptr) mi_option_set(option, value);
}

}  // namespace
#endif

void configure_allocator() {
#ifdef DDRIVE_MIMALLOC
  set_unless_in_environment("MIMALLOC_LARGE_OS_PAGES", mi_option_large_os_pages, 1);
  // mimalloc's default (1) commits a thread's first 32 MiB segment lazily, without large
  // pages, and gives its freed spans back 25 ms after their last free. Each of the server's
  // threads lives in its first segment below a few thousand sessions, so the large pages
  // never applied there, and a software stop that ended every run returned the fleet's
  // histories at once, to fault them in again page by page over the next lap.
  set_unless_in_environment("MIMALLOC_EAGER_COMMIT_DELAY", mi_option_eager_commit_delay, 0);
#endif
}

}  // namespace ddrive::server
