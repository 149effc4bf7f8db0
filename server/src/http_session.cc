#include "http_session.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <boost/asio/dispatch.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/core/stream_traits.hpp>
#include <boost/beast/http/chunk_encode.hpp>
#include <boost/beast/http/read.hpp>
#include <boost/beast/http/write.hpp>
#include <boost/beast/websocket/rfc6455.hpp>

#include "ddrive/api/problem.h"
#include "ddrive/api/stream_codec.h"
#include "foxglove_session.h"
#include "request_handler.h"
#include "websocket_session.h"

namespace ddrive::server {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;

template <class Stream>
Stream make_stream(beast::tcp_stream&& stream, asio::ssl::context* tls) {
  if constexpr (std::is_same_v<Stream, TlsStream>) {
    return Stream(std::move(stream), *tls);
  } else {
    (void)tls;
    return std::move(stream);
  }
}

}  // namespace

template <class Stream>
HttpSession<Stream>::HttpSession(beast::tcp_stream&& stream, std::shared_ptr<SharedState> state,
                                 std::string client, asio::ssl::context* tls)
    : stream_(make_stream<Stream>(std::move(stream), tls)),
      state_(std::move(state)),
      client_(std::move(client)) {}

template <class Stream>
HttpSession<Stream>::~HttpSession() {
  if (registered_) state_->remove_connection(this);
}

template <class Stream>
void HttpSession<Stream>::run() {
  registered_ = state_->add_connection(this, this->weak_from_this());
  if (!registered_) return;
  // Run on the connection's strand from here on.
  asio::dispatch(stream_.get_executor(), [self = this->shared_from_this()] {
    if constexpr (std::is_same_v<Stream, TlsStream>) {
      beast::get_lowest_layer(self->stream_).expires_after(self->state_->limits().read_timeout);
      self->stream_.async_handshake(
          asio::ssl::stream_base::server,
          [self](const boost::system::error_code& ec) { self->on_handshake(ec); });
    } else {
      self->do_read();
    }
  });
}

template <class Stream>
void HttpSession<Stream>::on_handshake(const boost::system::error_code& ec) {
  if (ec) return;  // a failed handshake just ends the connection
  do_read();
}

template <class Stream>
void HttpSession<Stream>::shutdown() {
  asio::post(stream_.get_executor(), [self = this->shared_from_this()] {
    boost::system::error_code ignored;
    beast::get_lowest_layer(self->stream_)
        .socket()
        .shutdown(asio::ip::tcp::socket::shutdown_both, ignored);
    beast::get_lowest_layer(self->stream_).close();
  });
}

template <class Stream>
void HttpSession<Stream>::do_read() {
  if (!first_ && buffer_.size() == 0) {
    wait_idle();
    return;
  }
  first_ = false;
  parser_.emplace();
  parser_->header_limit(static_cast<std::uint32_t>(state_->limits().header_bytes));
  parser_->body_limit(state_->limits().body_bytes);
  // The whole request (headers and body) within the read timeout: slowloris gets closed.
  beast::get_lowest_layer(stream_).expires_after(state_->limits().read_timeout);
  http::async_read(
      stream_, buffer_, *parser_,
      [self = this->shared_from_this()](const boost::system::error_code& ec, std::size_t bytes) {
        self->on_read(ec, bytes);
      });
}

template <class Stream>
void HttpSession<Stream>::wait_idle() {
  // Keep-alive: wait up to the idle timeout for the next request's first bytes.
  beast::get_lowest_layer(stream_).expires_after(state_->limits().idle_timeout);
  stream_.async_read_some(
      buffer_.prepare(4096),
      [self = this->shared_from_this()](const boost::system::error_code& ec, std::size_t bytes) {
        self->on_idle(ec, bytes);
      });
}

template <class Stream>
void HttpSession<Stream>::on_idle(const boost::system::error_code& ec, std::size_t bytes) {
  if (ec) {
    do_close();
    return;
  }
  buffer_.commit(bytes);
  first_ = true;  // bytes are here: read the request under the read timeout
  do_read();
}

template <class Stream>
void HttpSession<Stream>::on_read(const boost::system::error_code& ec, std::size_t /*bytes*/) {
  if (ec == http::error::end_of_stream || ec == asio::error::eof || ec == beast::error::timeout ||
      ec == asio::error::operation_aborted) {
    do_close();
    return;
  }
  if (ec == http::error::header_limit) {
    send_error(431, "request headers above the limit");
    return;
  }
  if (ec == http::error::body_limit) {
    send_error(413, "request body above the limit");
    return;
  }
  if (ec) {
    if (ec.category() == boost::system::error_code(http::error::bad_version).category()) {
      send_error(400, "malformed HTTP request");
    } else {
      do_close();
    }
    return;
  }
  handle();
}

template <class Stream>
void HttpSession<Stream>::send_error(int status, const char* detail) {
  started_ = std::chrono::steady_clock::now();
  send(api::problem(status, detail), false, -1);
}

