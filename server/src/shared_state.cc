#include "shared_state.h"

#include <boost/asio/post.hpp>
#include <boost/beast/websocket/rfc6455.hpp>
#include <cstdio>

#include "ddrive/threads/priority.h"

namespace ddrive::server {
namespace {

// A niced worker yields the cores to the control steps and the streams instead of delaying
// them.
void lower_this_threads_priority() { static_cast<void>(threads::lower_this_threads_priority()); }

}  // namespace

SharedState::SharedState(boost::asio::io_context& io, ServerConfig config)
    : config_(std::move(config)),
      sessions_(io, config_.limits),
      foxglove_(std::make_shared<FoxgloveHub>(sessions_)),
      routes_(api::RouteTable::standard()),
      context_{sessions_, config_.token, api::ApiLimits{config_.limits.max_batch_steps, {}}, {}},
      rate_limiter_(config_.limits.rate_limit, config_.limits.rate_burst),
      compare_jobs_(2, 16, lower_this_threads_priority),
      tune_jobs_(1, 8, lower_this_threads_priority),
      workers_(1) {
  context_.metrics_text = [this] { return metrics_text(); };
  foxglove_->start();
  context_.compare_jobs = &compare_jobs_;
  context_.tune_jobs = &tune_jobs_;
  boost::asio::post(workers_, lower_this_threads_priority);  // its one thread
  if (!config_.web_dir.empty()) static_files_.emplace(config_.web_dir);
  set_port(config_.port);
}

void SharedState::set_port(std::uint16_t port) {
  host_policy_ =
      std::make_unique<HostPolicy>(config_.bind, port, config_.hosts, config_.allowed_origins);
  std::vector<std::string> names;
  for (const api::Route& route : routes_.routes()) names.push_back(route.name);
  metrics_ = std::make_unique<ServerMetrics>(std::move(names));
}

std::string SharedState::metrics_text() {
  std::string out;
  out.reserve(8192);
  const std::vector<api::SessionSnapshot> sessions = sessions_.list();
  long by_state[6] = {};
  for (const auto& session : sessions) ++by_state[static_cast<int>(session.state)];
  out += "# HELP ddrive_sessions Sessions by state.\n# TYPE ddrive_sessions gauge\n";
  for (int i = 0; i < 6; ++i) {
    out += "ddrive_sessions{state=\"";
    out += api::state_name(static_cast<api::SessionState>(i));
    out += "\"} ";
    out += std::to_string(by_state[i]);
    out += '\n';
  }
  char line[256];
  std::snprintf(line, sizeof line,
                "# TYPE ddrive_steps_total counter\nddrive_steps_total %ld\n"
                "# TYPE ddrive_steps_per_second gauge\nddrive_steps_per_second %.1f\n"
                "# TYPE ddrive_fleet_clients gauge\nddrive_fleet_clients %zu\n"
                "# TYPE ddrive_estop_engaged gauge\nddrive_estop_engaged %d\n",
                sessions_.steps_total(), sessions_.steps_per_second(), sessions_.fleet().size(),
                sessions_.estop_engaged() ? 1 : 0);
  out += line;
  // The route table itself, one series per route: what a client (or the API's contract test)
  // can hold against api/openapi.yaml, whose operationIds are these route names.
  out +=
      "# HELP ddrive_http_route_info The server's routes.\n# TYPE ddrive_http_route_info gauge\n";
  for (const api::Route& route : routes_.routes()) {
    out += "ddrive_http_route_info{route=\"";
    out += route.name;
    out += "\",method=\"";
    out += api::method_name(route.method);
    out += "\",path=\"";
    out += route.pattern;
    out += "\"} 1\n";
  }
  metrics_->append_prometheus(out);
  return out;
}

bool SharedState::add_connection(Connection* connection, std::weak_ptr<Connection> handle) {
  std::lock_guard lock(mutex_);
  if (stopping_.load()) return false;
  connections_.emplace(connection, std::move(handle));
  metrics_->connections.store(static_cast<long>(connections_.size()));
  return true;
}

void SharedState::remove_connection(Connection* connection) {
  std::lock_guard lock(mutex_);
  connections_.erase(connection);
  metrics_->connections.store(static_cast<long>(connections_.size()));
}

std::size_t SharedState::connection_count() {
  std::lock_guard lock(mutex_);
  return connections_.size();
}

void SharedState::join_workers() {
  workers_.stop();
  workers_.join();
}

void SharedState::shutdown() {
  if (stopping_.exchange(true)) return;
  const auto going_away =
      static_cast<std::uint16_t>(boost::beast::websocket::close_code::going_away);
  sessions_.shutdown(going_away);
  std::vector<std::shared_ptr<Connection>> live;
  {
    std::lock_guard lock(mutex_);
    for (auto& [pointer, handle] : connections_) {
      if (auto connection = handle.lock()) live.push_back(std::move(connection));
    }
  }
  for (const auto& connection : live) connection->shutdown();
}

}  // namespace ddrive::server
