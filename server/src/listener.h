// Accepts connections and starts an HttpSession for each (plain or TLS); beyond the
// connection cap a connection gets a canned 503 and is closed.
#pragma once

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/ssl/context.hpp>
#include <functional>
#include <memory>

#include "shared_state.h"

namespace ddrive::server {

class Listener : public std::enable_shared_from_this<Listener> {
 public:
  // Binds and listens. @throws boost::system::system_error when it cannot.
  // `contexts` gives the context of each accepted connection (e.g. IoPool::next); without
  // it, connections run on `io`.
  Listener(boost::asio::io_context& io, const boost::asio::ip::tcp::endpoint& endpoint,
           std::shared_ptr<SharedState> state, boost::asio::ssl::context* tls,
           std::function<boost::asio::io_context&()> contexts = {});

  std::uint16_t port() const { return acceptor_.local_endpoint().port(); }
  void run();
  void stop();  // closes the acceptor (thread-safe)

 private:
  void do_accept();
  void on_accept(const boost::system::error_code& ec, boost::asio::ip::tcp::socket socket);
  void refuse(boost::asio::ip::tcp::socket socket);

  boost::asio::io_context& io_;
  boost::asio::ip::tcp::acceptor acceptor_;  // on its own strand
  std::shared_ptr<SharedState> state_;
  boost::asio::ssl::context* tls_;
  std::function<boost::asio::io_context&()> contexts_;
};

}  // namespace ddrive::server
