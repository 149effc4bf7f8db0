#include "ddrive/robot/serial_connector.h"

#include <termios.h>

#include <boost/asio/post.hpp>

#include "ddrive/robot/stream_link.h"

namespace ddrive::robot {
namespace asio = boost::asio;

SerialConnector::SerialConnector(asio::io_context& ioc, RobotRegistry& registry, std::string device,
                                 unsigned baud)
    : ioc_(ioc),
      strand_(asio::make_strand(ioc)),
      registry_(registry),
      device_(std::move(device)),
      baud_(baud),
      retry_timer_(strand_) {}

void SerialConnector::run() {
  asio::post(strand_, [self = shared_from_this()] { self->do_open(); });
}

void SerialConnector::stop() {
  asio::post(strand_, [self = shared_from_this()] {
    self->stopped_ = true;
    self->retry_timer_.cancel();
    if (auto link = self->link_.lock()) link->close();
  });
}

void SerialConnector::do_open() {
  if (stopped_) return;
  // The link runs on a strand of its own, like a TCP link.
  asio::serial_port port(asio::make_strand(ioc_));
  boost::system::error_code ec;
  port.open(device_, ec);
  if (!ec) port.set_option(asio::serial_port_base::baud_rate(baud_), ec);
  if (!ec) port.set_option(asio::serial_port_base::character_size(8), ec);
  if (!ec)
    port.set_option(asio::serial_port_base::parity(asio::serial_port_base::parity::none), ec);
  if (!ec) {
    port.set_option(asio::serial_port_base::stop_bits(asio::serial_port_base::stop_bits::one), ec);
  }
  if (!ec) {
    // No echo, no line discipline: the bytes as the robot sent them.
    ::termios tio{};
    if (::tcgetattr(port.native_handle(), &tio) == 0) {
      ::cfmakeraw(&tio);
      ::tcsetattr(port.native_handle(), TCSANOW, &tio);
    }
  }
  if (ec) {
    if (!logged_failure_) {
      registry_.emit("serial_unavailable", "", {{"device", device_}, {"reason", ec.message()}});
      logged_failure_ = true;
    }
    do_retry();
    return;
  }
  logged_failure_ = false;
  auto on_closed = [self = shared_from_this()] {
    asio::post(self->strand_, [self] { self->on_closed(); });
  };
  auto link = std::make_shared<StreamLink<asio::serial_port>>(std::move(port), registry_, "serial",
                                                              device_, std::move(on_closed));
  link_ = link;
  link->run();
}

void SerialConnector::on_closed() { do_retry(); }

void SerialConnector::do_retry() {
  if (stopped_) return;
  retry_timer_.expires_after(std::chrono::seconds(1));
  retry_timer_.async_wait([self = shared_from_this()](boost::system::error_code ec) {
    if (!ec) self->do_open();
  });
}

}  // namespace ddrive::robot
