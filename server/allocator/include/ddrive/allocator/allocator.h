// The process's allocator, set up before anything else runs in main().
#pragma once

namespace ddrive::server {

// With DDRIVE_MIMALLOC (the default outside the sanitizer builds), ddrive-server runs on
// mimalloc and asks it for 2 MiB pages (transparent huge pages where the kernel allows them):
// a running fleet's history grows by ~8 KiB a second a session, and with 4 KiB pages every
// 4 KiB of it is a page fault (on a virtual machine a fault costs several microseconds; the
// counts are in tests/bench/RESULTS.md). Every thread started after this call gets them from
// its first segment on (eager commit, MIMALLOC_EAGER_COMMIT_DELAY=0), and memory in such pages
// stays with the process once freed, for the next runs, instead of going back to the system
// and faulting in again (the soak's RSS swings: tests/soak/README.md). MIMALLOC_LARGE_OS_PAGES
// and MIMALLOC_EAGER_COMMIT_DELAY in the environment still decide. Without DDRIVE_MIMALLOC
// this does nothing.
void configure_allocator();

}  // namespace ddrive::server
