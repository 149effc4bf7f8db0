// Storage for the operation of one asynchronous call at a time (a stream client's write, a
// session's timer wait), after Asio's allocation example. Asio allocates each operation with
// the handler's associated allocator; its default recycles one block per thread, of at most
// 1020 bytes, and a socket write started by Beast's WebSocket write is larger (it holds up to
// 64 buffers), so without this every streamed frame costs a malloc and a free of it, and the
// timer's wait another pair when the write's block has evicted the recycled one.
#pragma once

#include <cstddef>
#include <new>
#include <utility>

namespace ddrive::server {

class HandlerMemory {
 public:
  // A WebSocket write's socket operation on a plain stream is 1,120 bytes with Boost 1.74; a
  // larger request, or one while the storage is taken, is allocated as usual.
  static constexpr std::size_t kBytes = 2048;

  HandlerMemory() = default;
  HandlerMemory(const HandlerMemory&) = delete;
  HandlerMemory& operator=(const HandlerMemory&) = delete;

  void* allocate(std::size_t size) {
    if (!in_use_ && size <= kBytes) {
      in_use_ = true;
      return storage_;
    }
    return ::operator new(size);
  }

  void deallocate(void* pointer) noexcept {
    if (pointer == static_cast<void*>(storage_)) {
      in_use_ = false;
    } else {
      ::operator delete(pointer);
    }
  }

 private:
  alignas(std::max_align_t) std::byte storage_[kBytes];
  bool in_use_ = false;  // the calls are serialized (one strand, or one context's thread)
};

// The allocator Asio finds on a handler wrapped by with_memory().
template <class T>
class HandlerAllocator {
 public:
  using value_type = T;

  explicit HandlerAllocator(HandlerMemory& memory) noexcept : memory_(&memory) {}
  template <class U>
  HandlerAllocator(const HandlerAllocator<U>& other) noexcept  // NOLINT: rebinding converts
      : memory_(other.memory_) {}

  T* allocate(std::size_t n) { return static_cast<T*>(memory_->allocate(sizeof(T) * n)); }
  void deallocate(T* pointer, std::size_t /*n*/) noexcept { memory_->deallocate(pointer); }

  template <class U>
  bool operator==(const HandlerAllocator<U>& other) const noexcept {
    return memory_ == other.memory_;
  }

 private:
  template <class>
  friend class HandlerAllocator;
  HandlerMemory* memory_;
};

// A completion handler whose operation lives in `memory`. The handler must keep the owner of
// `memory` alive (a shared_from_this capture): Asio frees the operation before it calls the
// handler, and destroys the handler last.
template <class Handler>
class MemoryBoundHandler {
 public:
  using allocator_type = HandlerAllocator<Handler>;

  MemoryBoundHandler(HandlerMemory& memory, Handler handler)
      : memory_(&memory), handler_(std::move(handler)) {}

  allocator_type get_allocator() const noexcept { return allocator_type(*memory_); }

  template <class... Args>
  void operator()(Args&&... args) {
    handler_(std::forward<Args>(args)...);
  }

 private:
  HandlerMemory* memory_;
  Handler handler_;
};

template <class Handler>
MemoryBoundHandler<Handler> with_memory(HandlerMemory& memory, Handler handler) {
  return MemoryBoundHandler<Handler>(memory, std::move(handler));
}

}  // namespace ddrive::server
