#include "ddrive/api/number_text.h"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace ddrive::api {
namespace {

constexpr char kPairs[] =
    "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
    "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

int digit_count(std::uint64_t value) {
  int count = 1;
  while (value >= 10000) {
    value /= 10000;
    count += 4;
  }
  if (value >= 1000) return count + 3;
  if (value >= 100) return count + 2;
  if (value >= 10) return count + 1;
  return count;
}

// Exactly 8 digits of `value` < 10^8, leading zeros kept: two independent halves, so the
// divisions overlap instead of forming one chain of eight.
void write8(char* out, std::uint32_t value) {
  const std::uint32_t high = value / 10000;
  const std::uint32_t low = value % 10000;
  std::memcpy(out, kPairs + 2 * (high / 100), 2);
  std::memcpy(out + 2, kPairs + 2 * (high % 100), 2);
  std::memcpy(out + 4, kPairs + 2 * (low / 100), 2);
  std::memcpy(out + 6, kPairs + 2 * (low % 100), 2);
}

// The `count` (<= 8) digits of `value` at out[0, count).
void write_short(char* out, std::uint32_t value, int count) {
  char* at = out + count;
  while (value >= 100) {
    at -= 2;
    std::memcpy(at, kPairs + 2 * (value % 100), 2);
    value /= 100;
  }
  if (value >= 10) {
    std::memcpy(at - 2, kPairs + 2 * value, 2);
  } else {
    at[-1] = static_cast<char>('0' + value);
  }
}

// The `count` decimal digits of `value` at out[0, count), in blocks of 8.
void write_digits(char* out, std::uint64_t value, int count) {
  constexpr std::uint64_t kBlock = 100000000;
  if (count <= 8) return write_short(out, static_cast<std::uint32_t>(value), count);
  if (count <= 16) {
    write_short(out, static_cast<std::uint32_t>(value / kBlock), count - 8);
    write8(out + count - 8, static_cast<std::uint32_t>(value % kBlock));
    return;
  }
  const std::uint64_t high = value / kBlock;
  write_short(out, static_cast<std::uint32_t>(high / kBlock), count - 16);
  write8(out + count - 16, static_cast<std::uint32_t>(high % kBlock));
  write8(out + count - 8, static_cast<std::uint32_t>(value % kBlock));
}

}  // namespace

char* write_integer(char* out, long value) noexcept {
  std::uint64_t magnitude = static_cast<std::uint64_t>(value);
  if (value < 0) {
    *out++ = '-';
    magnitude = ~magnitude + 1;  // two's complement: also right for the most negative long
  }
  const int count = digit_count(magnitude);
  write_digits(out, magnitude, count);
  return out + count;
}

char* write_number(char* out, double value) noexcept {
  if (!std::isfinite(value)) value = 0.0;
  if (value == 0.0) {
    if (std::signbit(value)) *out++ = '-';
    *out = '0';
    return out + 1;
  }
  // value = significand x 10^exponent, the significand shortest (no trailing zeros).
  const fmt::detail::dragonbox::decimal_fp<double> decimal =
      fmt::detail::dragonbox::to_decimal(std::fabs(value));
  const std::uint64_t significand = decimal.significand;
  const int exponent = decimal.exponent;
  if (exponent > 0 || (exponent == 0 && significand >= (std::uint64_t{1} << 53))) {
    // Integers past the digits: the standard library writes some of these exactly rather than
    // as the shortest digits padded with zeros; leave them to it.
    return std::to_chars(out, out + kMaxNumberChars, value).ptr;
  }
  if (value < 0) *out++ = '-';
  const int count = digit_count(significand);
  const int point = count + exponent;  // digits before the decimal point (<= 0: none)
  const int scientific_exponent = point - 1;
  const int exponent_magnitude =
      scientific_exponent < 0 ? -scientific_exponent : scientific_exponent;
  const int scientific_length =
      count + (count > 1 ? 1 : 0) + 2 + (exponent_magnitude >= 100 ? 3 : 2);
  // exponent <= 0 here: d.ddd (point inside) or 0.000ddd.
  const int fixed_length = exponent == 0 ? count : point > 0 ? count + 1 : 2 - exponent;
  if (fixed_length <= scientific_length) {
    if (exponent == 0) {
      write_digits(out, significand, count);
      return out + count;
    }
    if (point > 0) {
      // The digits, then the point moved in: ddd.ddd
      write_digits(out + 1, significand, count);
      std::memmove(out, out + 1, static_cast<std::size_t>(point));
      out[point] = '.';
      return out + count + 1;
    }
    out[0] = '0';
    out[1] = '.';
    std::memset(out + 2, '0', static_cast<std::size_t>(-point));
    write_digits(out + 2 - point, significand, count);
    return out + fixed_length;
  }
  // d[.ddd]e[+-]XX[X]
  write_digits(out + 1, significand, count);
  out[0] = out[1];
  char* at = out + 1;
  if (count > 1) {
    *at = '.';
    at += count;
  }
  *at++ = 'e';
  *at++ = scientific_exponent < 0 ? '-' : '+';
  if (exponent_magnitude >= 100) {
    *at++ = static_cast<char>('0' + exponent_magnitude / 100);
    std::memcpy(at, kPairs + 2 * (exponent_magnitude % 100), 2);
  } else {
    std::memcpy(at, kPairs + 2 * exponent_magnitude, 2);
  }
  return at + 2;
}

}  // namespace ddrive::api
