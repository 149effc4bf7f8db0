// Counts the allocations a thread makes while it asks to: this test program replaces the
// global operator new (allocation_counter.cc) and counts each call made on a thread whose
// counting_allocations is set.
#pragma once

namespace ddrive::test {

extern thread_local bool counting_allocations;
extern thread_local long allocations;

}  // namespace ddrive::test
