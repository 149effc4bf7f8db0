// Everything the server can be told at start, with the defaults of the README's run command.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace ddrive::server {

struct Limits {
  std::size_t header_bytes = 8 * 1024;            // request line + headers -> 431 beyond
  std::size_t body_bytes = 1024 * 1024;           // -> 413 without reading the body
  std::chrono::milliseconds read_timeout{10000};  // headers and body of one request (slowloris)
  std::chrono::milliseconds idle_timeout{60000};  // keep-alive wait for the next request
  std::size_t max_connections = 1024;             // -> 503 beyond
  std::size_t ws_message_bytes = 64 * 1024;       // client message -> close 1009 beyond
  std::size_t ws_queue_messages = 64;             // per stream client; the oldest frames drop first
  std::chrono::milliseconds ws_stuck_timeout{5000};  // at the cap this long -> disconnected
  std::chrono::milliseconds ws_idle_timeout{30000};  // ping after this, close if no pong
  std::size_t max_sessions = 1000;                   // -> 429 beyond
  long max_session_steps = 1728000;  // duration / dt of one session (24 h at Ts) -> 422 beyond
  long max_batch_steps = 200000;     // POST /simulate -> 422 beyond
  double history_window = 600.0;     // [s] of run time a session keeps in memory; older: the record
  double rate_limit = 500.0;         // [requests/s] per client address, 0 = off
  double rate_burst = 1000.0;        // [requests] bucket size
};

struct ServerConfig {
  std::string bind = "127.0.0.1";
  std::uint16_t port = 8080;  // 0 picks a free port
  std::string token;          // empty: generated
  std::string web_dir;        // empty: found next to the executable or the sources
  std::string data_dir = "data";
  std::string tls_cert;  // PEM; TLS on when both are given
  std::string tls_key;
  std::vector<std::string> hosts;            // extra names the Host header may carry
  std::vector<std::string> allowed_origins;  // CORS and WebSocket origins beyond same-host
  unsigned threads = 0;                      // 0: one per core
  Limits limits;
  std::string log_level = "info";
};

}  // namespace ddrive::server
