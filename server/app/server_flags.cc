#include "server_flags.h"

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "ddrive/cli/flag_table.h"

namespace ddrive::app {

void ServerFlags::add_flags(CLI::App& app) {
  using cli::kNoDefault;
  using Flag = cli::Flag<std::string, std::vector<std::string>, std::uint16_t, unsigned,
                         std::size_t, long, double>;
  server::Limits& limits = config.limits;
  const Flag flags[] = {
      {"--bind", &config.bind, "Address to listen on"},
      {"--port", &config.port, "Port (0 picks a free one)"},
      {"--token", &config.token, "Bearer token (else $DDRIVE_TOKEN, --token-file, or generated)",
       kNoDefault},
      {"--token-file", &token_file, "File whose first line is the token", kNoDefault},
      {"--web", &config.web_dir, "Directory of the dashboard's static files", kNoDefault},
      {"--data-dir", &config.data_dir, "Directory for persistent data"},
      {"--tls-cert", &config.tls_cert, "PEM certificate chain: serve HTTPS/WSS", kNoDefault},
      {"--tls-key", &config.tls_key, "PEM private key", kNoDefault},
      {"--host", &config.hosts, "Extra host name the Host header may carry (repeatable)",
       kNoDefault},
      {"--allow-origin", &config.allowed_origins,
       "Origin allowed for CORS and WebSocket (repeatable)", kNoDefault},
      {"--threads", &config.threads, "I/O threads (0: one per core)"},
      {"--log-level", &config.log_level, "trace, debug, info, warn, error"},
      {"--header-limit", &limits.header_bytes, "Max request header bytes (431)"},
      {"--body-limit", &limits.body_bytes, "Max request body bytes (413)"},
      {"--read-timeout", &read_timeout, "Seconds to read one request"},
      {"--idle-timeout", &idle_timeout, "Keep-alive idle seconds"},
      {"--max-connections", &limits.max_connections, "Connection cap (503)"},
      {"--ws-message-limit", &limits.ws_message_bytes, "Max WebSocket client message (1009)"},
      {"--ws-queue", &limits.ws_queue_messages, "Messages queued per stream client"},
      {"--ws-stuck-timeout", &ws_stuck_timeout, "Seconds at the queue cap before a disconnect"},
      {"--ws-idle-timeout", &ws_idle_timeout, "Seconds before an idle stream is pinged"},
      {"--max-sessions", &limits.max_sessions, "Session cap (429)"},
      {"--max-session-steps", &limits.max_session_steps, "duration/dt cap per session"},
      {"--max-batch-steps", &limits.max_batch_steps, "duration/dt cap of /simulate"},
      {"--rate-limit", &limits.rate_limit, "Requests/s per client (0: off)"},
      {"--rate-burst", &limits.rate_burst, "Burst size of the rate limit"},
      {"--history-window", &limits.history_window,
       "Seconds of run time a session keeps in memory; older frames are read back from the "
       "run's record",
       cli::kDefault, CLI::PositiveNumber},
  };
  app.set_config("--config", "", "Read flags from a TOML/INI file");
  cli::add_flags(app, flags);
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