template <class Stream>
void HttpSession<Stream>::handle() {
  started_ = std::chrono::steady_clock::now();
  const auto& request = parser_->get();
  const bool keep_alive = request.keep_alive();
  IncomingRequest in;
  in.request.method = api::method_from_string(request.method_string());
  api::set_target(in.request, request.target());
  in.request.body = request.body();
  in.request.content_type = request[http::field::content_type];
  in.request.accept = request[http::field::accept];
  in.request.authorization = request[http::field::authorization];
  in.request.websocket_upgrade = beast::websocket::is_upgrade(request);
  in.host = request[http::field::host];
  in.origin = request[http::field::origin];
  in.if_none_match = request[http::field::if_none_match];
  in.websocket_protocol = request[http::field::sec_websocket_protocol];
  in.client = client_;

  HttpAnswer answer = handle_request(*state_, in);
  switch (answer.next) {
    case HttpAnswer::Next::kRespond:
      send(std::move(answer.response), keep_alive && !answer.close, answer.route);
      return;
    case HttpAnswer::Next::kRunBlocking:
      offload(in.request, keep_alive, answer.cors_origin);
      return;
    case HttpAnswer::Next::kUpgrade:
      // Either a WebSocket session owns the connection now, or the connection is gone.
      upgrade(answer.route, std::move(answer.session), answer.fleet_view, answer.foxglove);
      return;
  }
}

template <class Stream>
void HttpSession<Stream>::offload(const api::Request& request, bool keep_alive,
                                  std::string_view cors_origin) {
  // The request's views point into parser_, which stays as it is until the response is sent:
  // nothing more is read from this connection meanwhile.
  asio::post(state_->workers(), [self = this->shared_from_this(), request = api::Request(request),
                                 keep_alive, origin = std::string(cors_origin)]() mutable {
    api::Dispatch dispatch = self->state_->routes().dispatch(request, self->state_->context());
    asio::post(self->stream_.get_executor(), [self, dispatch = std::move(dispatch), keep_alive,
                                              origin = std::move(origin)]() mutable {
      add_api_headers(dispatch.response, origin);
      // The read's deadline may have passed while the handler ran: the write gets its own.
      beast::get_lowest_layer(self->stream_).expires_after(self->state_->limits().read_timeout);
      self->send(std::move(dispatch.response), keep_alive, dispatch.route);
    });
  });
}

template <class Stream>
bool HttpSession<Stream>::upgrade(int route, std::shared_ptr<TrackingSession> session,
                                  api::FleetView view, bool foxglove) {
  state_->metrics().record(route, 101, std::chrono::steady_clock::now() - started_);
  beast::get_lowest_layer(stream_).expires_never();
  if (foxglove) {
    std::make_shared<FoxgloveSession<Stream>>(std::move(stream_), state_)->run(parser_->release());
    return true;
  }
  if constexpr (std::is_same_v<Stream, PlainStream>) {
    if (session) {
      // Move the socket onto the session's executor: its frames then reach the client's write
      // queue inline, without a posted handler or a thread crossing per frame. (Asio
      // deregisters the old descriptor before closing it.)
      boost::system::error_code ec;
      auto& socket = stream_.socket();
      const auto protocol = socket.local_endpoint(ec).protocol();
      const int fd = ::dup(socket.native_handle());
      if (!ec && fd >= 0) {
        socket.close(ec);
        asio::ip::tcp::socket moved(session->executor());
        moved.assign(protocol, fd, ec);
        if (!ec) {
          std::make_shared<WebsocketSession<Stream>>(PlainStream(std::move(moved)), state_,
                                                     std::move(session))
              ->run(parser_->release());
          return true;
        }
      }
      if (fd >= 0 && ec) ::close(fd);
      return false;  // the connection is gone
    }
  }
  std::make_shared<WebsocketSession<Stream>>(std::move(stream_), state_, std::move(session), view)
      ->run(parser_->release());
  return true;
}

template <class Stream>
void HttpSession<Stream>::send(api::Response&& response, bool keep_alive, int route) {
  const bool head =
      parser_ && parser_->is_header_done() && parser_->get().method() == http::verb::head;
  response_ = {};
  response_.version(11);
  response_.result(static_cast<unsigned>(response.status));
  if (!response.content_type.empty())
    response_.set(http::field::content_type, response.content_type);
  for (auto& [name, value] : response.headers) response_.set(name, std::move(value));
  response_.keep_alive(keep_alive);
  if (response.body_source && !head) {
    const auto latency = std::chrono::steady_clock::now() - started_;
    state_->metrics().record(route, response.status, latency);
    send_stream(std::move(response), keep_alive);
    return;
  }
  if (head) {
    response_.content_length(response.body.size());
  } else {
    response_.body() = std::move(response.body);
    response_.prepare_payload();
  }
  const auto latency = std::chrono::steady_clock::now() - started_;
  state_->metrics().record(route, response.status, latency);
  if (parser_ && parser_->is_header_done()) {
    spdlog::debug("http {} {} {} {} {}us", client_, parser_->get().method_string(),
                  parser_->get().target(), response.status,
                  std::chrono::duration_cast<std::chrono::microseconds>(latency).count());
  }
  http::async_write(
      stream_, response_,
      [self = this->shared_from_this(), keep_alive](
          const boost::system::error_code& ec, std::size_t) { self->on_write(ec, keep_alive); });
}

