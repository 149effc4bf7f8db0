// The server's answer to a request, with no socket: Host, CORS, rate limit, dispatch, static
// files and the checks before an upgrade, each as a client would meet it.
#include "request_handler.h"

#include <gtest/gtest.h>

#include <boost/asio/io_context.hpp>

#include "ddrive/api/router.h"

namespace ddrive::server {
namespace {

class RequestHandler : public ::testing::Test {
 protected:
  RequestHandler() : state_(io_, config()) {}

  static ServerConfig config() {
    ServerConfig config;
    config.port = 8080;
    config.token = "t0k3n";
    config.allowed_origins = {"http://tuner.example"};
    config.limits.rate_limit = 1.0;  // [requests/s]
    config.limits.rate_burst = 2.0;  // so the third request at once is refused
    return config;
  }

  HttpAnswer answer(api::Method method, std::string_view target, std::string_view origin = {},
                    bool upgrade = false) {
    IncomingRequest in;
    in.request.method = method;
    api::set_target(in.request, target);
    in.request.authorization = "Bearer t0k3n";
    in.request.websocket_upgrade = upgrade;
    in.host = "127.0.0.1:8080";
    in.origin = origin;
    in.client = "10.0.0.7";
    return handle_request(state_, in);
  }

  static bool has_header(const api::Response& response, std::string_view name,
                         std::string_view value) {
    for (const auto& [n, v] : response.headers) {
      if (n == name && v == value) return true;
    }
    return false;
  }

  boost::asio::io_context io_;
  SharedState state_;
};

TEST_F(RequestHandler, AnApiRouteIsDispatchedWithItsHeaders) {
  const HttpAnswer a = answer(api::Method::kGet, "/api/v1/sessions");
  EXPECT_EQ(a.next, HttpAnswer::Next::kRespond);
  EXPECT_EQ(a.response.status, 200);
  EXPECT_EQ(state_.routes().routes()[static_cast<std::size_t>(a.route)].name, "sessions_list");
  EXPECT_TRUE(has_header(a.response, "Cache-Control", "no-store"));
  EXPECT_FALSE(a.close);
}

TEST_F(RequestHandler, AWrongHostIsRefusedAndTheConnectionCloses) {
  IncomingRequest in;
  in.request.method = api::Method::kGet;
  api::set_target(in.request, "/api/v1/sessions");
  in.host = "attacker.example";  // DNS rebinding
  const HttpAnswer a = handle_request(state_, in);
  EXPECT_EQ(a.response.status, 421);
  EXPECT_TRUE(a.close);
}

TEST_F(RequestHandler, CorsAnswersAllowedOriginsOnly) {
  const HttpAnswer preflight =
      answer(api::Method::kOptions, "/api/v1/sessions", "http://tuner.example");
  EXPECT_EQ(preflight.response.status, 204);
  EXPECT_TRUE(
      has_header(preflight.response, "Access-Control-Allow-Origin", "http://tuner.example"));
  const HttpAnswer other = answer(api::Method::kGet, "/api/v1/sessions", "http://other.example");
  EXPECT_EQ(other.response.status, 200);
  EXPECT_TRUE(other.cors_origin.empty());
  for (const auto& [name, value] : other.response.headers) {
    EXPECT_NE(name, "Access-Control-Allow-Origin");
  }
}

TEST_F(RequestHandler, AClientOverItsRateIsToldWhenToRetry) {
  // A burst of 2: the third request at once is refused; /healthz never is.
  EXPECT_EQ(answer(api::Method::kGet, "/api/v1/sessions").response.status, 200);
  EXPECT_EQ(answer(api::Method::kGet, "/api/v1/sessions").response.status, 200);
  const HttpAnswer refused = answer(api::Method::kGet, "/api/v1/sessions");
  EXPECT_EQ(refused.response.status, 429);
  EXPECT_TRUE(has_header(refused.response, "Retry-After", "1"));
  EXPECT_EQ(answer(api::Method::kGet, "/healthz").response.status, 200);
}

TEST_F(RequestHandler, ABlockingRouteIsLeftToTheWorkers) {
  const HttpAnswer a = answer(api::Method::kPost, "/api/v1/simulate");
  EXPECT_EQ(a.next, HttpAnswer::Next::kRunBlocking);
  EXPECT_EQ(state_.routes().routes()[static_cast<std::size_t>(a.route)].name, "simulate");
}

TEST_F(RequestHandler, AnUpgradeIsCheckedBeforeItIsHandedOff) {
  const HttpAnswer fleet = answer(api::Method::kGet, "/api/v1/stream", {}, true);
  EXPECT_EQ(fleet.next, HttpAnswer::Next::kUpgrade);
  EXPECT_EQ(fleet.session, nullptr);  // the fleet stream
  const HttpAnswer not_a_stream = answer(api::Method::kGet, "/api/v1/sessions", {}, true);
  EXPECT_EQ(not_a_stream.response.status, 404);
  EXPECT_TRUE(not_a_stream.close);
  const HttpAnswer no_session = answer(api::Method::kGet, "/api/v1/sessions/nope/stream", {}, true);
  EXPECT_EQ(no_session.response.status, 404);
  const HttpAnswer foreign =
      answer(api::Method::kGet, "/api/v1/stream", "http://other.example", true);
  EXPECT_EQ(foreign.response.status, 403);
}

TEST_F(RequestHandler, WithoutAWebDirectoryAPageIsA404) {
  EXPECT_EQ(answer(api::Method::kGet, "/index.html").response.status, 404);
}

TEST_F(RequestHandler, TheFoxgloveUpgradeTakesTheTokenTheOriginRulesAndTheSubprotocol) {
  const auto foxglove = [this](std::string_view target, std::string_view protocols,
                               std::string_view origin = {}, bool upgrade = true) {
    IncomingRequest in;
    in.request.method = api::Method::kGet;
    api::set_target(in.request, target);
    in.request.websocket_upgrade = upgrade;
    in.host = "127.0.0.1:8080";
    in.origin = origin;
    in.websocket_protocol = protocols;
    in.client = "10.0.0.7";
    return handle_request(state_, in);
  };
  const HttpAnswer ok = foxglove("/foxglove?token=t0k3n", "foxglove.websocket.v1");
  EXPECT_EQ(ok.next, HttpAnswer::Next::kUpgrade);
  EXPECT_TRUE(ok.foxglove);
  EXPECT_FALSE(ok.session);
  EXPECT_EQ(foxglove("/foxglove", "foxglove.websocket.v1").response.status, 401);
  EXPECT_EQ(foxglove("/foxglove?token=nope", "foxglove.websocket.v1").response.status, 401);
  EXPECT_EQ(foxglove("/foxglove?token=t0k3n", "foxglove.websocket.v1", "http://other.example")
                .response.status,
            403);
  EXPECT_TRUE(
      foxglove("/foxglove?token=t0k3n", "foxglove.websocket.v1", "http://tuner.example").foxglove);
  const HttpAnswer no_protocol = foxglove("/foxglove?token=t0k3n", "");
  EXPECT_EQ(no_protocol.response.status, 400);
  EXPECT_TRUE(no_protocol.close);
  const HttpAnswer plain = foxglove("/foxglove?token=t0k3n", "", {}, false);
  EXPECT_EQ(plain.response.status, 426);
  EXPECT_TRUE(has_header(plain.response, "Upgrade", "websocket"));
}

}  // namespace
}  // namespace ddrive::server
