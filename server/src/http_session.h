// One HTTP/1.1 connection (plain or TLS): reads a request with its limits beside the read,
// answers it (REST through the route table, or a static file), or hands a WebSocket upgrade
// to a WebsocketSession. Modelled on Beast's advanced_server_flex example.
#pragma once

#include <boost/asio/ssl/context.hpp>
#include <boost/beast/core/flat_buffer.hpp>
#include <boost/beast/core/tcp_stream.hpp>
#include <boost/beast/http/empty_body.hpp>
#include <boost/beast/http/message.hpp>
#include <boost/beast/http/parser.hpp>
#include <boost/beast/http/serializer.hpp>
#include <boost/beast/http/string_body.hpp>
#include <boost/beast/ssl/ssl_stream.hpp>
#include <memory>
#include <optional>
#include <string>

#include "connection.h"
#include "ddrive/api/http.h"
#include "ddrive/api/stream_codec.h"
#include "shared_state.h"
#include "tracking_session.h"

namespace ddrive::server {

using PlainStream = boost::beast::tcp_stream;
using TlsStream = boost::beast::ssl_stream<boost::beast::tcp_stream>;

template <class Stream>
class HttpSession final : public Connection,
                          public std::enable_shared_from_this<HttpSession<Stream>> {
 public:
  // Plain: from the accepted socket's stream. TLS: `tls` is the server's context.
  HttpSession(boost::beast::tcp_stream&& stream, std::shared_ptr<SharedState> state,
              std::string client, boost::asio::ssl::context* tls);
  ~HttpSession() override;

  void run();
  void shutdown() override;

 private:
  void on_handshake(const boost::system::error_code& ec);
  void do_read();
  void wait_idle();
  void on_idle(const boost::system::error_code& ec, std::size_t bytes);
  void on_read(const boost::system::error_code& ec, std::size_t bytes);
  void handle();
  // Runs a blocking route's handler on the server's workers, then sends its response here.
  void offload(const api::Request& request, bool keep_alive, std::string_view cors_origin);
  // Hands the connection to a WebSocket session of the upgrade route `route` (true), streaming
  // `session`, or the fleet in `view` when null; false when the connection is gone.
  bool upgrade(int route, std::shared_ptr<TrackingSession> session, api::FleetView view,
               bool foxglove);
  void send(api::Response&& response, bool keep_alive, int route);
  // A body from a source: the header with chunked encoding, then each piece the source makes
  // on the workers, written as one chunk, one write in flight.
  void send_stream(api::Response&& response, bool keep_alive);
  void do_next_piece(bool keep_alive);
  void on_piece(bool more, bool failed, bool keep_alive);
  void send_error(int status, const char* detail);
  void on_write(const boost::system::error_code& ec, bool keep_alive);
  void do_close();
  void drain();

  Stream stream_;
  std::shared_ptr<SharedState> state_;
  std::string client_;  // the peer's address, for the rate limiter
  boost::beast::flat_buffer buffer_;
  std::optional<boost::beast::http::request_parser<boost::beast::http::string_body>> parser_;
  boost::beast::http::response<boost::beast::http::string_body> response_;
  api::BodySource source_;  // the streamed body's
  std::string piece_;       // the chunk being written
  boost::beast::http::response<boost::beast::http::empty_body> stream_header_;
  std::optional<boost::beast::http::response_serializer<boost::beast::http::empty_body>>
      stream_serializer_;
  std::chrono::steady_clock::time_point started_;
  bool first_ = true;
  bool registered_ = false;
  bool draining_ = false;
};

}  // namespace ddrive::server
