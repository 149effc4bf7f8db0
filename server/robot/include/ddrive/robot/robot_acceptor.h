// Accepts robots dialling in over TCP (default 127.0.0.1:9000) and hands each connection to a
// StreamLink on its own strand.
#pragma once

#include <boost/asio/ip/tcp.hpp>
#include <memory>

#include "ddrive/robot/robot_registry.h"

namespace ddrive::robot {

class RobotAcceptor : public std::enable_shared_from_this<RobotAcceptor> {
 public:
  // @throws boost::system::system_error when the endpoint cannot be bound.
  RobotAcceptor(boost::asio::io_context& ioc, RobotRegistry& registry,
                const boost::asio::ip::tcp::endpoint& endpoint);

  void run();
  void stop();
  std::uint16_t port() const { return port_; }

 private:
  void do_accept();
  void on_accept(boost::system::error_code ec, boost::asio::ip::tcp::socket socket);

  boost::asio::io_context& ioc_;
  RobotRegistry& registry_;
  boost::asio::ip::tcp::acceptor acceptor_;
  std::uint16_t port_ = 0;
};

}  // namespace ddrive::robot
