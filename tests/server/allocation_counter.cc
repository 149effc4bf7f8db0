#include "allocation_counter.h"

#include <cstdlib>
#include <new>

namespace ddrive::test {

thread_local bool counting_allocations = false;
thread_local long allocations = 0;

}  // namespace ddrive::test

// The replacements: every other form of new and delete ends in these.
void* operator new(std::size_t size) {
  if (ddrive::test::counting_allocations) ++ddrive::test::allocations;
  if (void* pointer = std::malloc(size == 0 ? 1 : size)) return pointer;
  throw std::bad_alloc();
}
void operator delete(void* pointer) noexcept { std::free(pointer); }
void operator delete(void* pointer, std::size_t /*size*/) noexcept { std::free(pointer); }
