// What every connection shares: the config, the session registry, the route table and the
// API context, metrics, the rate limiter, the Host/Origin policy, static files, and the list
// of live connections for shutdown.
#pragma once

#include <atomic>
#include <boost/asio/io_context.hpp>
#include <boost/asio/thread_pool.hpp>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <unordered_map>

#include "connection.h"
#include "ddrive/api/compare_jobs.h"
#include "ddrive/api/router.h"
#include "ddrive/api/tune_jobs.h"
#include "foxglove_hub.h"
#include "rate_limiter.h"
#include "security.h"
#include "server_config.h"
#include "server_metrics.h"
#include "session_manager.h"
#include "static_files.h"

namespace ddrive::server {

class SharedState {
 public:
  SharedState(boost::asio::io_context& io, ServerConfig config);

  const ServerConfig& config() const { return config_; }
  const Limits& limits() const { return config_.limits; }
  SessionManager& sessions() { return sessions_; }
  // The Foxglove WebSocket's channels and clients (GET /foxglove).
  FoxgloveHub& foxglove() { return *foxglove_; }
  api::RouteTable& routes() { return routes_; }
  api::Context& context() { return context_; }
  ServerMetrics& metrics() { return *metrics_; }
  RateLimiter& rate_limiter() { return rate_limiter_; }
  const HostPolicy& host_policy() const { return *host_policy_; }
  const StaticFiles* static_files() const { return static_files_ ? &*static_files_ : nullptr; }
  // Where CPU-bound handlers run (Route::blocking), off the I/O threads and at a lower
  // priority than the control steps and the streams.
  boost::asio::thread_pool& workers() { return workers_; }
  // Waits for the handler a worker runs and drops what is queued. Call it from the main
  // thread once the I/O threads have stopped, before the last reference to this goes.
  void join_workers();

  // Once the port is known (it may have been 0): the Host policy needs it. Also freezes the
  // route table for metrics; routes added later count as "static".
  void set_port(std::uint16_t port);

  // The whole Prometheus text.
  std::string metrics_text();

  // Live connections (the listener checks the cap); false once the server is stopping.
  bool add_connection(Connection* connection, std::weak_ptr<Connection> handle);
  void remove_connection(Connection* connection);
  std::size_t connection_count();

  // Stops every session, closes every stream and connection. Idempotent.
  void shutdown();
  bool stopping() const { return stopping_.load(); }

 private:
  ServerConfig config_;
  SessionManager sessions_;
  std::shared_ptr<FoxgloveHub> foxglove_;
  api::RouteTable routes_;
  api::Context context_;
  std::unique_ptr<ServerMetrics> metrics_;
  RateLimiter rate_limiter_;
  std::unique_ptr<HostPolicy> host_policy_;
  std::optional<StaticFiles> static_files_;
  std::mutex mutex_;
  std::unordered_map<Connection*, std::weak_ptr<Connection>> connections_;
  std::atomic<bool> stopping_{false};
  // Last, so that they are stopped and joined first: their work uses everything above.
  api::CompareJobs compare_jobs_;
  api::TuneJobs tune_jobs_;
  boost::asio::thread_pool workers_;
};

}  // namespace ddrive::server
