// A counter that many threads add to and few read (/metrics' step count): each thread adds to
// its own cache line, so the two contexts' run loops, each counting every step of its
// sessions, do not pass one line back and forth between cores 40,000 times a second.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>

namespace ddrive::server {

class ShardedCounter {
 public:
  void add(long count) noexcept {
    shards_[shard()].value.fetch_add(count, std::memory_order_relaxed);
  }

  // The sum of what was added; adds racing with it may or may not be in it.
  long total() const noexcept {
    long sum = 0;
    for (const Shard& s : shards_) sum += s.value.load(std::memory_order_relaxed);
    return sum;
  }

 private:
  static constexpr std::size_t kShards = 16;  // threads beyond it share shards, still correct
  struct alignas(64) Shard {
    std::atomic<long> value{0};
  };

  static std::size_t shard() noexcept {
    static std::atomic<std::size_t> next{0};
    thread_local const std::size_t mine = next.fetch_add(1, std::memory_order_relaxed) % kShards;
    return mine;
  }

  std::array<Shard, kShards> shards_;
};

}  // namespace ddrive::server
