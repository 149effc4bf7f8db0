#include "ddrive/allocator/allocator.h"

#ifdef DDRIVE_MIMALLOC
#include <mimalloc.h>

#include <cstdlib>
#endif

namespace ddrive::server {

void configure_allocator() {
#ifdef DDRIVE_MIMALLOC
  // mimalloc read its options at load; only the large pages differ from its defaults here.
  if (std::getenv("MIMALLOC_LARGE_OS_PAGES") == nullptr) {
    mi_option_enable(mi_option_large_os_pages);
  }
#endif
}

}  // namespace ddrive::server
