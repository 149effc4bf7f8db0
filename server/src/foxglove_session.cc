#include "foxglove_session.h"

#include <spdlog/spdlog.h>

#include <boost/asio/dispatch.hpp>
#include <boost/asio/post.hpp>
#include <boost/beast/core/buffers_to_string.hpp>
#include <boost/beast/ssl.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/beast/websocket/ssl.hpp>

#include "foxglove_hub.h"

namespace ddrive::server {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;
namespace foxglove = api::foxglove;

}  // namespace

template <class Stream>
FoxgloveSession<Stream>::FoxgloveSession(Stream&& stream, std::shared_ptr<SharedState> state)
    : ws_(std::move(stream)), state_(std::move(state)), stuck_timer_(ws_.get_executor()) {}

template <class Stream>
FoxgloveSession<Stream>::~FoxgloveSession() {
  if (registered_) state_->remove_connection(this);
  if (counted_) state_->metrics().websocket_clients.fetch_sub(1);
}

template <class Stream>
void FoxgloveSession<Stream>::run(beast::http::request<beast::http::string_body> request) {
  registered_ = state_->add_connection(this, this->weak_from_this());
  if (!registered_) return;
  const Limits& limits = state_->limits();
  websocket::stream_base::timeout timeout =
      websocket::stream_base::timeout::suggested(beast::role_type::server);
  timeout.idle_timeout = limits.ws_idle_timeout;  // pings at half of it, closes without pongs
  timeout.keep_alive_pings = true;
  ws_.set_option(timeout);
  ws_.read_message_max(limits.ws_message_bytes);  // beyond: close 1009
  ws_.auto_fragment(false);
  // The subprotocol the upgrade's check made sure the client offers (request_handler.cc).
  ws_.set_option(websocket::stream_base::decorator([](websocket::response_type& response) {
    response.set(beast::http::field::server, "ddrive");
    response.set(beast::http::field::sec_websocket_protocol, foxglove::kSubprotocol);
  }));
  auto shared_request =
      std::make_shared<beast::http::request<beast::http::string_body>>(std::move(request));
  asio::dispatch(ws_.get_executor(), [self = this->shared_from_this(), shared_request] {
    self->ws_.async_accept(
        *shared_request,
        [self, shared_request](const boost::system::error_code& ec) { self->on_accept(ec); });
  });
}

template <class Stream>
void FoxgloveSession<Stream>::on_accept(const boost::system::error_code& ec) {
  if (ec) return;
  accepted_ = true;
  counted_ = true;
  state_->metrics().websocket_clients.fetch_add(1);
  // serverInfo and the advertise of every channel are queued by the hub.
  state_->foxglove().add_client(this->shared_from_this());
  joined_ = true;
  if (close_pending_) {
    do_close(*close_pending_);
  } else if (state_->stopping()) {
    do_close(static_cast<std::uint16_t>(websocket::close_code::going_away));
  }
  do_read();
}

template <class Stream>
void FoxgloveSession<Stream>::do_read() {
  ws_.async_read(
      buffer_, [self = this->shared_from_this()](const boost::system::error_code& ec,
                                                 std::size_t bytes) { self->on_read(ec, bytes); });
}

template <class Stream>
void FoxgloveSession<Stream>::on_read(const boost::system::error_code& ec, std::size_t /*bytes*/) {
  if (ec) {
    detach();
    return;
  }
  const bool binary = ws_.got_binary();
  const std::string text = beast::buffers_to_string(buffer_.data());
  buffer_.consume(buffer_.size());
  if (binary) {
    // Client publishing and services are not among the server's capabilities.
    std::string status;
    foxglove::append_status(status, foxglove::StatusLevel::kError,
                            "binary messages are not supported: this server only publishes");
    send_text(std::make_shared<const std::string>(std::move(status)));
  } else {
    state_->foxglove().on_client_message(this->shared_from_this(), text);
  }
  do_read();
}

template <class Stream>
void FoxgloveSession<Stream>::detach() {
  closing_ = true;
  if (joined_) {
    joined_ = false;
    state_->foxglove().remove_client(this);
  }
  queue_.clear();
  stuck_timer_.cancel();
}

template <class Stream>
void FoxgloveSession<Stream>::send_text(std::shared_ptr<const std::string> message) {
  asio::dispatch(ws_.get_executor(),
                 [self = this->shared_from_this(), message = std::move(message)]() mutable {
                   const std::string_view payload = *message;
                   self->on_send(Queued{std::move(message), payload, false, {}});
                 });
}

