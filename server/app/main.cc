// ddrive-server: the dashboard, the REST API and the WebSocket streams on one port.
#include <spdlog/spdlog.h>
#include <sys/resource.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/ssl/context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <thread>

#include "allocator.h"
#include "ddrive/persistence/store.h"
#include "ddrive/recording/run_recorder.h"
#include "ddrive/robot/robot_service.h"
#include "io_pool.h"
#include "listener.h"
#include "security.h"
#include "session_hooks.h"
#include "shared_state.h"

namespace {

namespace asio = boost::asio;
namespace fs = std::filesystem;
using ddrive::server::ServerConfig;

// The dashboard next to the executable (an install or a build tree), else in the sources.
std::string find_web_dir() {
  std::vector<fs::path> candidates;
  std::error_code error;
  const fs::path exe = fs::read_symlink("/proc/self/exe", error);
  if (!error) {
    fs::path dir = exe.parent_path();
    for (int up = 0; up < 4 && !dir.empty(); ++up, dir = dir.parent_path()) {
      candidates.push_back(dir / "web");
      candidates.push_back(dir / "share" / "ddrive" / "web");
    }
  }
#ifdef DDRIVE_SOURCE_DIR
  candidates.push_back(fs::path(DDRIVE_SOURCE_DIR) / "web");
#endif
  candidates.push_back(fs::current_path(error) / "web");
  for (const fs::path& candidate : candidates) {
    if (fs::is_regular_file(candidate / "index.html", error)) return candidate.string();
  }
  for (const fs::path& candidate : candidates) {
    if (fs::is_directory(candidate, error)) return candidate.string();
  }
  return {};
}

void raise_file_limit() {
  rlimit limit{};
  if (getrlimit(RLIMIT_NOFILE, &limit) == 0 && limit.rlim_cur < limit.rlim_max) {
    limit.rlim_cur = limit.rlim_max;
    setrlimit(RLIMIT_NOFILE, &limit);
  }
}

std::string read_token_file(const std::string& path) {
  std::ifstream in(path);
  std::string token;
  if (!in || !std::getline(in, token))
    throw std::runtime_error("cannot read the token file " + path);
  while (!token.empty() && (token.back() == '\r' || token.back() == ' ')) token.pop_back();
  return token;
}

}  // namespace

