#include "ddrive/robot/robot_acceptor.h"

#include <boost/asio/post.hpp>
#include <boost/asio/strand.hpp>

#include "ddrive/robot/stream_link.h"

namespace ddrive::robot {
namespace asio = boost::asio;
using asio::ip::tcp;

RobotAcceptor::RobotAcceptor(asio::io_context& ioc, RobotRegistry& registry,
                             const tcp::endpoint& endpoint)
    : ioc_(ioc), registry_(registry), acceptor_(asio::make_strand(ioc)) {
  acceptor_.open(endpoint.protocol());
  acceptor_.set_option(asio::socket_base::reuse_address(true));
  acceptor_.bind(endpoint);
  acceptor_.listen(asio::socket_base::max_listen_connections);
  port_ = acceptor_.local_endpoint().port();
}

void RobotAcceptor::run() {
  asio::post(acceptor_.get_executor(), [self = shared_from_this()] { self->do_accept(); });
}

void RobotAcceptor::stop() {
  asio::post(acceptor_.get_executor(), [self = shared_from_this()] {
    boost::system::error_code ignored;
    self->acceptor_.close(ignored);
  });
}

void RobotAcceptor::do_accept() {
  // Each link gets its own strand.
  acceptor_.async_accept(
      asio::make_strand(ioc_),
      [self = shared_from_this()](boost::system::error_code ec, tcp::socket socket) {
        self->on_accept(ec, std::move(socket));
      });
}

void RobotAcceptor::on_accept(boost::system::error_code ec, tcp::socket socket) {
  if (ec == asio::error::operation_aborted || !acceptor_.is_open()) return;
  if (!ec) {
    boost::system::error_code ignored;
    socket.set_option(tcp::no_delay(true), ignored);  // a CMD line must not wait for Nagle
    const auto remote = socket.remote_endpoint(ignored);
    const std::string peer = remote.address().to_string() + ':' + std::to_string(remote.port());
    std::make_shared<StreamLink<tcp::socket>>(std::move(socket), registry_, "tcp", peer)->run();
  }
  do_accept();  // on an error too (e.g. out of descriptors): keep accepting
}

}  // namespace ddrive::robot
