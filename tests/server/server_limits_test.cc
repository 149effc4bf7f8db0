// The real ddrive-server's limits, slowloris, TLS and shutdown.
#include <boost/asio/ssl.hpp>
#include <boost/beast/ssl.hpp>

#include "server_harness.h"

namespace ddrive::testing {
namespace {

std::string request_head(unsigned short port, const std::string& extra) {
  return "GET /api/v1/sessions HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) +
         "\r\nAuthorization: Bearer " + kToken + "\r\n" + extra;
}

TEST(Limits, OversizedHeaderIs431) {
  ServerProcess server;
  const std::string raw = raw_exchange(
      server.port(),
      request_head(server.port(), "X-Padding: " + std::string(9000, 'a') + "\r\n\r\n"));
  EXPECT_EQ(status_of(raw), 431) << raw.substr(0, 200);
}

TEST(Limits, OversizedBodyIs413WithoutReadingIt) {
  ServerProcess server;
  const std::string raw = raw_exchange(
      server.port(), "POST /api/v1/sessions HTTP/1.1\r\nHost: 127.0.0.1:" +
                         std::to_string(server.port()) + "\r\nAuthorization: Bearer " + kToken +
                         "\r\nContent-Type: application/json\r\nContent-Length: 2000000\r\n\r\n{");
  EXPECT_EQ(status_of(raw), 413) << raw.substr(0, 200);
}

TEST(Limits, OversizedWebSocketMessageCloses1009) {
  ServerProcess server;
  StreamClient fleet(server.port(), std::string("/api/v1/stream?token=") + kToken);
  fleet.read();
  fleet.send(std::string(70 * 1024, 'x'));
  beast::error_code ec;
  for (int i = 0; i < 100 && !ec; ++i) {
    beast::flat_buffer buffer;
    fleet.ws().read(buffer, ec);
  }
  // The close frame says why, whether or not the close handshake completed.
  EXPECT_TRUE(ec);
  EXPECT_EQ(fleet.ws().reason().code, websocket::close_code::too_big);
}

TEST(Limits, ConnectionCapIs503) {
  ServerProcess server({"--max-connections", "4"});
  asio::io_context io;
  std::vector<tcp::socket> held;
  for (int i = 0; i < 4; ++i) {
    held.emplace_back(io);
    held.back().connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), server.port()));
  }
  // The held sockets are registered once the server has accepted them.
  bool refused = eventually([&] {
    return status_of(raw_exchange(server.port(), request_head(server.port(), "\r\n"))) == 503;
  });
  EXPECT_TRUE(refused);
  held.clear();
  EXPECT_TRUE(eventually([&] {
    return status_of(raw_exchange(server.port(),
                                  request_head(server.port(), "Connection: close\r\n\r\n"))) == 200;
  }));
}

TEST(Limits, SessionCapIs429) {
  ServerProcess server({"--max-sessions", "2"});
  Client client(server.port());
  EXPECT_EQ(client.post("/api/v1/sessions", "{}").status, 201);
  EXPECT_EQ(client.post("/api/v1/sessions", "{}").status, 201);
  const Reply reply = client.post("/api/v1/sessions", "{}");
  EXPECT_EQ(reply.status, 429);
  EXPECT_EQ(reply.header(http::field::content_type), "application/problem+json");
}

TEST(Limits, RateLimitIs429WithRetryAfter) {
  ServerProcess server({"--rate-limit", "2", "--rate-burst", "5"});
  Client client(server.port());
  int limited = 0;
  std::string retry_after;
  for (int i = 0; i < 20; ++i) {
    const Reply reply = client.get("/api/v1/curves");
    if (reply.status == 429) {
      ++limited;
      retry_after = reply.header(http::field::retry_after);
    }
  }
  EXPECT_GT(limited, 0);
  EXPECT_FALSE(retry_after.empty());
  EXPECT_GE(std::stoi(retry_after), 1);
  // Health checks are never limited.
  EXPECT_EQ(client.request(http::verb::get, "/healthz", {}, {}, false).status, 200);
}

TEST(Limits, SlowlorisSocketsAreClosedWhileOthersAreServed) {
  ServerProcess server({"--read-timeout", "1"});
  asio::io_context io;
  std::vector<tcp::socket> slow;
  for (int i = 0; i < 50; ++i) {
    slow.emplace_back(io);
    slow.back().connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), server.port()));
    asio::write(slow.back(),
                asio::buffer(std::string("GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: ")));
  }
  Client client(server.port());
  for (int i = 0; i < 20; ++i) EXPECT_EQ(client.get("/api/v1/curves").status, 200);
  // Each slow socket is closed by the server once its read timeout passes.
  int closed = 0;
  for (auto& socket : slow) {
    char byte;
    beast::error_code ec;
    socket.read_some(asio::buffer(&byte, 1), ec);  // blocks until the server closes
    closed += ec ? 1 : 0;
  }
  EXPECT_EQ(closed, 50);
}

