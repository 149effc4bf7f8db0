// Server parts without sockets: Host/Origin policy, rate limiter, the handler block cache, the
// sharded step counter, the session registry and its run loop on an io_context.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <thread>
#include <vector>

#include "allocation_counter.h"
#include "ddrive/api/problem.h"
#include "io_pool.h"
#include "message_pool.h"
#include "model_plant.h"
#include "rate_limiter.h"
#include "security.h"
#include "session_manager.h"
#include "sharded_counter.h"
#include "static_files.h"
#include "thread_block_cache.h"

namespace ddrive::server {
namespace {

using nlohmann::json;

TEST(HostPolicy, LoopbackBind) {
  const HostPolicy policy("127.0.0.1", 8080, {"robots.lab"}, {"https://ui.lab"});
  EXPECT_TRUE(policy.host_allowed("127.0.0.1:8080"));
  EXPECT_TRUE(policy.host_allowed("localhost:8080"));
  EXPECT_TRUE(policy.host_allowed("localhost"));
  EXPECT_TRUE(policy.host_allowed("robots.lab:8080"));
  EXPECT_FALSE(policy.host_allowed("127.0.0.1:9090"));
  EXPECT_FALSE(policy.host_allowed("evil.example:8080"));
  EXPECT_FALSE(policy.host_allowed(""));
  EXPECT_FALSE(policy.host_allowed("localhost:80x"));
  EXPECT_TRUE(policy.origin_allowed(""));
  EXPECT_TRUE(policy.origin_allowed("http://127.0.0.1:8080"));
  EXPECT_TRUE(policy.origin_allowed("https://ui.lab"));
  EXPECT_FALSE(policy.origin_allowed("http://evil.example"));
  EXPECT_FALSE(policy.origin_allowed("null"));
  EXPECT_TRUE(policy.cors_allowed("https://ui.lab"));
  EXPECT_FALSE(policy.cors_allowed("http://127.0.0.1:8080"));
}

TEST(HostPolicy, AnyAddressAcceptsIpLiteralsOnly) {
  const HostPolicy policy("0.0.0.0", 8080, {}, {});
  EXPECT_TRUE(policy.host_allowed("192.168.1.20:8080"));
  EXPECT_TRUE(policy.host_allowed("[::1]:8080"));
  EXPECT_FALSE(policy.host_allowed("attacker.example:8080"));
}

TEST(Token, Has128BitsOfHex) {
  const std::string a = generate_token();
  EXPECT_EQ(a.size(), 32U);
  EXPECT_NE(a, generate_token());
}

TEST(StaticFiles, NamesTheMissingNpmPackagesOfTheDashboard) {
  namespace fs = std::filesystem;
  const fs::path root = fs::temp_directory_path() / ("ddrive-static-" + std::to_string(::getpid()));
  fs::create_directories(root);
  std::ofstream(root / "index.html") << "<!doctype html>";
  const StaticFiles files(root);
  EXPECT_EQ(files.missing_packages(),
            (std::vector<std::string>{"node_modules/uplot/dist/uPlot.esm.js",
                                      "node_modules/uplot/dist/uPlot.min.css"}));
  fs::create_directories(root / "node_modules/uplot/dist");
  std::ofstream(root / "node_modules/uplot/dist/uPlot.esm.js") << "export default 1;";
  std::ofstream(root / "node_modules/uplot/dist/uPlot.min.css") << "";
  EXPECT_TRUE(files.missing_packages().empty());
  fs::remove_all(root);
}

TEST(ThreadBlockCache, HandsBackTheBlockLastFreedOnThisThread) {
  RecyclingAllocator<char> allocator;
  char* first = allocator.allocate(1120);  // a WebSocket write's socket operation
  char* second = allocator.allocate(64);   // one more in flight: another block
  EXPECT_NE(first, second);
  allocator.deallocate(second, 64);
  allocator.deallocate(first, 1120);
  // Last freed, first given: the block still in the cache.
  char* again = allocator.allocate(ThreadBlockCache::kBlockBytes);
  EXPECT_EQ(again, first);
  allocator.deallocate(again, ThreadBlockCache::kBlockBytes);
  // Larger than a block: the heap, never the cache.
  char* large = allocator.allocate(ThreadBlockCache::kBlockBytes + 1);
  allocator.deallocate(large, ThreadBlockCache::kBlockBytes + 1);
  EXPECT_EQ(allocator.allocate(1), first);
  allocator.deallocate(first, 1);
}

TEST(ThreadBlockCache, KeepsEveryBlockOfABurstOfWritesInFlight) {
  // The sessions sharing a timer wake-up all start their writes before any completes: 100
  // blocks out at once, all back, and the next 100 are the same blocks, not the heap's.
  RecyclingAllocator<char> allocator;
  std::vector<char*> burst;
  for (int i = 0; i < 100; ++i) burst.push_back(allocator.allocate(1120));
  for (char* block : burst) allocator.deallocate(block, 1120);
  std::vector<char*> again;
  for (int i = 0; i < 100; ++i) again.push_back(allocator.allocate(1120));
  EXPECT_TRUE(std::is_permutation(again.begin(), again.end(), burst.begin()));
  EXPECT_EQ(again.front(), burst.back());  // a stack: the block freed last goes out first
  for (char* block : again) allocator.deallocate(block, 1120);
}

TEST(MessagePool, AStepGetsBackTheStringItsLastFrameLetGo) {
  std::shared_ptr<std::string> first = make_message(640);
  first->assign(500, 'x');
  const std::string* object = first.get();
  const char* characters = first->data();
  std::shared_ptr<const std::string> shared = std::move(first);  // as the session keeps it
  std::shared_ptr<const std::string> queued = shared;            // and a write queue
  shared.reset();
  queued.reset();  // the last owner: the string goes back to this thread's pool
  std::shared_ptr<std::string> next = make_message(640);
  EXPECT_EQ(next.get(), object);
  EXPECT_EQ(next->data(), characters);  // its buffer too: no allocation
  EXPECT_TRUE(next->empty());
  EXPECT_GE(next->capacity(), 640U);
}

TEST(MessagePool, AMessageLetGoOnAnotherThreadJoinsThatThreadsPool) {
  std::shared_ptr<std::string> message = make_message(64);
  message->assign("on another thread");
  const std::string* object = message.get();
  std::thread([held = std::move(message), object]() mutable {
    EXPECT_EQ(*held, "on another thread");
    held.reset();  // pooled there; the pool frees it when the thread ends
    std::shared_ptr<std::string> there = make_message(64);
    EXPECT_EQ(there.get(), object);
    EXPECT_TRUE(there->empty());
  }).join();
}

TEST(MessagePool, ALargeStringIsFreedNotPooled) {
  std::shared_ptr<std::string> large = make_message(64);
  large->assign(100000, 'y');  // a hello with a long history, say
  large.reset();
  // Pooled, it would be the next one out (the pool is a stack).
  std::shared_ptr<std::string> next = make_message(64);
  EXPECT_LT(next->capacity(), 100000U);
}

TEST(ThreadBlockCache, AsioAllocatesATimersWaitFromIt) {
  // A wait's operation comes from the handler's allocator: in flight it holds the cache's
  // block, so a probe gets another; each handler runs with the block back (Asio frees the
  // operation before the call), and the next wait, started from the handler, takes it again.
  boost::asio::io_context io;
  RecyclingAllocator<char> allocator;
  char* const cached = allocator.allocate(1);
  allocator.deallocate(cached, 1);
  boost::asio::steady_timer timer(io);
  int fired = 0;
  int held = 0;
  std::function<void()> wait = [&] {
    timer.expires_after(std::chrono::milliseconds(1));
    timer.async_wait(recycled([&](const boost::system::error_code& ec) {
      EXPECT_FALSE(ec);
      if (++fired < 3) wait();
    }));
    char* probe = allocator.allocate(1);
    if (probe != cached) ++held;
    allocator.deallocate(probe, 1);
  };
  wait();
  io.run();
  EXPECT_EQ(fired, 3);
  EXPECT_EQ(held, 3);
  char* after = allocator.allocate(1);
  EXPECT_EQ(after, cached);
  allocator.deallocate(after, 1);
}

TEST(ShardedCounter, SumsWhatEveryThreadAdds) {
  ShardedCounter counter;
  std::vector<std::thread> threads;
  // 20 threads (more than the shards, so some share one) x 1000 adds of 3: 60,000.
  for (int t = 0; t < 20; ++t) {
    threads.emplace_back([&counter] {
      for (int i = 0; i < 1000; ++i) counter.add(3);
    });
  }
  for (std::thread& thread : threads) thread.join();
  EXPECT_EQ(counter.total(), 60000);
}

TEST(RateLimiter, BucketRefills) {
  RateLimiter limiter(10.0, 3.0);
  const auto now = RateLimiter::Clock::now();
  for (int i = 0; i < 3; ++i) EXPECT_FALSE(limiter.acquire("a", now));
  EXPECT_TRUE(limiter.acquire("a", now));
  EXPECT_FALSE(limiter.acquire("b", now));
  EXPECT_FALSE(limiter.acquire("a", now + std::chrono::milliseconds(150)));
}

// Collects what a stream client would be sent.
class Recorder final : public StreamSubscriber {
 public:
  void deliver(std::shared_ptr<const std::string> message, bool) override {
    std::lock_guard lock(mutex_);
    messages_.push_back(json::parse(*message));
  }
  void close(std::uint16_t code) override {
    std::lock_guard lock(mutex_);
    closed_ = code;
  }
  std::vector<json> messages() {
    std::lock_guard lock(mutex_);
    return messages_;
  }
  int closed() {
    std::lock_guard lock(mutex_);
    return closed_;
  }