template <class Stream>
void HttpSession<Stream>::send_stream(api::Response&& response, bool keep_alive) {
  stream_header_ = {};
  stream_header_.version(11);
  stream_header_.result(response_.result());
  for (const auto& field : response_) stream_header_.set(field.name_string(), field.value());
  stream_header_.keep_alive(keep_alive);
  stream_header_.chunked(true);
  response_ = {};
  source_ = std::move(response.body_source);
  piece_ = std::move(response.body);
  stream_serializer_.emplace(stream_header_);
  // Each write gets the read timeout as its deadline: a client that stops reading is cut.
  beast::get_lowest_layer(stream_).expires_after(state_->limits().read_timeout);
  http::async_write_header(stream_, *stream_serializer_,
                           [self = this->shared_from_this(), keep_alive](
                               const boost::system::error_code& ec, std::size_t) {
                             if (ec) {
                               self->do_close();
                               return;
                             }
                             if (!self->piece_.empty()) {
                               self->on_piece(true, false, keep_alive);
                             } else {
                               self->do_next_piece(keep_alive);
                             }
                           });
}

template <class Stream>
void HttpSession<Stream>::do_next_piece(bool keep_alive) {
  // The source reads the store: on the workers, then back here to write.
  asio::post(state_->workers(), [self = this->shared_from_this(), keep_alive] {
    bool more = false;
    bool failed = false;
    self->piece_.clear();
    try {
      constexpr std::size_t kPieceBytes = 64 * 1024;
      do {
        more = self->source_(self->piece_);
      } while (more && self->piece_.size() < kPieceBytes);
    } catch (const std::exception& e) {
      spdlog::warn("http {}: a streamed response was cut short: {}", self->client_, e.what());
      failed = true;
    }
    asio::post(self->stream_.get_executor(),
               [self, more, failed, keep_alive] { self->on_piece(more, failed, keep_alive); });
  });
}

template <class Stream>
void HttpSession<Stream>::on_piece(bool more, bool failed, bool keep_alive) {
  if (failed) {
    source_ = nullptr;
    do_close();  // the client sees the chunked body end without its last chunk
    return;
  }
  beast::get_lowest_layer(stream_).expires_after(state_->limits().read_timeout);
  const auto self = this->shared_from_this();
  if (!piece_.empty()) {
    asio::async_write(stream_, http::make_chunk(asio::buffer(piece_)),
                      [self, more, keep_alive](const boost::system::error_code& ec, std::size_t) {
                        self->piece_.clear();
                        if (ec) {
                          self->source_ = nullptr;
                          self->do_close();
                          return;
                        }
                        if (more) {
                          self->do_next_piece(keep_alive);
                        } else {
                          self->on_piece(false, false, keep_alive);
                        }
                      });
    return;
  }
  if (more) {
    do_next_piece(keep_alive);
    return;
  }
  source_ = nullptr;
  asio::async_write(stream_, http::make_chunk_last(),
                    [self, keep_alive](const boost::system::error_code& ec, std::size_t) {
                      self->stream_serializer_.reset();
                      self->on_write(ec, keep_alive);
                    });
}

template <class Stream>
void HttpSession<Stream>::on_write(const boost::system::error_code& ec, bool keep_alive) {
  if (ec) {
    do_close();
    return;
  }
  if (!keep_alive || state_->stopping()) {
    drain();
    return;
  }
  response_ = {};
  do_read();
}

template <class Stream>
void HttpSession<Stream>::drain() {
  // Closing with unread input would reset the connection and could destroy the response
  // before the client reads it (e.g. a 413 before the body): half-close, then discard input
  // for a moment.
  boost::system::error_code ignored;
  if constexpr (!std::is_same_v<Stream, TlsStream>) {
    stream_.socket().shutdown(asio::ip::tcp::socket::shutdown_send, ignored);
  }
  if (!draining_) beast::get_lowest_layer(stream_).expires_after(std::chrono::seconds(1));
  draining_ = true;
  buffer_.clear();
  stream_.async_read_some(
      buffer_.prepare(16384),
      [self = this->shared_from_this()](const boost::system::error_code& ec, std::size_t) {
        if (ec) {
          self->do_close();
        } else {
          self->drain();
        }
      });
}

template <class Stream>
void HttpSession<Stream>::do_close() {
  boost::system::error_code ignored;
  beast::get_lowest_layer(stream_).socket().shutdown(asio::ip::tcp::socket::shutdown_both, ignored);
  beast::get_lowest_layer(stream_).close();
}

template class HttpSession<PlainStream>;
template class HttpSession<TlsStream>;

}  // namespace ddrive::server