TEST(Limits, SlowReaderDropsOldFramesThenIsDisconnected) {
  // 2,000,000 steps: at "max" the run outlasts the second the reader takes to be found
  // stuck (400,000 can end within it, and a reader that drains the rest is not stuck).
  ServerProcess server(
      {"--ws-queue", "4", "--ws-stuck-timeout", "1", "--max-session-steps", "2000000"});
  Client client(server.port());
  const std::string id =
      client.post("/api/v1/sessions", R"({"duration": 2000, "dt": 0.001})").json_body()["id"];
  StreamClient stream(server.port(), "/api/v1/sessions/" + id + "/stream?token=" + kToken);
  // A small receive buffer, not one the kernel grows to tens of MB: the socket fills within a
  // fraction of a second of not reading.
  beast::get_lowest_layer(stream.ws())
      .socket()
      .set_option(asio::socket_base::receive_buffer_size(65536));
  ASSERT_EQ(stream.read()["type"], "hello");
  ASSERT_EQ(client.post("/api/v1/sessions/" + id + "/start", R"({"rate": "max"})").status, 200);
  // Not reading: the socket buffers fill, the queue reaches its cap and frames drop.
  const auto dropped = [&] {
    const std::string text = client.get("/metrics").body;
    const std::size_t at = text.find("\nddrive_frames_dropped_total ");
    return at == std::string::npos ? 0L : std::stol(text.substr(at + 29));
  };
  EXPECT_TRUE(eventually([&] { return dropped() > 0; }));
  // Still not reading until the server lets the reader go (its client count back to 0): a
  // session at rate "max" goes at its recording's pace, in bursts that the queue drains
  // between until the socket buffers are full, and a reader that drains is not stuck.
  const auto clients = [&] {
    const std::string text = client.get("/metrics").body;
    const std::size_t at = text.find("\nddrive_websocket_clients ");
    return at == std::string::npos ? -1L : std::stol(text.substr(at + 26));
  };
  EXPECT_TRUE(eventually([&] { return clients() == 0; }));
  // Then the server gives up on the reader: reading what was sent ends in an error.
  beast::error_code ec;
  long frames = 0;
  long last_step = -1;
  bool gap = false;
  while (!ec) {
    beast::flat_buffer buffer;
    stream.ws().read(buffer, ec);
    if (ec) break;
    const json message = json::parse(beast::buffers_to_string(buffer.data()));
    if (message["type"] != "frame") continue;
    const long step = message["frame"]["step"];
    gap = gap || step != last_step + 1;  // the client sees the gap by the step index
    last_step = step;
    ++frames;
  }
  EXPECT_TRUE(ec);
  EXPECT_GT(frames, 0);
  EXPECT_TRUE(gap);
}

TEST(Limits, AFleetClientThatStallsSeesTheDroppedSummariesAsAGapInTheTicks) {
  // 400 sessions: a full summary of some 250 KB, so that the socket's buffers (64 KB to read,
  // what the kernel gives the server to send) fill within seconds of not reading, then the
  // queue's 4, then the oldest summaries drop. The stuck timeout is long enough for a reader
  // that comes back not to be let go.
  ServerProcess server({"--ws-queue", "4", "--ws-stuck-timeout", "60", "--max-sessions", "400"});
  Client client(server.port());
  for (int i = 0; i < 400; ++i) ASSERT_EQ(client.post("/api/v1/sessions", "{}").status, 201);
  const auto dropped = [&] {
    const std::string text = client.get("/metrics").body;
    const std::size_t at = text.find("\nddrive_frames_dropped_total ");
    return at == std::string::npos ? 0L : std::stol(text.substr(at + 29));
  };
  ASSERT_EQ(dropped(), 0);
  StreamClient fleet(server.port(), std::string("/api/v1/stream?token=") + kToken);
  beast::get_lowest_layer(fleet.ws())
      .socket()
      .set_option(asio::socket_base::receive_buffer_size(65536));
  const auto tick_of = [&] {
    const json message = fleet.read();
    EXPECT_EQ(message["type"], "fleet");  // the sessions were created before: no events
    return message["tick"].get<long>();
  };
  long previous = tick_of();     // the first message: the latest tick
  for (int i = 0; i < 3; ++i) {  // reading: consecutive
    const long tick = tick_of();
    EXPECT_EQ(tick, previous + 1);
    previous = tick;
  }
  // Not reading until the server drops a summary for this client, its only stream.
  ASSERT_TRUE(eventually([&] { return dropped() > 0; }));
  // Reading again: first what the buffers held (consecutive), then the queue after the drops:
  // the client counts the gap, tick - previous - 1 summaries. It reads on until 10 in a row
  // came after the last gap (2 s: it keeps up again, nothing more drops), then the count it
  // made is the count the server made (each drop is one summary, one tick).
  long skipped = 0;
  int since_gap = -1;  // -1: no gap yet
  while (since_gap < 10) {
    const long tick = tick_of();
    ASSERT_GT(tick, previous);
    if (tick > previous + 1) {
      skipped += tick - previous - 1;
      since_gap = 0;
    } else if (since_gap >= 0) {
      ++since_gap;
    }
    previous = tick;
  }
  EXPECT_GT(skipped, 0);
  EXPECT_EQ(skipped, dropped());
}

