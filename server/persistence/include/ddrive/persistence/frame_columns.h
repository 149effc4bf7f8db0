// A chunk of recorded frames as columns (run_chunks codec 2): what the recorder stores of a
// run, and what the readers turn back into the frames' JSON.
//
// A frame is kFrameColumnWords 64-bit words in a fixed order (every field of Frame, the
// absent optional parts as zeros and a flag word saying which are present; a double as its
// bits). The chunk holds them column by column: word w of frame i XOR word w of frame i - 1
// (frame -1 is zeros), each column split into its 8 byte planes, lowest byte first. Successive
// frames differ in few bits (a gain that holds, the commands' integers, a pose's sign and
// exponent), so most planes are runs of zeros that zstd codes in a few bytes and at memory
// speed, where the frames' JSON text made it code every key and digit. What is left is the
// low digits of the doubles that change, which no lossless code removes (a line through the
// last two frames as the prediction saved 6 % of the bytes for more CPU than it saved).
//
// The round trip is exact: decode_frame_columns(encode_frame_columns(frames)) gives frames
// whose every field has the same bits, so api::append_frame_json() writes the same text of
// them as it did of the frames the session recorded.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "ddrive/core/frame.h"

namespace ddrive::persistence {

// Words a frame takes in a chunk's columns.
inline constexpr std::size_t kFrameColumnWords = 45;

// `frames` (steps first_step, first_step + 1, ...) as columns, replacing the contents of `out`
// (its capacity reused): a header of
// the frame count and kFrameColumnWords (4 bytes each, little-endian), then the byte planes,
// 8 * kFrameColumnWords * frames.size() bytes. The step is stored as its difference to
// first_step + i (zero when the frames are the steps they are recorded as).
void encode_frame_columns(std::span<const Frame> frames, std::int64_t first_step, std::string& out);

// The frames of `columns` (as encode_frame_columns wrote them with `first_step`), replacing
// the contents of `out` (its capacity reused).
// @throws std::runtime_error when `columns` is not a whole chunk of this layout.
void decode_frame_columns(std::string_view columns, std::int64_t first_step,
                          std::vector<Frame>& out);

}  // namespace ddrive::persistence