 private:
  std::mutex mutex_;
  std::vector<json> messages_;
  int closed_ = 0;
};

class Registry : public ::testing::Test {
 protected:
  Registry() : work_(boost::asio::make_work_guard(io_)), manager_(io_, Limits{}) {
    thread_ = std::thread([this] { io_.run(); });
  }
  ~Registry() override {
    manager_.shutdown(1001);
    work_.reset();
    thread_.join();
  }
  template <class Predicate>
  bool eventually(Predicate done) {
    for (int i = 0; i < 2000 && !done(); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    return done();
  }
  // A 5 s run (100 steps) started at rate "max", streamed to `client` from its hello on.
  std::string start_at_max(const std::shared_ptr<StreamSubscriber>& client) {
    RunConfig config;
    config.duration = 5.0;
    const std::string id = manager_.create(config).id;
    manager_.find(id)->subscribe(client);
    manager_.control(id, api::Command::kStart, api::Rate{0});
    return id;
  }

  boost::asio::io_context io_;
  boost::asio::executor_work_guard<boost::asio::io_context::executor_type> work_;
  SessionManager manager_;
  std::thread thread_;
};

TEST_F(Registry, RunAtMaxRecordsEveryStepAndStreamsThemInOrder) {
  auto recorder = std::make_shared<Recorder>();
  const std::string id = start_at_max(recorder);
  ASSERT_TRUE(
      eventually([&] { return manager_.get(id, false).state == api::SessionState::kFinished; }));
  const auto messages = recorder->messages();
  ASSERT_FALSE(messages.empty());
  EXPECT_EQ(messages.front()["type"], "hello");
  long expected = 0;
  for (const json& message : messages) {
    if (message["type"] == "frame") {
      EXPECT_EQ(message["frame"]["step"], expected++);
    }
  }
  EXPECT_EQ(expected, 100);
  EXPECT_EQ(messages.back()["type"], "state");
  EXPECT_EQ(messages.back()["state"], "finished");
  EXPECT_EQ(manager_.frames(id, 0, 1000).size(), 100U);
  EXPECT_EQ(manager_.steps_total(), 100);
}

// Counts, on the session's thread, the allocations of 80 steps: from the 11th frame's
// delivery to the 91st's.
class StepAllocations final : public StreamSubscriber {
 public:
  void deliver(std::shared_ptr<const std::string> /*message*/, bool droppable) override {
    if (!droppable) return;
    ++frames_;
    if (frames_ == 11) {
      test::allocations = 0;
      test::counting_allocations = true;
    } else if (frames_ == 91) {
      test::counting_allocations = false;
      counted_.store(test::allocations);
    }
  }
  void close(std::uint16_t /*code*/) override {}
  long counted() const { return counted_.load(); }

