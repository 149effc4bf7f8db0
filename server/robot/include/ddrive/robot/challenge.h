// The robot bridge's challenge and its answer (api/robot-protocol.md, "Authentication"):
//
//   server -> robot  CHALLENGE <nonce>                        128 random bits, hex
//   robot -> server  HELLO <id> <ticks> [<r> <b>] AUTH <hmac>
//   hmac = lower-case hex of HMAC-SHA256(key, nonce + " " + id)
//
// where the key is the bytes its hex digits spell (32 for the keys enrollment creates). Shared
// by the server, which checks answers, and the emulated robot, which gives them; OpenSSL's
// HMAC and CSPRNG underneath.
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace ddrive::robot {

inline constexpr std::size_t kNonceBytes = 16;   // [bytes], 128 bits
inline constexpr std::size_t kKeyBytes = 32;     // [bytes], 256 bits: what enrollment creates
inline constexpr std::size_t kMinKeyBytes = 16;  // [bytes], 128 bits: the shortest key accepted

using Bytes = std::vector<unsigned char>;

// `bytes` bytes from OpenSSL's CSPRNG, as lower-case hex.
// @throws std::runtime_error when the generator fails.
std::string random_hex(std::size_t bytes);

// Hex digits (either case, an even count) as bytes; nothing for anything else.
std::optional<Bytes> decode_hex(std::string_view hex);
std::string encode_hex(std::span<const unsigned char> bytes);

// A key given as text: hex of at least kMinKeyBytes bytes; nothing otherwise.
std::optional<Bytes> decode_key(std::string_view hex);

// What is signed: nonce + " " + robot_id.
std::string challenge_message(std::string_view nonce, std::string_view robot_id);

// The answer a robot holding `key` gives to `nonce`: 64 lower-case hex digits.
std::string challenge_answer(std::span<const unsigned char> key, std::string_view nonce,
                             std::string_view robot_id);

// Whether `answer` is the right one. Its running time does not depend on where a wrong answer
// differs (OpenSSL's CRYPTO_memcmp over the 32 bytes). Never throws.
bool answer_matches(std::span<const unsigned char> key, std::string_view nonce,
                    std::string_view robot_id, std::string_view answer) noexcept;

}  // namespace ddrive::robot
