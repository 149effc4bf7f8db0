// Numbers as text for the frame codecs: the bytes std::to_chars writes, faster.
#pragma once

#include <cstddef>

namespace ddrive::api {

// The longest text write_number can write: "-2.2250738585072014e-308".
constexpr std::size_t kMaxNumberChars = 24;

// Writes `value` at `out` exactly as `std::to_chars(out, end, value)` (the shortest text that
// reads back to the same double, fixed or scientific, whichever is shorter, fixed on a tie)
// and returns the end of what it wrote. `out` must have kMaxNumberChars bytes of room.
// Non-finite values are written as 0 (a frame never holds one; JSON has no text for it).
// The shortest digits come from Dragonbox (fmt, header-only), the layout is written here
// (a frame's row in about 0.7 of the time of std::to_chars per field, ddrive_bench_frame_codec);
// integers of 2^53 and beyond go to std::to_chars itself.
char* write_number(char* out, double value) noexcept;

// `value` in decimal, as std::to_chars(out, end, value). Room: 20 bytes.
char* write_integer(char* out, long value) noexcept;

}  // namespace ddrive::api
