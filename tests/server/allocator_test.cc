// The allocator ddrive-server runs on (ddrive/allocator/allocator.h), linked the way the server
// links it: the process's malloc must be mimalloc's, with its 2 MiB pages on. A link that let
// glibc's malloc win would pass every other test and lose the page-fault cut silently.
#include "ddrive/allocator/allocator.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <memory>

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

}  // namespace
