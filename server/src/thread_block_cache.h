// A per-thread cache of the blocks of asynchronous operations too large for Asio's own
// recycling. Asio allocates each operation with its handler's associated allocator, by
// default from one recycled block per thread of at most 1020 bytes; a socket write started by
// Beast's WebSocket write is larger (1,120 bytes with Boost 1.74: it holds up to 64 buffers),
// so every streamed frame would malloc and free it, and the allocation would evict the block
// Asio keeps for the session timer's next wait (malloc and free again).
//
// A cache per thread, not storage per connection: at 2,000 sessions a connection's own block
// is cold by its next frame, 50 ms later, where the block the last write on this thread freed
// is still in the cache (2 kB of storage per connection measured 20.8 against 19.3 us of
// server CPU a frame, medians of five runs; this cache 20.7 against 23.4, then 17.5 against
// 18.1: within the machine's noise, but a malloc and a free fewer per frame).
#pragma once

#include <array>
#include <cstddef>
#include <new>
#include <utility>

namespace ddrive::server {

class ThreadBlockCache {
 public:
  static constexpr std::size_t kBlockBytes = 2048;  // larger requests go to the heap as usual

  static void* allocate(std::size_t size) {
    if (size > kBlockBytes) return ::operator new(size);
    Slots& slots = local();
    if (slots.count > 0) return slots.blocks[--slots.count];
    return ::operator new(kBlockBytes);
  }

  // A block may come back on another thread than the one that gave it: it joins that
  // thread's cache (every block has the same size).
  static void deallocate(void* pointer, std::size_t size) noexcept {
    if (size <= kBlockBytes) {
      Slots& slots = local();
      if (slots.count < slots.blocks.size()) {
        slots.blocks[slots.count++] = pointer;
        return;
      }
    }
    ::operator delete(pointer);
  }

 private:
  struct Slots {
    std::array<void*, 4> blocks{};  // a write in flight per connection; a few at once at most
    std::size_t count = 0;
    ~Slots() {
      for (std::size_t i = 0; i < count; ++i) ::operator delete(blocks[i]);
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
