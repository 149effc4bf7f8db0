// Request counters and latency histograms by route, for GET /metrics. Lock-free: one set of
// atomics per route, sized when the route table is known.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <memory>
#include <string>
#include <vector>

namespace ddrive::server {

class ServerMetrics {
 public:
  // Route names in route-table order; one more slot counts static files and unmatched paths.
  explicit ServerMetrics(std::vector<std::string> route_names);

  void record(int route, int status, std::chrono::nanoseconds latency) noexcept;

  std::atomic<long> frames_dropped{0};
  std::atomic<long> websocket_clients{0};
  std::atomic<long> connections{0};
  std::atomic<long> connections_refused{0};

  // The HTTP part of the Prometheus text.
  void append_prometheus(std::string& out) const;

 private:
  static constexpr std::array<double, 10> kBuckets = {0.0001, 0.00025, 0.0005, 0.001, 0.0025,
                                                      0.005,  0.01,    0.05,   0.25,  1.0};
  struct RouteStats {
    std::array<std::atomic<long>, 5> by_class{};  // 1xx..5xx
    std::array<std::atomic<long>, kBuckets.size() + 1> buckets{};
    std::atomic<long> count{0};
    std::atomic<long> sum_ns{0};
  };
  std::vector<std::string> names_;
  std::unique_ptr<RouteStats[]> stats_;
};

}  // namespace ddrive::server
