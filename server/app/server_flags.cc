#include "server_flags.h"

#include <chrono>

namespace ddrive::app {

void ServerFlags::add_flags(CLI::App& app) {
  app.set_config("--config", "", "Read flags from a TOML/INI file");
  app.add_option("--bind", config.bind, "Address to listen on")->capture_default_str();
  app.add_option("--port", config.port, "Port (0 picks a free one)")->capture_default_str();
  app.add_option("--token", config.token,
                 "Bearer token (else $DDRIVE_TOKEN, --token-file, or generated)");
  app.add_option("--token-file", token_file, "File whose first line is the token");
  app.add_option("--web", config.web_dir, "Directory of the dashboard's static files");
  app.add_option("--data-dir", config.data_dir, "Directory for persistent data")
      ->capture_default_str();
  app.add_option("--tls-cert", config.tls_cert, "PEM certificate chain: serve HTTPS/WSS");
  app.add_option("--tls-key", config.tls_key, "PEM private key");
  app.add_option("--host", config.hosts, "Extra host name the Host header may carry (repeatable)");
  app.add_option("--allow-origin", config.allowed_origins,
                 "Origin allowed for CORS and WebSocket (repeatable)");
  app.add_option("--threads", config.threads, "I/O threads (0: one per core)")
      ->capture_default_str();
  app.add_option("--log-level", config.log_level, "trace, debug, info, warn, error")
      ->capture_default_str();
  app.add_option("--header-limit", config.limits.header_bytes, "Max request header bytes (431)")
      ->capture_default_str();
  app.add_option("--body-limit", config.limits.body_bytes, "Max request body bytes (413)")
      ->capture_default_str();
  app.add_option("--read-timeout", read_timeout, "Seconds to read one request")
      ->capture_default_str();
  app.add_option("--idle-timeout", idle_timeout, "Keep-alive idle seconds")->capture_default_str();
  app.add_option("--max-connections", config.limits.max_connections, "Connection cap (503)")
      ->capture_default_str();
  app.add_option("--ws-message-limit", config.limits.ws_message_bytes,
                 "Max WebSocket client message (1009)")
      ->capture_default_str();
  app.add_option("--ws-queue", config.limits.ws_queue_messages, "Messages queued per stream client")
      ->capture_default_str();
  app.add_option("--ws-stuck-timeout", ws_stuck_timeout,
                 "Seconds at the queue cap before a disconnect")
      ->capture_default_str();
  app.add_option("--ws-idle-timeout", ws_idle_timeout, "Seconds before an idle stream is pinged")
      ->capture_default_str();
  app.add_option("--max-sessions", config.limits.max_sessions, "Session cap (429)")
      ->capture_default_str();
  app.add_option("--max-session-steps", config.limits.max_session_steps,
                 "duration/dt cap per session")
      ->capture_default_str();
  app.add_option("--max-batch-steps", config.limits.max_batch_steps, "duration/dt cap of /simulate")
      ->capture_default_str();
  app.add_option("--rate-limit", config.limits.rate_limit, "Requests/s per client (0: off)")
      ->capture_default_str();
  app.add_option("--rate-burst", config.limits.rate_burst, "Burst size of the rate limit")
      ->capture_default_str();
  app.add_option("--history-window", config.limits.history_window,
                 "Seconds of run time a session keeps in memory; older frames are read back "
                 "from the run's record")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
}

void ServerFlags::apply() {
  const auto seconds = [](double s) {
    return std::chrono::milliseconds(static_cast<long>(s * 1000.0));
  };
  config.limits.read_timeout = seconds(read_timeout);
  config.limits.idle_timeout = seconds(idle_timeout);
  config.limits.ws_stuck_timeout = seconds(ws_stuck_timeout);
  config.limits.ws_idle_timeout = seconds(ws_idle_timeout);
}

}  // namespace ddrive::app
