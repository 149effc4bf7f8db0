#include "ddrive/robot/challenge.h"

#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/hmac.h>
#include <openssl/rand.h>

#include <array>
#include <stdexcept>

namespace ddrive::robot {
namespace {

constexpr std::size_t kAnswerBytes = 32;  // SHA-256

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// HMAC-SHA256(key, nonce + " " + robot_id); false when OpenSSL fails.
bool hmac(std::span<const unsigned char> key, std::string_view nonce, std::string_view robot_id,
          std::array<unsigned char, kAnswerBytes>& out) {
  const std::string message = challenge_message(nonce, robot_id);
  unsigned int length = 0;
  const unsigned char* digest = HMAC(EVP_sha256(), key.data(), static_cast<int>(key.size()),
                                     reinterpret_cast<const unsigned char*>(message.data()),
                                     message.size(), out.data(), &length);
  return digest != nullptr && length == out.size();
}

}  // namespace

std::string random_hex(std::size_t bytes) {
  Bytes buffer(bytes);
  if (RAND_bytes(buffer.data(), static_cast<int>(buffer.size())) != 1) {
    throw std::runtime_error("the random generator failed");
  }
  return encode_hex(buffer);
}

std::optional<Bytes> decode_hex(std::string_view hex) {
  if (hex.size() % 2 != 0) return std::nullopt;
  Bytes out;
  out.reserve(hex.size() / 2);
  for (std::size_t i = 0; i < hex.size(); i += 2) {
    const int high = hex_value(hex[i]);
    const int low = hex_value(hex[i + 1]);
    if (high < 0 || low < 0) return std::nullopt;
    out.push_back(static_cast<unsigned char>(high * 16 + low));
  }
  return out;
}

std::string encode_hex(std::span<const unsigned char> bytes) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  out.reserve(bytes.size() * 2);
  for (const unsigned char b : bytes) {
    out.push_back(kHex[b >> 4]);
    out.push_back(kHex[b & 15]);
  }
  return out;
}

std::optional<Bytes> decode_key(std::string_view hex) {
  auto key = decode_hex(hex);
  if (!key || key->size() < kMinKeyBytes) return std::nullopt;
  return key;
}

std::string challenge_message(std::string_view nonce, std::string_view robot_id) {
  std::string message;
  message.reserve(nonce.size() + 1 + robot_id.size());
  message.append(nonce);
  message.push_back(' ');
  message.append(robot_id);
  return message;
}

std::string challenge_answer(std::span<const unsigned char> key, std::string_view nonce,
                             std::string_view robot_id) {
  std::array<unsigned char, kAnswerBytes> digest{};
  if (!hmac(key, nonce, robot_id, digest)) throw std::runtime_error("HMAC-SHA256 failed");
  return encode_hex(digest);
}

bool answer_matches(std::span<const unsigned char> key, std::string_view nonce,
                    std::string_view robot_id, std::string_view answer) noexcept {
  try {
    const auto given = decode_hex(answer);
    std::array<unsigned char, kAnswerBytes> expected{};
    if (!hmac(key, nonce, robot_id, expected)) return false;
    // The length is public (64 digits, checked by the parser); the content is compared in
    // constant time.
    if (!given || given->size() != expected.size()) return false;
    return CRYPTO_memcmp(given->data(), expected.data(), expected.size()) == 0;
  } catch (...) {  // allocation failure: no answer is right
    return false;
  }
}

}  // namespace ddrive::robot
