// The allocator ddrive-server runs on (ddrive/allocator/allocator.h), linked the way the server
// links it: the process's malloc must be mimalloc's, with its 2 MiB pages on. A link that let
// glibc's malloc win would pass every other test and lose the page-fault cut silently.
#include "ddrive/allocator/allocator.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>

#ifdef DDRIVE_MIMALLOC
#include <mimalloc.h>
#endif

namespace {

TEST(Allocator, MallocAndNewAreMimallocsWithLargePages) {
#ifdef DDRIVE_MIMALLOC
  ASSERT_EQ(std::getenv("MIMALLOC_LARGE_OS_PAGES"), nullptr) << "the environment decides";
  ddrive::server::configure_allocator();
  EXPECT_TRUE(mi_option_is_enabled(mi_option_large_os_pages));
  void* block = std::malloc(64);
  EXPECT_TRUE(mi_is_in_heap_region(block)) << "malloc is not mimalloc's";
  std::free(block);
  const auto object = std::make_unique<char[]>(64);
  EXPECT_TRUE(mi_is_in_heap_region(object.get())) << "operator new is not mimalloc's";
#else
  GTEST_SKIP() << "built without DDRIVE_MIMALLOC (a sanitizer build or -DDDRIVE_MIMALLOC=OFF)";
#endif
}

#ifdef DDRIVE_MIMALLOC
// The mapping of /proc/self/smaps that holds `address`: its Rss [KiB] and its VmFlags.
struct Mapping {
  long rss_kib = -1;
  std::string flags;
};
Mapping mapping_of(std::uintptr_t at) {
  std::ifstream smaps("/proc/self/smaps");
  Mapping found;
  bool inside = false;
  for (std::string line; std::getline(smaps, line);) {
    std::uintptr_t begin = 0;
    std::uintptr_t end = 0;
    char dash = 0;
    std::istringstream range(line);
    if (range >> std::hex >> begin >> dash >> end && dash == '-' && line.find(':') > 12) {
      inside = begin <= at && at < end;
    } else if (inside && line.rfind("Rss:", 0) == 0) {
      found.rss_kib = std::strtol(line.c_str() + 4, nullptr, 10);
    } else if (inside && line.rfind("VmFlags:", 0) == 0) {
      found.flags = line.substr(8) + " ";
      return found;
    }
  }
  return found;
}
#endif

// The server's threads (its I/O threads, the robot bridge, a compare job) start after
// configure_allocator(). Each lives in its first 32 MiB segment below a few thousand sessions,
// which mimalloc by default commits lazily, without large pages, and decommits 25 ms after a
// free: the soak's RSS fell by a fleet's histories at each software stop and faulted them in
// again over the next lap, and the 2 MiB pages never applied (AnonHugePages 0).
TEST(Allocator, AThreadStartedAfterTheSetupGetsLargePagesAndKeepsWhatItFrees) {
#ifdef DDRIVE_MIMALLOC
  ASSERT_EQ(std::getenv("MIMALLOC_EAGER_COMMIT_DELAY"), nullptr) << "the environment decides";
  ddrive::server::configure_allocator();
  EXPECT_EQ(mi_option_get(mi_option_eager_commit_delay), 0);
  Mapping advised;
  Mapping freed;
  std::thread([&] {
    // 4 MiB: a large object of mimalloc's (above 512 KiB), in the thread's own segment.
    constexpr std::size_t kSize = 4 << 20;
    char* block = static_cast<char*>(std::malloc(kSize));
    ASSERT_NE(block, nullptr);
    std::memset(block, 1, kSize);
    const auto at = reinterpret_cast<std::uintptr_t>(block);
    advised = mapping_of(at);
    std::free(block);
    // Past the 25 ms decommit delay; a collection then does what is due.
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    mi_collect(false);
    freed = mapping_of(at);
  }).join();
  if (std::ifstream("/sys/kernel/mm/transparent_hugepage/enabled")) {
    // madvise(MADV_HUGEPAGE): the kernel marks the mapping "hg".
    EXPECT_NE(advised.flags.find(" hg "), std::string::npos) << "VmFlags:" << advised.flags;
  }
  // The 4 MiB written stay resident once freed (the mapping's Rss, that thread's segment).
  EXPECT_GE(freed.rss_kib, 4096) << "the freed block went back to the system";
#else
  GTEST_SKIP() << "built without DDRIVE_MIMALLOC (a sanitizer build or -DDDRIVE_MIMALLOC=OFF)";
#endif
}

}  // namespace
