#include "security.h"

#include <sys/random.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <stdexcept>

namespace ddrive::server {
namespace {

std::string lower(std::string_view text) {
  std::string out(text);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

bool is_ip_literal(std::string_view name) {
  if (name.size() >= 2 && name.front() == '[' && name.back() == ']') return true;  // IPv6
  return !name.empty() && std::all_of(name.begin(), name.end(),
                                      [](char c) { return (c >= '0' && c <= '9') || c == '.'; });
}

// Splits "name:port" (or "[v6]:port"); port 0 when absent, -1 when malformed.
std::pair<std::string_view, long> split_host(std::string_view host) {
  std::size_t colon = std::string_view::npos;
  if (!host.empty() && host.front() == '[') {
    const std::size_t close = host.find(']');
    if (close == std::string_view::npos) return {host, -1};
    if (close + 1 < host.size()) {
      if (host[close + 1] != ':') return {host, -1};
      colon = close + 1;
    }
  } else {
    colon = host.rfind(':');
  }
  if (colon == std::string_view::npos) return {host, 0};
  const std::string_view digits = host.substr(colon + 1);
  if (digits.empty() || digits.size() > 5) return {host, -1};
  long port = 0;
  for (char c : digits) {
    if (c < '0' || c > '9') return {host, -1};
    port = port * 10 + (c - '0');
  }
  return {host.substr(0, colon), port};
}

}  // namespace

std::string generate_token() {
  std::array<unsigned char, 16> bytes{};
  std::size_t filled = 0;
  while (filled < bytes.size()) {
    const ssize_t n = getrandom(bytes.data() + filled, bytes.size() - filled, 0);
    if (n < 0) throw std::runtime_error("getrandom failed");
    filled += static_cast<std::size_t>(n);
  }
  static constexpr char kHex[] = "0123456789abcdef";
  std::string token;
  for (unsigned char b : bytes) {
    token += kHex[b >> 4];
    token += kHex[b & 15];
  }
  return token;
}

HostPolicy::HostPolicy(std::string bind, std::uint16_t port, std::vector<std::string> hosts,
                       std::vector<std::string> origins)
    : bind_(lower(bind)), port_(port), origins_(std::move(origins)) {
  for (const auto& host : hosts) hosts_.push_back(lower(host));
  any_address_ = bind_ == "0.0.0.0" || bind_ == "::" || bind_.empty();
  loopback_ = bind_.starts_with("127.") || bind_ == "::1" || bind_ == "localhost";
}

bool HostPolicy::name_allowed(std::string_view name) const {
  const std::string host = lower(name);
  if (std::find(hosts_.begin(), hosts_.end(), host) != hosts_.end()) return true;
  if (any_address_) return is_ip_literal(host) || host == "localhost";
  if (host == bind_ || host == "[" + bind_ + "]") return true;
  return loopback_ && (host == "localhost" || host == "127.0.0.1" || host == "[::1]");
}

bool HostPolicy::host_allowed(std::string_view host) const {
  const auto [name, port] = split_host(host);
  if (port < 0 || name.empty()) return false;
  if (port != 0 && port != port_) return false;
  return name_allowed(name);
}

bool HostPolicy::origin_allowed(std::string_view origin) const {
  if (origin.empty()) return true;
  if (cors_allowed(origin)) return true;
  std::string_view rest = origin;
  if (rest.starts_with("http://")) {
    rest.remove_prefix(7);
  } else if (rest.starts_with("https://")) {
    rest.remove_prefix(8);
  } else {
    return false;  // "null" and other schemes
  }
  if (rest.ends_with('/')) rest.remove_suffix(1);
  return rest.find('/') == std::string_view::npos && host_allowed(rest);
}

bool HostPolicy::cors_allowed(std::string_view origin) const {
  return std::find(origins_.begin(), origins_.end(), origin) != origins_.end();
}

}  // namespace ddrive::server
