#include "server_metrics.h"

#include <cstdio>

namespace ddrive::server {

ServerMetrics::ServerMetrics(std::vector<std::string> route_names)
    : names_(std::move(route_names)) {
  names_.emplace_back("static");
  stats_ = std::make_unique<RouteStats[]>(names_.size());
}

void ServerMetrics::record(int route, int status, std::chrono::nanoseconds latency) noexcept {
  const std::size_t index = route >= 0 && static_cast<std::size_t>(route) + 1 < names_.size()
                                ? static_cast<std::size_t>(route)
                                : names_.size() - 1;
  RouteStats& stats = stats_[index];
  const int status_class = status / 100 - 1;
  if (status_class >= 0 && status_class < 5) {
    stats.by_class[static_cast<std::size_t>(status_class)].fetch_add(1, std::memory_order_relaxed);
  }
  const double seconds = std::chrono::duration<double>(latency).count();
  std::size_t bucket = 0;
  while (bucket < kBuckets.size() && seconds > kBuckets[bucket]) ++bucket;
  stats.buckets[bucket].fetch_add(1, std::memory_order_relaxed);
  stats.count.fetch_add(1, std::memory_order_relaxed);
  stats.sum_ns.fetch_add(static_cast<long>(latency.count()), std::memory_order_relaxed);
}

void ServerMetrics::append_prometheus(std::string& out) const {
  char line[256];
  out += "# HELP ddrive_http_requests_total HTTP requests by route and status class.\n";
  out += "# TYPE ddrive_http_requests_total counter\n";
  for (std::size_t i = 0; i < names_.size(); ++i) {
    for (std::size_t c = 0; c < 5; ++c) {
      const long n = stats_[i].by_class[c].load(std::memory_order_relaxed);
      if (n == 0) continue;
      std::snprintf(line, sizeof line,
                    "ddrive_http_requests_total{route=\"%s\",code=\"%zuxx\"} %ld\n",
                    names_[i].c_str(), c + 1, n);
      out += line;
    }
  }
  out += "# HELP ddrive_http_request_duration_seconds Handling time by route.\n";
  out += "# TYPE ddrive_http_request_duration_seconds histogram\n";
  for (std::size_t i = 0; i < names_.size(); ++i) {
    const long count = stats_[i].count.load(std::memory_order_relaxed);
    if (count == 0) continue;
    long cumulative = 0;
    for (std::size_t b = 0; b <= kBuckets.size(); ++b) {
      cumulative += stats_[i].buckets[b].load(std::memory_order_relaxed);
      if (b < kBuckets.size()) {
        std::snprintf(line, sizeof line,
                      "ddrive_http_request_duration_seconds_bucket{route=\"%s\",le=\"%g\"} %ld\n",
                      names_[i].c_str(), kBuckets[b], cumulative);
      } else {
        std::snprintf(line, sizeof line,
                      "ddrive_http_request_duration_seconds_bucket{route=\"%s\",le=\"+Inf\"} %ld\n",
                      names_[i].c_str(), cumulative);
      }
      out += line;
    }
    std::snprintf(line, sizeof line,
                  "ddrive_http_request_duration_seconds_sum{route=\"%s\"} %.9f\n",
                  names_[i].c_str(),
                  static_cast<double>(stats_[i].sum_ns.load(std::memory_order_relaxed)) * 1e-9);
    out += line;
    std::snprintf(line, sizeof line,
                  "ddrive_http_request_duration_seconds_count{route=\"%s\"} %ld\n",
                  names_[i].c_str(), count);
    out += line;
  }
  char tail[1024];
  std::snprintf(tail, sizeof tail,
                "# TYPE ddrive_websocket_clients gauge\nddrive_websocket_clients %ld\n"
                "# TYPE ddrive_frames_dropped_total counter\nddrive_frames_dropped_total %ld\n"
                "# TYPE ddrive_http_connections gauge\nddrive_http_connections %ld\n"
                "# TYPE ddrive_http_connections_refused_total counter\n"
                "ddrive_http_connections_refused_total %ld\n",
                websocket_clients.load(), frames_dropped.load(), connections.load(),
                connections_refused.load());
  out += tail;
}

}  // namespace ddrive::server
