// One io_context per thread, connections and sessions spread round-robin. A single
// io_context run by several threads wakes the others on every handler (futex traffic and
// context switches that cost more than the handlers themselves on a small machine); with one
// context per thread, a connection's handlers stay on one thread and only cross-session
// messages (a frame to a stream client on another thread) cross. Each context is run by
// exactly one thread: tracking sessions and their plain stream clients rely on it in place of
// a strand.
#pragma once

#include <atomic>
#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <memory>
#include <thread>
#include <vector>

namespace ddrive::server {

class IoPool {
 public:
  explicit IoPool(unsigned size) {
    for (unsigned i = 0; i < std::max(1U, size); ++i) {
      contexts_.push_back(std::make_unique<boost::asio::io_context>(1));
      guards_.emplace_back(boost::asio::make_work_guard(*contexts_.back()));
    }
  }

  // Where the listener, signals and the fleet tick live.
  boost::asio::io_context& main() { return *contexts_.front(); }
  // The next context for a connection, round-robin. Thread-safe.
  boost::asio::io_context& next() {
    return *contexts_[next_.fetch_add(1, std::memory_order_relaxed) % contexts_.size()];
  }
  // The next context for a session: a counter of its own, so that the interleaving of
  // connections and sessions cannot put every session on one context.
  boost::asio::io_context& next_session() {
    return *contexts_[next_session_.fetch_add(1, std::memory_order_relaxed) % contexts_.size()];
  }
  std::size_t size() const { return contexts_.size(); }

  // Runs every context, each on a thread of its own, until stop(). Not the calling thread: the
  // process's first thread allocated before configure_allocator() (the allocator's setup for
  // the threads started after it), and the sessions' histories in its heap went back to the
  // system whenever they were freed together (ddrive/allocator/allocator.h).
  void run() {
    std::vector<std::thread> threads;
    for (auto& context : contexts_) {
      threads.emplace_back([context = context.get()] { context->run(); });
    }
    for (auto& thread : threads) thread.join();
  }
  void stop() {
    for (auto& context : contexts_) context->stop();
  }

  // After run(): completes what is ready on every context (aborted timers, closed sockets),
  // so no context is destroyed holding handlers that refer to objects of another.
  void drain() {
    guards_.clear();
    for (int round = 0; round < 100; ++round) {
      std::size_t ran = 0;
      for (auto& context : contexts_) {
        context->restart();
        ran += context->poll();
      }
      if (ran == 0) break;
    }
  }

 private:
  std::vector<std::unique_ptr<boost::asio::io_context>> contexts_;
  std::vector<boost::asio::executor_work_guard<boost::asio::io_context::executor_type>> guards_;
  std::atomic<std::size_t> next_{0};
  std::atomic<std::size_t> next_session_{0};
};

}  // namespace ddrive::server