 private:
  long frames_ = 0;  // the session's thread only
  std::atomic<long> counted_{-1};
};

TEST_F(Registry, AStepAllocatesOnlyTheHistorysBlocks) {
  // A step writes its frame message into the string of the frame before (the message
  // pool): what is left is the history, a std::deque whose blocks hold 512 bytes of frames
  // (libstdc++: 512 / sizeof(Frame) frames a block, at least one), and its map of blocks,
  // which grows a few times. So 80 steps take ceil(80 / per block) blocks and a few more.
  const long per_block = std::max(1L, static_cast<long>(512 / sizeof(Frame)));
  const long blocks = (80 + per_block - 1) / per_block;
  auto steps = std::make_shared<StepAllocations>();
  start_at_max(steps);
  ASSERT_TRUE(eventually([&] { return steps->counted() >= 0; }));
  EXPECT_GE(steps->counted(), blocks);
  EXPECT_LE(steps->counted(), blocks + 5);
}

TEST(SessionPhase, TheFirstNSessionsLeaveNoGapAboveTwoPointSixTwoOverN) {
  // The golden-ratio sequence's gaps after n points take at most three lengths, the largest
  // below golden^2 / n = 2.618 / n; an even spread would be 1 / n.
  std::vector<double> phases;
  for (std::uint64_t k = 0; k < 2000; ++k) {
    const double phase = SessionManager::phase_of(k);
    ASSERT_GE(phase, 0.0);
    ASSERT_LT(phase, 1.0);
    phases.push_back(phase);
    const std::size_t n = phases.size();
    if (n != 2 && n != 10 && n != 100 && n != 1000 && n != 2000) continue;
    std::vector<double> sorted = phases;
    std::sort(sorted.begin(), sorted.end());
    double widest = 1.0 - sorted.back() + sorted.front();  // the gap across the wrap
    for (std::size_t i = 1; i < n; ++i) widest = std::max(widest, sorted[i] - sorted[i - 1]);
    EXPECT_LT(widest, 2.618 / static_cast<double>(n)) << n << " sessions";
  }
}

TEST_F(Registry, SessionsStartedTogetherStepSpreadOverThePeriod) {
  // 100 sessions created and started in one burst at 1x (Ts 50 ms). Their timers wake on a
  // 2 ms grid: 25 slots of the period. Spread phases put about 100 / 25 = 4 sessions in each
  // slot (3 to 5 for the golden-ratio sequence); sessions anchored at their start instant
  // would share one or two slots and step in one burst.
  constexpr int kSessions = 100;
  constexpr auto kPeriod = std::chrono::milliseconds(50);
  constexpr auto kGrid = std::chrono::milliseconds(2);
  RunConfig config;
  config.duration = 600.0;
  std::vector<std::string> ids;
  for (int i = 0; i < kSessions; ++i) ids.push_back(manager_.create(config).id);
  for (const std::string& id : ids) manager_.control(id, api::Command::kStart, api::Rate{1});
  std::array<int, kPeriod / kGrid> slots{};
  for (const std::string& id : ids) {
    const auto offset = manager_.find(id)->next_step_at().time_since_epoch() % kPeriod;
    ++slots[static_cast<std::size_t>(offset / kGrid)];
  }
  for (std::size_t slot = 0; slot < slots.size(); ++slot) {
    EXPECT_GE(slots[slot], 2) << "slot " << slot;
    EXPECT_LE(slots[slot], 6) << "slot " << slot;
  }
}

// Notes, for each periodic summary it is sent, whether the fleet tick's thread sent it.
class SummaryThreads final : public StreamSubscriber {
 public:
  explicit SummaryThreads(const SessionManager& manager) : manager_(manager) {}
  void deliver(std::shared_ptr<const std::string> message, bool droppable) override {
    if (!droppable || !message->starts_with(R"({"type":"fleet)")) return;
    (manager_.on_fleet_thread() ? on_fleet_thread_ : elsewhere_).fetch_add(1);
  }
  void close(std::uint16_t) override {}
  std::atomic<int> on_fleet_thread_{0};
  std::atomic<int> elsewhere_{0};

 private:
  const SessionManager& manager_;
};

TEST_F(Registry, TheFleetSummaryIsMadeOffTheIoThreads) {
  // The fixture's one I/O thread (running io_, where the sessions step) is held by a handler
  // until two periodic summaries have come: a summary made by a handler on the I/O thread
  // would wait behind it and never come. They come, from the fleet tick's own thread.
  for (int i = 0; i < 3; ++i) manager_.create(RunConfig{});
  auto threads = std::make_shared<SummaryThreads>(manager_);
  manager_.subscribe_fleet(threads, api::FleetView::kMap);
  manager_.start();
  std::atomic<bool> held{false};
  std::atomic<bool> released{false};
  boost::asio::post(io_, [&] {
    held = true;
    released = eventually([&] { return threads->on_fleet_thread_.load() >= 2; });
  });
  ASSERT_TRUE(eventually([&] { return held && released; }));
  EXPECT_EQ(threads->elsewhere_.load(), 0);
}

TEST_F(Registry, EverySummaryCarriesTheNextTickAndItsScheduledTime) {
  // One client of each view from the start, a third that joins while the ticks run. Each is
  // sent a first message with the latest tick (n), then summaries numbered n + 1, n + 2, ...
  // (nothing drops: a Recorder takes every message), tick k at tick 0's time + k * 200 ms.
  // The two views of one tick carry the same number and time.
  manager_.create(RunConfig{});
  manager_.start();
  auto full = std::make_shared<Recorder>();
  auto map = std::make_shared<Recorder>();
  manager_.subscribe_fleet(full, api::FleetView::kFull);
  manager_.subscribe_fleet(map, api::FleetView::kMap);
  ASSERT_TRUE(eventually([&] { return map->messages().size() >= 3; }));
  auto late = std::make_shared<Recorder>();
  manager_.subscribe_fleet(late, api::FleetView::kMap);
  ASSERT_TRUE(eventually([&] { return late->messages().size() >= 4; }));
  std::map<std::uint64_t, std::int64_t> time_of;  // tick -> its time, across the clients
  for (const auto& [client, type] :
       {std::pair{full, "fleet"}, std::pair{map, "fleet_map"}, std::pair{late, "fleet_map"}}) {
    const std::vector<json> messages = client->messages();
    ASSERT_GE(messages.size(), 3U);
    const std::uint64_t first = messages[0]["tick"];
    for (std::size_t i = 0; i < messages.size(); ++i) {
      EXPECT_EQ(messages[i]["type"], type);
      const std::uint64_t tick = messages[i]["tick"];
      const std::int64_t time = messages[i]["tick_time"];
      EXPECT_EQ(tick, first + i) << type << " message " << i;
      EXPECT_EQ(time_of.emplace(tick, time).first->second, time) << "tick " << tick << " twice";
    }
  }
  // One schedule: tick 0's time is every tick's time less its number of periods.
  const std::int64_t epoch =
      time_of.begin()->second - static_cast<std::int64_t>(time_of.begin()->first) * 200;
  for (const auto& entry : time_of) {
    EXPECT_EQ(entry.second, epoch + static_cast<std::int64_t>(entry.first) * 200) << entry.first;
  }
  EXPECT_GT(epoch, 1'700'000'000'000);  // [ms since the Unix epoch]: a time of this century
}

TEST(FleetHub, AClientIsAddedOnlyWithTheLatestTicksFirstMessage) {
  // A first message made before tick 5 went out (with tick 4) is refused, so the caller makes
  // it again: the client would otherwise get tick 4's fleet, then tick 6, a gap it never had.
  FleetHub hub;
  auto client = std::make_shared<Recorder>();
  const auto text = [](const std::string& s) { return std::make_shared<const std::string>(s); };
  hub.broadcast_summary({5, 1000}, nullptr, text(R"({"type":"fleet_map","tick":5})"));
  EXPECT_EQ(hub.last_tick().number, 5U);
  EXPECT_EQ(hub.last_tick().time, 1000);
  EXPECT_FALSE(hub.subscribe(client, api::FleetView::kMap, text(R"({"first":4})"), 4));
  EXPECT_TRUE(client->messages().empty());
  EXPECT_EQ(hub.size(), 0U);
  EXPECT_TRUE(hub.subscribe(client, api::FleetView::kMap, text(R"({"first":5})"), 5));
  // Asked to, the hub adds a client whose first message is late (the last of its tries).
  auto late = std::make_shared<Recorder>();
  EXPECT_TRUE(hub.subscribe(late, api::FleetView::kMap, text(R"({"first":3})"), 3, true));
  EXPECT_EQ(hub.size(), 2U);
  hub.broadcast_summary({6, 1200}, nullptr, text(R"({"type":"fleet_map","tick":6})"));
  const std::vector<json> messages = client->messages();
  ASSERT_EQ(messages.size(), 2U);
  EXPECT_EQ(messages[0]["first"], 5);
  EXPECT_EQ(messages[1]["tick"], 6);
  EXPECT_EQ(late->messages().size(), 2U);  // its late first, then tick 6
}

// Holds its session's lock from inside deliver() until released: a thread set aside by the
// scheduler inside a session's lock (the fleet summary's snapshot runs at nice 10), which a
// real stream client never is.
class LockHolder final : public StreamSubscriber {
 public:
  void deliver(std::shared_ptr<const std::string> /*message*/, bool /*droppable*/) override {
    std::unique_lock lock(mutex_);
    holding_ = true;
    changed_.notify_all();
    changed_.wait(lock, [this] { return released_; });
  }
  void close(std::uint16_t /*code*/) override {}
  void wait_until_holding() {
    std::unique_lock lock(mutex_);
    changed_.wait(lock, [this] { return holding_; });
  }
  void release() {
    std::lock_guard lock(mutex_);
    released_ = true;
    changed_.notify_all();
  }

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  bool holding_ = false;
  bool released_ = false;
};

TEST_F(Registry, ASessionHeldByAnotherThreadDoesNotStallTheOthersOnItsThread) {
  // Two sessions step on the fixture's one I/O thread, at 10x (a step every 5 ms). While
  // another thread holds `held`'s lock, its steps come due: a step that waited for the lock
  // would hold the I/O thread, and `other` would send no frame until the lock is let go.
  RunConfig config;
  config.duration = 600.0;
  const std::string held = manager_.create(config).id;
  const std::string other = manager_.create(config).id;
  auto held_frames = std::make_shared<Recorder>();
  auto other_frames = std::make_shared<Recorder>();
  manager_.find(held)->subscribe(held_frames);
  manager_.find(other)->subscribe(other_frames);
  manager_.control(held, api::Command::kStart, api::Rate{10});
  manager_.control(other, api::Command::kStart, api::Rate{10});
  ASSERT_TRUE(eventually([&] { return manager_.get(held, false).step >= 5; }));

  auto holder = std::make_shared<LockHolder>();
  std::thread holding([&] { manager_.find(held)->subscribe(holder); });
  holder->wait_until_holding();
  const auto frame_count = [](Recorder& recorder) {
    const auto messages = recorder.messages();
    return std::count_if(messages.begin(), messages.end(),
                         [](const json& m) { return m["type"] == "frame"; });
  };
  const auto before = frame_count(*other_frames);
  // 20 more frames of the other session: 20 of the held session's periods, each due with
  // its lock held.
  const bool others_stepped = eventually([&] { return frame_count(*other_frames) >= before + 20; });
  holder->release();
  holding.join();
  EXPECT_TRUE(others_stepped);

  // The held session goes on where it stopped: every step once, in order.
  const long resumed = manager_.get(held, false).step;
  ASSERT_TRUE(eventually([&] { return manager_.get(held, false).step >= resumed + 5; }));
  manager_.control(held, api::Command::kPause, {});
  long expected = 0;
  for (const json& message : held_frames->messages()) {
    if (message["type"] == "frame") {
      EXPECT_EQ(message["frame"]["step"], expected++);
    }
  }
  EXPECT_EQ(expected, manager_.get(held, false).step);
}

TEST_F(Registry, PatchWhilePausedKeepsTheHistory) {
  RunConfig config;
  config.duration = 60.0;
  config.dt = 0.01;
  const std::string id = manager_.create(config).id;
  manager_.control(id, api::Command::kStart, api::Rate{10});
  ASSERT_TRUE(eventually([&] { return manager_.get(id, false).step >= 10; }));
  manager_.control(id, api::Command::kPause, {});
  const long step = manager_.get(id, false).step;
  const auto patched = manager_.patch(id, json::parse(R"({"lqr": {"q": [5, 5, 1]}})"));
  EXPECT_EQ(patched.step, step);
  EXPECT_EQ(patched.state, api::SessionState::kPaused);
  EXPECT_THROW(manager_.patch(id, json::parse(R"({"dt": 0.02})")), api::ApiError);
  manager_.control(id, api::Command::kStart, api::Rate{0});
  ASSERT_TRUE(
      eventually([&] { return manager_.get(id, false).state == api::SessionState::kFinished; }));
  const auto frames = manager_.frames(id, 0, 100000);
  ASSERT_EQ(frames.size(), 6000U);
  for (std::size_t i = 0; i < frames.size(); ++i) ASSERT_EQ(frames[i].step, static_cast<long>(i));
}

TEST_F(Registry, EstopStopsAndLatches) {
  const std::string id = manager_.create(RunConfig{}).id;
  manager_.control(id, api::Command::kStart, api::Rate{1});
  EXPECT_EQ(manager_.set_estop(true), 1);
  EXPECT_EQ(manager_.get(id, false).state, api::SessionState::kStopped);
  manager_.control(id, api::Command::kReset, {});
  EXPECT_THROW(manager_.control(id, api::Command::kStart, api::Rate{1}), api::ApiError);
  manager_.set_estop(false);
  EXPECT_NO_THROW(manager_.control(id, api::Command::kStart, api::Rate{1}));
}

TEST_F(Registry, DeleteClosesStreams) {
  const std::string id = manager_.create(RunConfig{}).id;
  auto recorder = std::make_shared<Recorder>();
  manager_.find(id)->subscribe(recorder);
  manager_.remove(id);
  EXPECT_EQ(recorder->closed(), 1000);
  EXPECT_EQ(recorder->messages().back()["type"], "deleted");
  EXPECT_THROW(manager_.get(id, false), api::ApiError);
}

TEST_F(Registry, BindingNeedsAFactory) {
  const std::string id = manager_.create(RunConfig{}).id;
  EXPECT_THROW(manager_.bind(id, std::string("r1")), api::ApiError);
  manager_.set_plant_factory(
      [](std::string_view robot, const RunConfig& config) -> std::unique_ptr<Plant> {
        if (robot != "r1") return nullptr;
        return std::make_unique<ModelPlant>(config);
      });
  EXPECT_NO_THROW(manager_.bind(id, std::string("r1")));
  EXPECT_THROW(manager_.bind(id, std::string("r2")), api::ApiError);
}

// The simulated plant until `healthy_steps` commands have been applied; then it reports
// `reason` as its fault, or (with no reason) measures a non-finite pose, which the controller
// itself faults on.
class FailingPlant final : public Plant {
 public:
  FailingPlant(const RunConfig& config, long healthy_steps, std::optional<std::string> reason)
      : inner_(config), healthy_steps_(healthy_steps), reason_(std::move(reason)) {}