TEST(Shutdown, SigtermClosesStreamsAndExitsZero) {
  ServerProcess server;
  Client client(server.port());
  const std::string id = client.post("/api/v1/sessions", R"({"duration": 600})").json_body()["id"];
  ASSERT_EQ(client.post("/api/v1/sessions/" + id + "/start").status, 200);
  StreamClient stream(server.port(), "/api/v1/sessions/" + id + "/stream?token=" + kToken);
  StreamClient fleet(server.port(), std::string("/api/v1/stream?token=") + kToken);
  ASSERT_EQ(stream.read()["type"], "hello");
  ASSERT_EQ(fleet.read()["type"], "fleet");
  std::thread terminate([&] { EXPECT_EQ(server.terminate(), 0); });
  for (auto* client_stream : {&stream, &fleet}) {
    beast::error_code ec;
    while (!ec) {
      beast::flat_buffer buffer;
      client_stream->ws().read(buffer, ec);
    }
    EXPECT_EQ(ec, websocket::error::closed);
    EXPECT_EQ(client_stream->ws().reason().code, websocket::close_code::going_away);
  }
  terminate.join();
}

TEST(Tls, HttpsAndWssWithASelfSignedCertificate) {
  TempDir dir;
  const std::string cert = (dir.path() / "cert.pem").string();
  const std::string key = (dir.path() / "key.pem").string();
  const std::string command =
      "openssl req -x509 -newkey rsa:2048 -nodes -days 1 -subj /CN=127.0.0.1 -keyout " + key +
      " -out " + cert + " >/dev/null 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0);
  ServerProcess server({"--tls-cert", cert, "--tls-key", key});
  EXPECT_NE(server.startup_line().find("https://"), std::string::npos);

  asio::io_context io;
  asio::ssl::context tls(asio::ssl::context::tls_client);
  tls.load_verify_file(cert);
  tls.set_verify_mode(asio::ssl::verify_peer);
  beast::ssl_stream<beast::tcp_stream> stream(io, tls);
  beast::get_lowest_layer(stream).connect(
      tcp::endpoint(asio::ip::make_address("127.0.0.1"), server.port()));
  stream.handshake(asio::ssl::stream_base::client);
  http::request<http::string_body> request{http::verb::get, "/api/v1/curves", 11};
  request.set(http::field::host, "127.0.0.1:" + std::to_string(server.port()));
  request.set(http::field::authorization, std::string("Bearer ") + kToken);
  http::write(stream, request);
  beast::flat_buffer buffer;
  http::response<http::string_body> response;
  http::read(stream, buffer, response);
  EXPECT_EQ(response.result_int(), 200U);

  websocket::stream<beast::ssl_stream<beast::tcp_stream>> ws(io, tls);
  beast::get_lowest_layer(ws).connect(
      tcp::endpoint(asio::ip::make_address("127.0.0.1"), server.port()));
  ws.next_layer().handshake(asio::ssl::stream_base::client);
  ws.handshake("127.0.0.1:" + std::to_string(server.port()),
               std::string("/api/v1/stream?token=") + kToken);
  beast::flat_buffer message;
  ws.read(message);
  EXPECT_EQ(json::parse(beast::buffers_to_string(message.data()))["type"], "fleet");
  ws.close(websocket::close_code::normal);
}

}  // namespace
}  // namespace ddrive::testing
