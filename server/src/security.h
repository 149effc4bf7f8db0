// Checks against DNS rebinding and cross-site WebSocket hijacking, and the token generator.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace ddrive::server {

// 128 bits from the operating system's CSPRNG (getrandom), as 32 hex digits.
std::string generate_token();

class HostPolicy {
 public:
  // `bind` is the listening address; `port` the actual port; `hosts` extra names allowed.
  HostPolicy(std::string bind, std::uint16_t port, std::vector<std::string> hosts,
             std::vector<std::string> origins);

  // Whether a Host header names this server: the bind address (any IP literal when bound to
  // all interfaces), "localhost" for a loopback bind, or a configured name; with this port
  // or none.
  bool host_allowed(std::string_view host) const;
  // Whether a WebSocket upgrade's Origin is this server (same allowed host) or a configured
  // origin. No Origin (a non-browser client) is allowed.
  bool origin_allowed(std::string_view origin) const;
  // Whether CORS headers may name this origin (configured origins only).
  bool cors_allowed(std::string_view origin) const;

 private:
  bool name_allowed(std::string_view name) const;

  std::string bind_;
  std::uint16_t port_;
  std::vector<std::string> hosts_;
  std::vector<std::string> origins_;
  bool any_address_;
  bool loopback_;
};

}  // namespace ddrive::server
