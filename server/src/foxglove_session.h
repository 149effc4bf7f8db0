// One client of the Foxglove WebSocket (GET /foxglove, subprotocol foxglove.websocket.v1):
// text messages (the protocol's JSON) and binary messageData out, the client's subscribe and
// unsubscribe in (to the hub). Writes go through a queue with one write in flight, as the
// session streams' (websocket_session.h): past the cap the oldest messageData go (drops
// counted), and a reader stuck at the cap for the stuck timeout is disconnected.
#pragma once

#include <array>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core/flat_buffer.hpp>
#include <boost/beast/http/message.hpp>
#include <boost/beast/http/string_body.hpp>
#include <boost/beast/websocket/stream.hpp>
#include <chrono>
#include <deque>
#include <memory>
#include <optional>
#include <string>

#include "connection.h"
#include "ddrive/api/foxglove_protocol.h"
#include "foxglove_client.h"
#include "http_session.h"
#include "shared_state.h"

namespace ddrive::server {

template <class Stream>
class FoxgloveSession final : public Connection,
                              public FoxgloveClient,
                              public std::enable_shared_from_this<FoxgloveSession<Stream>> {
 public:
  FoxgloveSession(Stream&& stream, std::shared_ptr<SharedState> state);
  ~FoxgloveSession() override;

  void run(boost::beast::http::request<boost::beast::http::string_body> request);

  void send_text(std::shared_ptr<const std::string> message) override;
  void send_data(std::uint32_t subscription, std::uint64_t time_ns,
                 std::shared_ptr<const std::string> holder, std::string_view payload) override;
  void close(std::uint16_t code) override;
  void shutdown() override;

 private:
  struct Queued {
    std::shared_ptr<const std::string> holder;  // keeps `payload` alive
    std::string_view payload;
    bool binary;  // a messageData: `header` goes first; droppable
    std::array<char, api::foxglove::kMessageDataHeaderBytes> header;
  };

  void on_accept(const boost::system::error_code& ec);
  void do_read();
  void on_read(const boost::system::error_code& ec, std::size_t bytes);
  void on_send(Queued queued);
  void do_write();
  void on_write(const boost::system::error_code& ec);
  void do_close(std::uint16_t code);
  void detach();
  void disconnect_stuck();

  boost::beast::websocket::stream<Stream> ws_;
  std::shared_ptr<SharedState> state_;
  boost::beast::flat_buffer buffer_;
  std::deque<Queued> queue_;  // front is in flight while writing_
  bool writing_ = false;
  bool accepted_ = false;
  bool closing_ = false;
  bool joined_ = false;  // added to the hub
  std::optional<std::uint16_t> close_pending_;
  std::optional<std::chrono::steady_clock::time_point> full_since_;
  boost::asio::steady_timer stuck_timer_;  // armed while the queue is at its cap
  bool registered_ = false;
  bool counted_ = false;
};

}  // namespace ddrive::server
