#include "listener.h"

#include <spdlog/spdlog.h>

#include <boost/asio/post.hpp>
#include <boost/asio/strand.hpp>
#include <boost/asio/write.hpp>

#include "ddrive/api/problem.h"
#include "http_session.h"

namespace ddrive::server {
namespace {

namespace asio = boost::asio;
using asio::ip::tcp;

// Written in place of reading a request when the connection cap is reached.
const std::string& refusal() {
  static const std::string text = [] {
    const std::string body = api::problem_json(503, "too many connections, retry shortly");
    std::string out =
        "HTTP/1.1 503 Service Unavailable\r\n"
        "Content-Type: application/problem+json\r\n"
        "Retry-After: 1\r\n"
        "Connection: close\r\n"
        "Content-Length: ";
    out.append(std::to_string(body.size())).append("\r\n\r\n").append(body);
    return out;
  }();
  return text;
}

}  // namespace

Listener::Listener(asio::io_context& io, const tcp::endpoint& endpoint,
                   std::shared_ptr<SharedState> state, asio::ssl::context* tls,
                   std::function<asio::io_context&()> contexts)
    : io_(io),
      acceptor_(asio::make_strand(io)),
      state_(std::move(state)),
      tls_(tls),
      contexts_(std::move(contexts)) {
  acceptor_.open(endpoint.protocol());
  acceptor_.set_option(asio::socket_base::reuse_address(true));
  acceptor_.bind(endpoint);
  acceptor_.listen(asio::socket_base::max_listen_connections);
}

void Listener::run() { do_accept(); }

void Listener::stop() {
  asio::post(acceptor_.get_executor(), [self = shared_from_this()] {
    boost::system::error_code ignored;
    self->acceptor_.close(ignored);
  });
}

void Listener::do_accept() {
  // Each connection gets its own strand.
  acceptor_.async_accept(
      asio::make_strand(io_),
      [self = shared_from_this()](const boost::system::error_code& ec, tcp::socket socket) {
        self->on_accept(ec, std::move(socket));
      });
}

void Listener::on_accept(const boost::system::error_code& ec, tcp::socket socket) {
  if (ec == asio::error::operation_aborted || !acceptor_.is_open()) return;
  if (ec) {
    spdlog::warn("accept: {}", ec.message());
  } else if (state_->stopping()) {
    // Shutting down: no new work.
  } else if (state_->connection_count() >= state_->limits().max_connections) {
    state_->metrics().connections_refused.fetch_add(1);
    refuse(std::move(socket));
  } else {
    socket.set_option(tcp::no_delay(true));
    boost::system::error_code endpoint_error;
    const auto remote = socket.remote_endpoint(endpoint_error);
    std::string client = endpoint_error ? std::string("unknown") : remote.address().to_string();
    boost::beast::tcp_stream stream(std::move(socket));
    if (tls_) {
      std::make_shared<HttpSession<TlsStream>>(std::move(stream), state_, std::move(client), tls_)
          ->run();
    } else {
      std::make_shared<HttpSession<PlainStream>>(std::move(stream), state_, std::move(client),
                                                 nullptr)
          ->run();
    }
  }
  do_accept();
}

void Listener::refuse(tcp::socket socket) {
  auto shared = std::make_shared<tcp::socket>(std::move(socket));
  asio::async_write(*shared, asio::buffer(refusal()),
                    [shared](const boost::system::error_code&, std::size_t) {
                      boost::system::error_code ignored;
                      shared->shutdown(tcp::socket::shutdown_send, ignored);
                      shared->close(ignored);
                    });
}

}  // namespace ddrive::server