int main(int argc, char** argv) {
  ddrive::server::configure_allocator();
  ServerConfig config;
  std::string token_file;
  double read_timeout = 10.0;
  double idle_timeout = 60.0;
  double ws_stuck_timeout = 5.0;
  double ws_idle_timeout = 30.0;

  CLI::App app{
      "ddrive-server: LQR tracking sessions for differential-drive robots, served as a "
      "web dashboard with a REST and WebSocket API."};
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
  auto& limits = config.limits;
  app.add_option("--header-limit", limits.header_bytes, "Max request header bytes (431)")
      ->capture_default_str();
  app.add_option("--body-limit", limits.body_bytes, "Max request body bytes (413)")
      ->capture_default_str();
  app.add_option("--read-timeout", read_timeout, "Seconds to read one request")
      ->capture_default_str();
  app.add_option("--idle-timeout", idle_timeout, "Keep-alive idle seconds")->capture_default_str();
  app.add_option("--max-connections", limits.max_connections, "Connection cap (503)")
      ->capture_default_str();
  app.add_option("--ws-message-limit", limits.ws_message_bytes,
                 "Max WebSocket client message (1009)")
      ->capture_default_str();
  app.add_option("--ws-queue", limits.ws_queue_messages, "Messages queued per stream client")
      ->capture_default_str();
  app.add_option("--ws-stuck-timeout", ws_stuck_timeout,
                 "Seconds at the queue cap before a disconnect")
      ->capture_default_str();
  app.add_option("--ws-idle-timeout", ws_idle_timeout, "Seconds before an idle stream is pinged")
      ->capture_default_str();
  app.add_option("--max-sessions", limits.max_sessions, "Session cap (429)")->capture_default_str();
  app.add_option("--max-session-steps", limits.max_session_steps, "duration/dt cap per session")
      ->capture_default_str();
  app.add_option("--max-batch-steps", limits.max_batch_steps, "duration/dt cap of /simulate")
      ->capture_default_str();
  app.add_option("--rate-limit", limits.rate_limit, "Requests/s per client (0: off)")
      ->capture_default_str();
  app.add_option("--rate-burst", limits.rate_burst, "Burst size of the rate limit")
      ->capture_default_str();
  app.add_option("--history-window", limits.history_window,
                 "Seconds of run time a session keeps in memory; older frames are read back "
                 "from the run's record")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  ddrive::robot::RobotServiceOptions robot_options;
  robot_options.add_flags(app);
  ddrive::recording::RunRecorderOptions record_options;
  record_options.add_flags(app);
  CLI11_PARSE(app, argc, argv);

  const auto seconds = [](double s) {
    return std::chrono::milliseconds(static_cast<long>(s * 1000.0));
  };
  limits.read_timeout = seconds(read_timeout);
  limits.idle_timeout = seconds(idle_timeout);
  limits.ws_stuck_timeout = seconds(ws_stuck_timeout);
  limits.ws_idle_timeout = seconds(ws_idle_timeout);

  spdlog::set_level(spdlog::level::from_str(config.log_level));
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e %^%l%$ %v");

  try {
    if (config.token.empty()) {
      if (const char* env = std::getenv("DDRIVE_TOKEN"); env && *env) config.token = env;
    }
    if (config.token.empty() && !token_file.empty()) config.token = read_token_file(token_file);
    if (config.token.empty()) config.token = ddrive::server::generate_token();
    if (config.token.size() < 16) spdlog::warn("the token is short: use at least 16 characters");
    if (config.web_dir.empty()) config.web_dir = find_web_dir();
    if (config.web_dir.empty()) spdlog::warn("no web directory found: the dashboard is not served");
    std::error_code error;
    fs::create_directories(config.data_dir, error);
    if (error)
      spdlog::warn("cannot create the data directory {}: {}", config.data_dir, error.message());
    raise_file_limit();

    const unsigned threads =
        config.threads > 0 ? config.threads : std::max(1U, std::thread::hardware_concurrency());
    ddrive::server::IoPool pool(threads);
    asio::io_context& io = pool.main();
    const auto next_context = [&pool]() -> asio::io_context& { return pool.next(); };

    std::unique_ptr<asio::ssl::context> tls;
    if (!config.tls_cert.empty() || !config.tls_key.empty()) {
      if (config.tls_cert.empty() || config.tls_key.empty()) {
        throw std::runtime_error("--tls-cert and --tls-key go together");
      }
      tls = std::make_unique<asio::ssl::context>(asio::ssl::context::tls_server);
      tls->set_options(asio::ssl::context::default_workarounds | asio::ssl::context::no_sslv2 |
                       asio::ssl::context::no_sslv3 | asio::ssl::context::no_tlsv1 |
                       asio::ssl::context::no_tlsv1_1);
      tls->use_certificate_chain_file(config.tls_cert);
      tls->use_private_key_file(config.tls_key, asio::ssl::context::pem);
    }

    // The store, then the recorder that writes every run into it as it goes: both outlive the
    // sessions (declared first, destroyed last).
    ddrive::persistence::Store store{fs::path(config.data_dir)};
    ddrive::recording::RunRecorder recorder(store, record_options);
    const int interrupted = recorder.start();
    auto state = std::make_shared<ddrive::server::SharedState>(io, config);
    state->sessions().set_run_sink(&recorder);
    auto& context = state->context();
    context.metrics_text = [base = context.metrics_text, &recorder] {
      return (base ? base() : std::string()) + recorder.metrics_text();
    };
    // Robots: the bridge and their routes (before the route table freezes).
    ddrive::app::SessionManagerHooks session_hooks(state->sessions());
    ddrive::robot::RobotService robots(io, session_hooks, state->routes(), state->context(),
                                       robot_options);
    robots.start(store);
    const asio::ip::tcp::endpoint endpoint(asio::ip::make_address(config.bind), config.port);
    state->sessions().set_context_source(
        [&pool]() -> asio::io_context& { return pool.next_session(); });
    auto listener =
        std::make_shared<ddrive::server::Listener>(io, endpoint, state, tls.get(), next_context);
    const std::uint16_t port = listener->port();
    state->set_port(port);
    state->sessions().start();
    listener->run();

    const std::string scheme = tls ? "https" : "http";
    const bool v6 = endpoint.address().is_v6();
    const std::string host = endpoint.address().is_unspecified()
                                 ? "127.0.0.1"
                                 : (v6 ? "[" + config.bind + "]" : config.bind);
    const std::string base = scheme + "://" + host + ":" + std::to_string(port);
    // The one place the token is ever written.
    std::cout << "ddrive-server listening on " << base << " - dashboard: " << base
              << "/?token=" << config.token << std::endl;
    robots.announce();
    if (interrupted > 0) {
      spdlog::warn("{} runs were cut short by the last stop: closed as server_stopped",
                   interrupted);
    }
    if (const auto* files = state->static_files()) {
      if (const auto missing = files->missing_packages(); !missing.empty()) {
        spdlog::warn(
            "the dashboard's npm packages are missing ({} in {}): the page shows no plots until "
            "`npm ci` runs in that directory (or `bash .ci/install-deps`)",
            missing.front(), files->root().string());
      }
    }
    spdlog::info("serving {} on port {} ({} threads), web {}, data {}", scheme, port, threads,
                 config.web_dir.empty() ? "(none)" : config.web_dir, config.data_dir);

    asio::signal_set signals(io, SIGINT, SIGTERM);
    asio::steady_timer drain_timer(io);
    int drain_polls = 0;
    std::function<void()> poll_drained = [&] {
      drain_timer.expires_after(std::chrono::milliseconds(50));
      drain_timer.async_wait([&](const boost::system::error_code&) {
        if (state->connection_count() == 0 || ++drain_polls > 60) {
          pool.stop();
        } else {
          poll_drained();
        }
      });
    };
    signals.async_wait([&](const boost::system::error_code& ec, int signal) {
      if (ec) return;
      spdlog::info("signal {}: stopping sessions and closing connections", signal);
      listener->stop();
      state->shutdown();
      robots.shutdown();  // every robot gets 0 0 before the exit
      poll_drained();
    });

    pool.run();
    state->join_workers();
    pool.drain();
    recorder.stop();  // the runs the shutdown ended, written
    spdlog::info("stopped");
    return 0;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
