// A per-thread cache of the blocks of asynchronous operations too large for Asio's own
// recycling. Asio allocates each operation with its handler's associated allocator, by
// default from one recycled block per thread of at most 1020 bytes; a socket write started by
// Beast's WebSocket write is larger (1,120 bytes with Boost 1.74: it holds up to 64 buffers),
// so every streamed frame would malloc and free it, and the allocation would evict the block
// Asio keeps for the session timer's next wait (malloc and free again).
//
// A cache per thread, not storage per connection: at 2,000 sessions a connection's own block
// is cold by its next frame, 50 ms later, where the block the last write on this thread freed
// is still in the cache.
//
// The cache holds as many blocks as the thread has had writes in flight at once, up to
// kMaxBlocks: the sessions whose timers share a wake-up all write before any write
// completes (Asio runs completions after the handler that started them), some 40 at 2,000
// sessions per thread and tick. A shallower cache sends every write past its depth to
// malloc, beyond glibc's thread cache, and the free gives the arena's top back to the
// system, to be grown again page by page. (The measurements: tests/bench/RESULTS.md.)
#pragma once

#include <cstddef>
#include <new>
#include <utility>

namespace ddrive::server {

class ThreadBlockCache {
 public:
  static constexpr std::size_t kBlockBytes = 2048;  // larger requests go to the heap as usual
  static constexpr std::size_t kMaxBlocks = 1024;   // 2 MiB a thread at most

  static void* allocate(std::size_t size) {
    if (size > kBlockBytes) return ::operator new(size);
    Slots& slots = local();
    if (slots.free != nullptr) {
      FreeBlock* block = slots.free;
      slots.free = block->next;
      --slots.count;
      return block;
    }
    return ::operator new(kBlockBytes);
  }

  // A block may come back on another thread than the one that gave it: it joins that
  // thread's cache (every block has the same size).
  static void deallocate(void* pointer, std::size_t size) noexcept {
    if (size <= kBlockBytes) {
      Slots& slots = local();
      if (slots.count < kMaxBlocks) {
        slots.free = ::new (pointer) FreeBlock{slots.free};
        ++slots.count;
        return;
      }
    }
    ::operator delete(pointer);
  }

 private:
  struct FreeBlock {
    FreeBlock* next;
  };
  struct Slots {
    FreeBlock* free = nullptr;  // a stack: the block freed last, still warm, goes out first
    std::size_t count = 0;
    ~Slots() {
      while (free != nullptr) ::operator delete(std::exchange(free, free->next));
    }
  };
  static Slots& local() noexcept {
    thread_local Slots slots;
    return slots;
  }
};

// The allocator Asio finds on a handler wrapped by recycled().
template <class T>
class RecyclingAllocator {
 public:
  using value_type = T;

  RecyclingAllocator() noexcept = default;
  template <class U>
  RecyclingAllocator(const RecyclingAllocator<U>& /*other*/) noexcept {}  // NOLINT: rebinding

  T* allocate(std::size_t n) { return static_cast<T*>(ThreadBlockCache::allocate(sizeof(T) * n)); }
  void deallocate(T* pointer, std::size_t n) noexcept {
    ThreadBlockCache::deallocate(pointer, sizeof(T) * n);
  }

  template <class U>
  bool operator==(const RecyclingAllocator<U>& /*other*/) const noexcept {
    return true;
  }
};

// A completion handler whose operation's block comes from ThreadBlockCache.
template <class Handler>
class RecycledHandler {
 public:
  using allocator_type = RecyclingAllocator<Handler>;

  explicit RecycledHandler(Handler handler) : handler_(std::move(handler)) {}

  allocator_type get_allocator() const noexcept { return allocator_type(); }

  template <class... Args>
  void operator()(Args&&... args) {
    handler_(std::forward<Args>(args)...);
  }

 private:
  Handler handler_;
};

template <class Handler>
RecycledHandler<Handler> recycled(Handler handler) {
  return RecycledHandler<Handler>(std::move(handler));
}

}  // namespace ddrive::server
