#include "message_pool.h"

#include <array>
#include <new>

namespace ddrive::server {
namespace {

constexpr std::size_t kMaxPooled = 64;  // per thread and kind: a step gives one, takes one
constexpr std::size_t kMaxPooledCapacity = 4096;  // [characters]
// The count's block: shared_ptr's control block with a deleter and an allocator, 32 bytes
// with libstdc++ (two counts, the vtable, the pointer; the empty deleter and allocator add
// nothing). Requests up to this size take a block of it.
constexpr std::size_t kCountBlockBytes = 64;

// At most kMaxPooled pointers, the last given the first taken.
template <class T>
class Stack {
 public:
  bool push(T* item) noexcept {
    if (count_ == items_.size()) return false;
    items_[count_++] = item;
    return true;
  }
  T* pop() noexcept { return count_ == 0 ? nullptr : items_[--count_]; }

 private:
  std::array<T*, kMaxPooled> items_{};
  std::size_t count_ = 0;
};

struct Pools {
  Stack<std::string> strings;
  Stack<void> blocks;
  ~Pools();
};

// Constant-initialized and trivially destructible: still readable while the thread's other
// objects are destroyed, when a message they held may go after the pools have gone.
thread_local bool pools_gone = false;

Pools* local_pools() noexcept {
  if (pools_gone) return nullptr;
  thread_local Pools pools;
  return &pools;
}

Pools::~Pools() {
  while (std::string* string = strings.pop()) delete string;
  while (void* block = blocks.pop()) ::operator delete(block);
  pools_gone = true;
}

// The deleter: the string goes back to the pool of the thread that lets it go last.
struct Recycle {
  void operator()(std::string* message) const noexcept {
    Pools* pools = local_pools();
    if (pools == nullptr || message->capacity() > kMaxPooledCapacity ||
        !pools->strings.push(message)) {
      delete message;
    }
  }
};

// The allocator of the shared count's block.
template <class T>
struct CountAllocator {
  using value_type = T;

  CountAllocator() noexcept = default;
  template <class U>
  CountAllocator(const CountAllocator<U>& /*other*/) noexcept {}  // NOLINT: rebinding

  T* allocate(std::size_t n) {
    const std::size_t bytes = sizeof(T) * n;
    if (bytes > kCountBlockBytes) return static_cast<T*>(::operator new(bytes));
    Pools* pools = local_pools();
    void* block = pools != nullptr ? pools->blocks.pop() : nullptr;
    return static_cast<T*>(block != nullptr ? block : ::operator new(kCountBlockBytes));
  }
  void deallocate(T* pointer, std::size_t n) noexcept {
    Pools* pools = sizeof(T) * n <= kCountBlockBytes ? local_pools() : nullptr;
    if (pools == nullptr || !pools->blocks.push(pointer)) ::operator delete(pointer);
  }

  template <class U>
  bool operator==(const CountAllocator<U>& /*other*/) const noexcept {
    return true;
  }
};

}  // namespace

std::shared_ptr<std::string> make_message(std::size_t capacity) {
  Pools* pools = local_pools();
  std::string* message = pools != nullptr ? pools->strings.pop() : nullptr;
  if (message != nullptr) {
    message->clear();
  } else {
    message = new std::string;
  }
  message->reserve(capacity);  // nothing to do for a pooled string of the same kind
  // Should the count's block fail to allocate, the deleter takes the string back.
  return std::shared_ptr<std::string>(message, Recycle{}, CountAllocator<std::string>{});
}

}  // namespace ddrive::server
