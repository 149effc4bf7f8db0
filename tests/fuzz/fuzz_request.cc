// libFuzzer: whole requests through the route table and the handlers, with a registry that
// keeps state across inputs. Input: a method byte, a target line, then the body. Every
// response must be a valid status, and every error body valid problem JSON.
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string_view>

#include "ddrive/api/router.h"
#include "fake_registry.h"

namespace {

ddrive::api::testing::FakeRegistry& registry() {
  static ddrive::api::testing::FakeRegistry instance;
  return instance;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ddrive::api;
  static const RouteTable routes = RouteTable::standard();
  // Small batch and suite limits keep every input fast (a compare runs its suite inline).
  static Context context{registry(), "fuzz-token", ApiLimits{20000, SuiteLimits{4, 4, 4, 20000}},
                         [] { return std::string(); }};
  if (size < 1) return 0;
  static constexpr Method kMethods[] = {Method::kGet,    Method::kPost, Method::kPatch,
                                        Method::kDelete, Method::kPut,  Method::kHead};
  const std::string_view input(reinterpret_cast<const char*>(data) + 1, size - 1);
  const std::size_t newline = input.find('\n');
  std::string target(input.substr(0, newline));
  // Keep the state small: a full registry would only test the 429 path.
  if (registry().size() >= 6) registry() = ddrive::api::testing::FakeRegistry{};
  registry().max_steps = 20000;
  Request request;
  request.method = kMethods[data[0] % 6];
  set_target(request, target);
  request.body = newline == std::string_view::npos ? std::string_view{} : input.substr(newline + 1);
  request.authorization = (data[0] & 0x80) ? "Bearer fuzz-token" : "";
  request.websocket_upgrade = (data[0] & 0x40) != 0;
  const Dispatch result = routes.dispatch(request, context);
  const int status = result.response.status;
  if (status < 200 || status > 599) __builtin_trap();
  if (status >= 400 && !nlohmann::json::accept(result.response.body)) __builtin_trap();
  if (status < 400 && result.response.content_type == "application/json" &&
      !nlohmann::json::accept(result.response.body)) {
    __builtin_trap();
  }
  return 0;
}