template <class Stream>
void FoxgloveSession<Stream>::send_data(std::uint32_t subscription, std::uint64_t time_ns,
                                        std::shared_ptr<const std::string> holder,
                                        std::string_view payload) {
  asio::dispatch(ws_.get_executor(),
                 [self = this->shared_from_this(),
                  queued = Queued{std::move(holder), payload, true,
                                  foxglove::message_data_header(subscription, time_ns)}]() mutable {
                   self->on_send(std::move(queued));
                 });
}

template <class Stream>
void FoxgloveSession<Stream>::on_send(Queued queued) {
  const bool droppable = queued.binary;
  if (closing_ || (close_pending_ && droppable)) return;
  const Limits& limits = state_->limits();
  if (queue_.size() >= limits.ws_queue_messages) {
    if (!full_since_) {
      full_since_ = std::chrono::steady_clock::now();
      stuck_timer_.expires_after(limits.ws_stuck_timeout);
      stuck_timer_.async_wait(
          [self = this->shared_from_this()](const boost::system::error_code& ec) {
            if (!ec) self->disconnect_stuck();
          });
    }
    // Drop the oldest messageData not in flight: the latest win.
    auto victim = queue_.begin() + (writing_ ? 1 : 0);
    while (victim != queue_.end() && !victim->binary) ++victim;
    if (victim != queue_.end()) {
      queue_.erase(victim);
      state_->metrics().frames_dropped.fetch_add(1, std::memory_order_relaxed);
    } else if (droppable) {
      state_->metrics().frames_dropped.fetch_add(1, std::memory_order_relaxed);
      return;
    }
  } else if (full_since_ && queue_.size() <= limits.ws_queue_messages / 2) {
    full_since_.reset();
    stuck_timer_.cancel();
  }
  queue_.push_back(std::move(queued));
  if (!writing_ && accepted_) do_write();
}

template <class Stream>
void FoxgloveSession<Stream>::disconnect_stuck() {
  if (closing_ || !full_since_) return;
  spdlog::warn("foxglove client stuck at its queue cap: disconnected");
  detach();
  beast::get_lowest_layer(ws_).close();
}

template <class Stream>
void FoxgloveSession<Stream>::do_write() {
  writing_ = true;
  const Queued& front = queue_.front();
  auto done = [self = this->shared_from_this()](const boost::system::error_code& ec, std::size_t) {
    self->on_write(ec);
  };
  if (front.binary) {
    ws_.binary(true);
    const std::array<asio::const_buffer, 2> buffers{
        asio::buffer(front.header), asio::buffer(front.payload.data(), front.payload.size())};
    ws_.async_write(buffers, std::move(done));
  } else {
    ws_.text(true);
    ws_.async_write(asio::buffer(front.payload.data(), front.payload.size()), std::move(done));
  }
}

template <class Stream>
void FoxgloveSession<Stream>::on_write(const boost::system::error_code& ec) {
  writing_ = false;
  if (ec) {
    detach();
    return;
  }
  if (!queue_.empty()) queue_.pop_front();
  if (full_since_ && queue_.size() <= state_->limits().ws_queue_messages / 2) {
    full_since_.reset();
    stuck_timer_.cancel();
  }
  if (closing_) return;
  if (!queue_.empty()) {
    do_write();
  } else if (close_pending_) {
    do_close(*close_pending_);
  }
}

template <class Stream>
void FoxgloveSession<Stream>::close(std::uint16_t code) {
  asio::post(ws_.get_executor(), [self = this->shared_from_this(), code] {
    if (self->closing_ || self->close_pending_) return;
    if (self->writing_ || !self->accepted_) {
      self->close_pending_ = code;  // after what is queued
    } else {
      self->do_close(code);
    }
  });
}

template <class Stream>
void FoxgloveSession<Stream>::do_close(std::uint16_t code) {
  if (closing_) return;
  closing_ = true;
  ws_.async_close(
      websocket::close_reason(code),
      [self = this->shared_from_this()](const boost::system::error_code&) { self->detach(); });
}

template <class Stream>
void FoxgloveSession<Stream>::shutdown() {
  close(static_cast<std::uint16_t>(websocket::close_code::going_away));
}

template class FoxgloveSession<PlainStream>;
template class FoxgloveSession<TlsStream>;

}  // namespace ddrive::server
