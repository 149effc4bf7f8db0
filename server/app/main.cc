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

#include "ddrive/allocator/allocator.h"
#include "ddrive/persistence/store.h"
#include "ddrive/recording/run_recorder.h"
#include "ddrive/robot/robot_service.h"
#include "io_pool.h"
#include "listener.h"
#include "security.h"
#include "server_flags.h"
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

// The token (--token, else $DDRIVE_TOKEN, else --token-file, else a new one), the dashboard
// and the data folder; what is missing is warned of.
void resolve(ServerConfig& config, const std::string& token_file) {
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
}

// HTTPS/WSS with --tls-cert and --tls-key, else null (plain HTTP).
// @throws std::runtime_error when only one of them is given; boost::system::system_error
// when they cannot be read.
std::unique_ptr<asio::ssl::context> make_tls(const ServerConfig& config) {
  if (config.tls_cert.empty() && config.tls_key.empty()) return nullptr;
  if (config.tls_cert.empty() || config.tls_key.empty()) {
    throw std::runtime_error("--tls-cert and --tls-key go together");
  }
  auto tls = std::make_unique<asio::ssl::context>(asio::ssl::context::tls_server);
  tls->set_options(asio::ssl::context::default_workarounds | asio::ssl::context::no_sslv2 |
                   asio::ssl::context::no_sslv3 | asio::ssl::context::no_tlsv1 |
                   asio::ssl::context::no_tlsv1_1);
  tls->use_certificate_chain_file(config.tls_cert);
  tls->use_private_key_file(config.tls_key, asio::ssl::context::pem);
  return tls;
}

// The startup line (the one place the token is ever written), then the robot bridge's and
// what else a first look needs.
void announce(const ServerConfig& config, const asio::ip::tcp::endpoint& endpoint,
              std::uint16_t port, bool tls, unsigned threads, int interrupted,
              ddrive::robot::RobotService& robots, ddrive::server::SharedState& state) {
  const std::string scheme = tls ? "https" : "http";
  const bool v6 = endpoint.address().is_v6();
  const std::string host = endpoint.address().is_unspecified()
                               ? "127.0.0.1"
                               : (v6 ? "[" + config.bind + "]" : config.bind);
  const std::string base = scheme + "://" + host + ":" + std::to_string(port);
  std::cout << "ddrive-server listening on " << base << " - dashboard: " << base
            << "/?token=" << config.token << std::endl;
  robots.announce();
  if (interrupted > 0) {
    spdlog::warn("{} runs were cut short by the last stop: closed as server_stopped", interrupted);
  }
  if (const auto* files = state.static_files()) {
    if (const auto missing = files->missing_packages(); !missing.empty()) {
      spdlog::warn(
          "the dashboard's npm packages are missing ({} in {}): the page shows no plots until "
          "`npm ci` runs in that directory (or `bash .ci/install-deps`)",
          missing.front(), files->root().string());
    }
  }
  spdlog::info("serving {} on port {} ({} threads), web {}, data {}", scheme, port, threads,
               config.web_dir.empty() ? "(none)" : config.web_dir, config.data_dir);
}

// Serves until SIGINT or SIGTERM, then stops the sessions, the robots and the connections
// (waiting up to 3 s for them to drain) and writes the runs that ended.
int serve(const ServerConfig& config, const ddrive::robot::RobotServiceOptions& robot_options,
          const ddrive::recording::RunRecorderOptions& record_options) {
  const unsigned threads =
      config.threads > 0 ? config.threads : std::max(1U, std::thread::hardware_concurrency());
  ddrive::server::IoPool pool(threads);
  asio::io_context& io = pool.main();
  const auto next_context = [&pool]() -> asio::io_context& { return pool.next(); };
  const std::unique_ptr<asio::ssl::context> tls = make_tls(config);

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
  announce(config, endpoint, port, tls != nullptr, threads, interrupted, robots, *state);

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
}

}  // namespace

int main(int argc, char** argv) {
  ddrive::server::configure_allocator();
  CLI::App app{
      "ddrive-server: LQR tracking sessions for differential-drive robots, served as a "
      "web dashboard with a REST and WebSocket API."};
  ddrive::app::ServerFlags flags;
  flags.add_flags(app);
  ddrive::robot::RobotServiceOptions robot_options;
  robot_options.add_flags(app);
  ddrive::recording::RunRecorderOptions record_options;
  record_options.add_flags(app);
  CLI11_PARSE(app, argc, argv);
  flags.apply();
  ServerConfig& config = flags.config;

  spdlog::set_level(spdlog::level::from_str(config.log_level));
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e %^%l%$ %v");

  try {
    resolve(config, flags.token_file);
    raise_file_limit();
    return serve(config, robot_options, record_options);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