  std::string_view kind() const override { return inner_.kind(); }
  void reset(const RunConfig& config) override {
    inner_.reset(config);
    applied_ = 0;
  }
  Pose pose() const override {
    if (!reason_ && applied_ >= healthy_steps_) return Pose{std::nan(""), 0.0, 0.0};
    return inner_.pose();
  }
  WheelSpeeds wheel_speeds() const override { return inner_.wheel_speeds(); }
  void apply(const Frame& frame, const RunConfig& config) override {
    inner_.apply(frame, config);
    ++applied_;
  }
  std::optional<std::string> fault() const override {
    if (reason_ && applied_ >= healthy_steps_) return reason_;
    return std::nullopt;
  }

 private:
  ModelPlant inner_;
  const long healthy_steps_;
  const std::optional<std::string> reason_;
  long applied_ = 0;
};

// Binds a new session to a FailingPlant, runs it at "max" until it faults; the session's id.
std::string run_until_fault(SessionManager& manager, std::optional<std::string> reason,
                            const std::shared_ptr<Recorder>& recorder) {
  manager.set_plant_factory([reason](std::string_view, const RunConfig& config) {
    return std::make_unique<FailingPlant>(config, 7, reason);
  });
  const std::string id = manager.create(RunConfig{}).id;
  manager.bind(id, std::string("failing"));
  manager.find(id)->subscribe(recorder);
  manager.control(id, api::Command::kStart, api::Rate{0});
  return id;
}

TEST_F(Registry, APlantFaultEndsTheRunWithItsReasonEverywhere) {
  auto recorder = std::make_shared<Recorder>();
  const std::string id = run_until_fault(manager_, "the robot link dropped", recorder);
  ASSERT_TRUE(
      eventually([&] { return manager_.get(id, false).state == api::SessionState::kFaulted; }));
  const api::SessionSnapshot session = manager_.get(id, true);
  // Seven healthy steps were recorded; the eighth found the fault before it ran.
  EXPECT_EQ(session.step, 7);
  EXPECT_EQ(session.stop_reason, StopReason::kFault);
  EXPECT_EQ(session.fault, "the robot link dropped");
  const json metrics = json::parse(*session.metrics_json);
  EXPECT_EQ(metrics["stop_reason"], "fault");
  EXPECT_EQ(metrics["fault"], "the robot link dropped");
  EXPECT_EQ(metrics["steps"], 7);
  std::string body;
  api::append_session_json(body, session);
  const json rest = json::parse(body);
  EXPECT_EQ(rest["stop_reason"], "fault");
  EXPECT_EQ(rest["fault"], "the robot link dropped");
  const json state = recorder->messages().back();
  EXPECT_EQ(state["type"], "state");
  EXPECT_EQ(state["state"], "faulted");
  EXPECT_EQ(state["stop_reason"], "fault");
  EXPECT_EQ(state["fault"], "the robot link dropped");
  EXPECT_EQ(state["metrics"]["fault"], "the robot link dropped");
  // A reset forgets the fault with the run.
  const api::SessionSnapshot reset = manager_.control(id, api::Command::kReset, {});
  EXPECT_EQ(reset.stop_reason, StopReason::kNone);
  EXPECT_FALSE(reset.fault.has_value());
  EXPECT_FALSE(json::parse(*manager_.get(id, true).metrics_json).contains("fault"));
}

TEST_F(Registry, AControllerFaultIsReportedAsOne) {
  auto recorder = std::make_shared<Recorder>();
  const std::string id = run_until_fault(manager_, std::nullopt, recorder);
  ASSERT_TRUE(
      eventually([&] { return manager_.get(id, false).state == api::SessionState::kFaulted; }));
  const api::SessionSnapshot session = manager_.get(id, true);
  EXPECT_EQ(session.step, 7);  // the step that met the non-finite pose records no frame
  EXPECT_EQ(session.stop_reason, StopReason::kFault);
  EXPECT_EQ(session.fault, "the controller met a non-finite pose or command");
  EXPECT_EQ(json::parse(*session.metrics_json)["stop_reason"], "fault");
  EXPECT_EQ(recorder->messages().back()["fault"], session.fault.value());
}

TEST_F(Registry, ARunThatEndsByItselfHasNoFault) {
  RunConfig config;
  config.duration = 1.0;
  const std::string id = manager_.create(config).id;
  manager_.control(id, api::Command::kStart, api::Rate{0});
  ASSERT_TRUE(
      eventually([&] { return manager_.get(id, false).state == api::SessionState::kFinished; }));
  const api::SessionSnapshot session = manager_.get(id, true);
  EXPECT_EQ(session.stop_reason, StopReason::kDuration);
  EXPECT_FALSE(session.fault.has_value());
  std::string body;
  api::append_summary_json(body, session);
  EXPECT_TRUE(json::parse(body)["fault"].is_null());
}

// IoPool runs no context on the thread that calls run(): that thread, the process's first,
// allocated before the allocator's setup, and the histories of the sessions it stepped lived in
// memory that mimalloc gives back to the system 25 ms after a free (a software stop that ended
// every run dropped the soak's RSS by a third, to fault it in again over the next lap).
TEST(IoPool, RunsEveryContextOnAThreadOfItsOwn) {
  IoPool pool(2);
  std::mutex mutex;
  std::vector<std::thread::id> ran_on;
  for (std::size_t i = 0; i < pool.size(); ++i) {
    boost::asio::post(pool.next(), [&] {
      std::lock_guard lock(mutex);
      ran_on.push_back(std::this_thread::get_id());
      if (ran_on.size() == pool.size()) pool.stop();
    });
  }
  pool.run();
  pool.drain();
  ASSERT_EQ(ran_on.size(), 2U);
  EXPECT_NE(ran_on[0], ran_on[1]) << "one thread per context";
  for (const std::thread::id id : ran_on) EXPECT_NE(id, std::this_thread::get_id());
}

}  // namespace
}  // namespace ddrive::server
