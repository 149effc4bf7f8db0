// A robot on a serial device: opens it (raw, at the given baud rate), runs a StreamLink over
// it, and reopens it a second after it fails or closes, until stopped.
#pragma once

#include <boost/asio/serial_port.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <memory>
#include <string>

#include "ddrive/robot/robot_registry.h"

namespace ddrive::robot {

class SerialConnector : public std::enable_shared_from_this<SerialConnector> {
 public:
  SerialConnector(boost::asio::io_context& ioc, RobotRegistry& registry, std::string device,
                  unsigned baud);

  void run();
  void stop();
  const std::string& device() const { return device_; }

 private:
  void do_open();
  void on_closed();
  void do_retry();

  boost::asio::io_context& ioc_;
  boost::asio::strand<boost::asio::io_context::executor_type> strand_;
  RobotRegistry& registry_;
  std::string device_;
  unsigned baud_;
  boost::asio::steady_timer retry_timer_;
  std::weak_ptr<RobotLink> link_;
  bool stopped_ = false;
  bool logged_failure_ = false;
};

}  // namespace ddrive::robot
