// One WebSocket client of a session stream or of the fleet stream. Writes go through a queue
// with one write in flight; past the cap the oldest droppable frames go (latest win, drops
// counted), and a reader stuck at the cap for the stuck timeout is disconnected. Modelled on
// Beast's websocket chat-multi example.
#pragma once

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
#include "http_session.h"
#include "shared_state.h"
#include "stream_subscriber.h"
#include "thread_block_cache.h"
#include "tracking_session.h"

namespace ddrive::server {

template <class Stream>
class WebsocketSession final : public Connection,
                               public StreamSubscriber,
                               public std::enable_shared_from_this<WebsocketSession<Stream>> {
 public:
  // `session` is the tracking session of a session stream, null for the fleet stream, whose
  // summaries come in `view`.
  WebsocketSession(Stream&& stream, std::shared_ptr<SharedState> state,
                   std::shared_ptr<TrackingSession> session,
                   api::FleetView view = api::FleetView::kFull);
  ~WebsocketSession() override;

  void run(boost::beast::http::request<boost::beast::http::string_body> request);

  void deliver(std::shared_ptr<const std::string> message, bool droppable) override;
  void close(std::uint16_t code) override;
  void shutdown() override;

 private:
  struct Queued {
    std::shared_ptr<const std::string> message;
    bool droppable;
  };

  void on_accept(const boost::system::error_code& ec);
  void do_read();
  void on_read(const boost::system::error_code& ec, std::size_t bytes);
  void on_send(std::shared_ptr<const std::string> message, bool droppable);
  void do_write();
  void on_write(const boost::system::error_code& ec);
  void do_close(std::uint16_t code);
  void detach();
  void disconnect_stuck();

  boost::beast::websocket::stream<Stream> ws_;
  // The executor of a plain session stream's socket (the session's context, one thread): a
  // frame delivered on that thread is queued by a plain call. Empty for the other streams.
  std::optional<boost::asio::io_context::executor_type> home_;
  std::shared_ptr<SharedState> state_;
  std::shared_ptr<TrackingSession> session_;
  api::FleetView view_;
  boost::beast::flat_buffer buffer_;
  std::deque<Queued> queue_;  // front is in flight while writing_
  bool writing_ = false;
  bool accepted_ = false;
  bool closing_ = false;
  std::optional<std::uint16_t> close_pending_;
  std::optional<std::chrono::steady_clock::time_point> full_since_;
  boost::asio::steady_timer stuck_timer_;  // armed while the queue is at its cap
  bool registered_ = false;
  bool counted_ = false;
};

}  // namespace ddrive::server
