#include "websocket_session.h"

#include <spdlog/spdlog.h>

#include <boost/asio/dispatch.hpp>
#include <boost/asio/post.hpp>
#include <boost/beast/core/buffers_to_string.hpp>
#include <boost/beast/ssl.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/beast/websocket/ssl.hpp>

#include "ddrive/api/handlers.h"
#include "ddrive/api/problem.h"
#include "ddrive/api/stream_codec.h"

namespace ddrive::server {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;

}  // namespace

template <class Stream>
WebsocketSession<Stream>::WebsocketSession(Stream&& stream, std::shared_ptr<SharedState> state,
                                           std::shared_ptr<TrackingSession> session,
                                           api::FleetView view)
    : ws_(std::move(stream)),
      state_(std::move(state)),
      session_(std::move(session)),
      view_(view),
      stuck_timer_(ws_.get_executor()) {
  using Home = asio::io_context::executor_type;
  // target() points into the type-erased executor: keep that alive while it is read.
  const auto executor = ws_.get_executor();
  if (const Home* home = executor.template target<Home>()) home_ = *home;
}

template <class Stream>
WebsocketSession<Stream>::~WebsocketSession() {
  if (registered_) state_->remove_connection(this);
  if (counted_) state_->metrics().websocket_clients.fetch_sub(1);
}

template <class Stream>
void WebsocketSession<Stream>::run(beast::http::request<beast::http::string_body> request) {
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
  ws_.set_option(websocket::stream_base::decorator([](websocket::response_type& response) {
    response.set(beast::http::field::server, "ddrive");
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
void WebsocketSession<Stream>::on_accept(const boost::system::error_code& ec) {
  if (ec) return;
  accepted_ = true;
  counted_ = true;
  state_->metrics().websocket_clients.fetch_add(1);
  // Subscribing queues the first message (hello or fleet) atomically with the stream.
  if (session_) {
    session_->subscribe(this->shared_from_this());
  } else {
    state_->sessions().subscribe_fleet(this->shared_from_this(), view_);
  }
  if (close_pending_) {
    do_close(*close_pending_);
  } else if (state_->stopping()) {
    do_close(static_cast<std::uint16_t>(websocket::close_code::going_away));
  }
  do_read();
}

template <class Stream>
void WebsocketSession<Stream>::do_read() {
  ws_.async_read(
      buffer_, [self = this->shared_from_this()](const boost::system::error_code& ec,
                                                 std::size_t bytes) { self->on_read(ec, bytes); });
}

template <class Stream>
void WebsocketSession<Stream>::on_read(const boost::system::error_code& ec, std::size_t /*bytes*/) {
  if (ec) {
    // Closed by the peer, by us, by a timeout or by a message above the limit (Beast has
    // sent close 1009 then): the stream ends here.
    detach();
    return;
  }
  const std::string text = beast::buffers_to_string(buffer_.data());
  buffer_.consume(buffer_.size());
  if (session_) {
    try {
      const api::StreamCommand command = api::parse_stream_command(text);
      session_->control(command.command, command.rate, state_->sessions().estop_engaged());
    } catch (...) {
      std::string message;
      api::append_error_message(message, api::problem_of(std::current_exception()));
      on_send(std::make_shared<const std::string>(std::move(message)), false);
    }
  }
  do_read();
}

template <class Stream>
void WebsocketSession<Stream>::detach() {
  closing_ = true;
  if (session_) {
    session_->unsubscribe(this);
  } else {
    state_->sessions().fleet().unsubscribe(this);
  }
  queue_.clear();
  stuck_timer_.cancel();
}

template <class Stream>
void WebsocketSession<Stream>::deliver(std::shared_ptr<const std::string> message, bool droppable) {
  // Inline when the caller runs on this stream's thread (the session's run loop, for a plain
  // session stream): on_send only queues and starts a write, whose completion Asio never runs
  // inline, and takes no lock. A plain call there: going through the type-erased executor
  // wraps the handler in a function object and copies the executor for every frame.
  if (home_ && home_->running_in_this_thread()) {
    on_send(std::move(message), droppable);
    return;
  }
  asio::dispatch(ws_.get_executor(),
                 [self = this->shared_from_this(), message = std::move(message),
                  droppable]() mutable { self->on_send(std::move(message), droppable); });
}

template <class Stream>
void WebsocketSession<Stream>::on_send(std::shared_ptr<const std::string> message, bool droppable) {
  if (closing_ || (close_pending_ && droppable)) return;
  const Limits& limits = state_->limits();
  if (queue_.size() >= limits.ws_queue_messages) {
    if (!full_since_) {
      // At the cap: if the reader does not drain it within the stuck timeout, it goes, even
      // when no more messages come to notice it.
      full_since_ = std::chrono::steady_clock::now();
      stuck_timer_.expires_after(limits.ws_stuck_timeout);
      stuck_timer_.async_wait(
          [self = this->shared_from_this()](const boost::system::error_code& ec) {
            if (!ec) self->disconnect_stuck();
          });
    }
    // Drop the oldest droppable message that is not in flight: the latest frames win.
    auto victim = queue_.begin() + (writing_ ? 1 : 0);
    while (victim != queue_.end() && !victim->droppable) ++victim;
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
  queue_.push_back(Queued{std::move(message), droppable});
  if (!writing_ && accepted_) do_write();
}

template <class Stream>
void WebsocketSession<Stream>::disconnect_stuck() {
  if (closing_ || !full_since_) return;
  // Stuck at the cap: the reader is not reading. Close the socket under it.
  spdlog::warn("stream client stuck at its queue cap: disconnected");
  detach();
  beast::get_lowest_layer(ws_).close();
}

template <class Stream>
void WebsocketSession<Stream>::do_write() {
  writing_ = true;
  ws_.text(true);
  ws_.async_write(asio::buffer(*queue_.front().message),
                  recycled([self = this->shared_from_this()](const boost::system::error_code& ec,
                                                             std::size_t) { self->on_write(ec); }));
}

template <class Stream>
void WebsocketSession<Stream>::on_write(const boost::system::error_code& ec) {
  writing_ = false;
  if (ec) {
    detach();
    return;
  }
  if (!queue_.empty()) queue_.pop_front();
  // Back to half the cap: the reader keeps up again (a reader that hovers at the cap,
  // dropping frames, counts as stuck).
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
void WebsocketSession<Stream>::close(std::uint16_t code) {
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
void WebsocketSession<Stream>::do_close(std::uint16_t code) {
  if (closing_) return;
  closing_ = true;
  ws_.async_close(
      websocket::close_reason(code),
      [self = this->shared_from_this()](const boost::system::error_code&) { self->detach(); });
}

template <class Stream>
void WebsocketSession<Stream>::shutdown() {
  close(static_cast<std::uint16_t>(websocket::close_code::going_away));
}

template class WebsocketSession<PlainStream>;
template class WebsocketSession<TlsStream>;

}  // namespace ddrive::server
