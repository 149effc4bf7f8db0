#include "ddrive/persistence/frame_columns.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cstring>
#include <stdexcept>

namespace ddrive::persistence {
namespace {

// A field added to Frame changes its size: it must get words here (and the words' count,
// with a new codec value in store.cc for the new layout) before the build passes, or the
// record would lose it. 368 B on x86-64 (g++ and clang alike).
static_assert(sizeof(Frame) == 368,
              "Frame changed: give its new fields words in frame_columns.cc and a new codec");

using Words = std::array<std::uint64_t, kFrameColumnWords>;

constexpr std::uint64_t kHasTruePose = 1;
constexpr std::uint64_t kHasMpc = 2;
constexpr std::uint64_t kHasTwin = 4;
constexpr std::uint64_t kMpcFallback = 8;
constexpr std::size_t kHeaderBytes = 8;

std::uint64_t bits(double value) { return std::bit_cast<std::uint64_t>(value); }
double real(std::uint64_t word) { return std::bit_cast<double>(word); }
std::uint64_t integer(long value) { return static_cast<std::uint64_t>(value); }
long signed_integer(std::uint64_t word) { return static_cast<long>(word); }
int int32(std::uint64_t word) { return static_cast<int>(static_cast<std::int64_t>(word)); }

Words to_words(const Frame& f, std::int64_t step) {
  Words w{};
  std::size_t i = 0;
  w[i++] = integer(f.step - step);
  for (double value : {f.t, f.x, f.y, f.theta, f.x_ref, f.y_ref, f.theta_ref, f.error, f.v, f.omega,
                       f.omega_left, f.omega_right}) {
    w[i++] = bits(value);
  }
  w[i++] = integer(f.cmd_left);
  w[i++] = integer(f.cmd_right);
  w[i++] = f.saturated ? 1 : 0;
  w[i++] = integer(f.waypoint);
  for (int k = 0; k < 6; ++k) w[i++] = bits(f.k(k / 3, k % 3));
  for (double value : {f.spectral_radius, f.measured_left, f.measured_right, f.tau}) {
    w[i++] = bits(value);
  }
  std::uint64_t& flags = w[i++];
  if (f.true_pose) {
    flags |= kHasTruePose;
    w[i] = bits(f.true_pose->x);
    w[i + 1] = bits(f.true_pose->y);
    w[i + 2] = bits(f.true_pose->theta);
  }
  i += 3;
  if (f.mpc) {
    flags |= kHasMpc | (f.mpc->fallback ? kMpcFallback : 0);
    w[i] = integer(f.mpc->iterations);
    w[i + 1] = integer(f.mpc->path_points);
    for (std::size_t p = 0; p < Frame::Mpc::kMaxPathPoints; ++p) {
      const std::uint64_t x = std::bit_cast<std::uint32_t>(f.mpc->path[p][0]);
      const std::uint64_t y = std::bit_cast<std::uint32_t>(f.mpc->path[p][1]);
      w[i + 2 + p] = x | (y << 32);
    }
  }
  i += 2 + Frame::Mpc::kMaxPathPoints;
  if (f.twin) {
    flags |= kHasTwin;
    w[i] = bits(f.twin->pose.x);
    w[i + 1] = bits(f.twin->pose.y);
    w[i + 2] = bits(f.twin->pose.theta);
    w[i + 3] = bits(f.twin->error);
  }
  return w;
}

Frame from_words(const Words& w, std::int64_t step) {
  Frame f;
  std::size_t i = 0;
  f.step = signed_integer(w[i++]) + static_cast<long>(step);
  for (double* value : {&f.t, &f.x, &f.y, &f.theta, &f.x_ref, &f.y_ref, &f.theta_ref, &f.error,
                        &f.v, &f.omega, &f.omega_left, &f.omega_right}) {
    *value = real(w[i++]);
  }
  f.cmd_left = int32(w[i++]);
  f.cmd_right = int32(w[i++]);
  f.saturated = w[i++] != 0;
  f.waypoint = int32(w[i++]);
  for (int k = 0; k < 6; ++k) f.k(k / 3, k % 3) = real(w[i++]);
  for (double* value : {&f.spectral_radius, &f.measured_left, &f.measured_right, &f.tau}) {
    *value = real(w[i++]);
  }
  const std::uint64_t flags = w[i++];
  if (flags & kHasTruePose) f.true_pose = Pose{real(w[i]), real(w[i + 1]), real(w[i + 2])};
  i += 3;
  if (flags & kHasMpc) {
    Frame::Mpc& mpc = f.mpc.emplace();
    mpc.fallback = (flags & kMpcFallback) != 0;
    mpc.iterations = int32(w[i]);
    mpc.path_points = int32(w[i + 1]);
    for (std::size_t p = 0; p < Frame::Mpc::kMaxPathPoints; ++p) {
      const std::uint64_t xy = w[i + 2 + p];
      mpc.path[p][0] = std::bit_cast<float>(static_cast<std::uint32_t>(xy));
      mpc.path[p][1] = std::bit_cast<float>(static_cast<std::uint32_t>(xy >> 32));
    }
  }
  i += 2 + Frame::Mpc::kMaxPathPoints;
  if (flags & kHasTwin) {
    Frame::Twin& twin = f.twin.emplace();
    twin.pose = Pose{real(w[i]), real(w[i + 1]), real(w[i + 2])};
    twin.error = real(w[i + 3]);
  }
  return f;
}

void put_u32(char* at, std::uint32_t value) {
  for (int b = 0; b < 4; ++b) at[b] = static_cast<char>((value >> (8 * b)) & 0xff);
}
std::uint32_t get_u32(const char* at) {
  std::uint32_t value = 0;
  for (int b = 0; b < 4; ++b) {
    value |= static_cast<std::uint32_t>(static_cast<unsigned char>(at[b])) << (8 * b);
  }
  return value;
}

// The 8 x 8 bytes of `rows` transposed in place: byte b of rows[j] becomes byte j of
// rows[b]. Three rounds of swapping the off-diagonal blocks (4 x 4, 2 x 2, 1 x 1), each a few
// masks and shifts on whole words.
void transpose_bytes(std::array<std::uint64_t, 8>& rows) {
  for (std::size_t j = 0; j < 4; ++j) {
    const std::uint64_t a = rows[j];
    const std::uint64_t c = rows[j + 4];
    rows[j] = (a & 0x00000000ffffffffULL) | (c << 32);
    rows[j + 4] = (c & 0xffffffff00000000ULL) | (a >> 32);
  }
  for (const std::size_t j : {std::size_t{0}, std::size_t{1}, std::size_t{4}, std::size_t{5}}) {
    const std::uint64_t a = rows[j];
    const std::uint64_t c = rows[j + 2];
    rows[j] = (a & 0x0000ffff0000ffffULL) | ((c << 16) & 0xffff0000ffff0000ULL);
    rows[j + 2] = ((a >> 16) & 0x0000ffff0000ffffULL) | (c & 0xffff0000ffff0000ULL);
  }
  for (const std::size_t j : {std::size_t{0}, std::size_t{2}, std::size_t{4}, std::size_t{6}}) {
    const std::uint64_t a = rows[j];
    const std::uint64_t c = rows[j + 1];
    rows[j] = (a & 0x00ff00ff00ff00ffULL) | ((c << 8) & 0xff00ff00ff00ff00ULL);
    rows[j + 1] = ((a >> 8) & 0x00ff00ff00ff00ffULL) | (c & 0xff00ff00ff00ff00ULL);
  }
}

}  // namespace

void encode_frame_columns(std::span<const Frame> frames, std::int64_t first_step,
                          std::string& out) {
  const std::size_t n = frames.size();
  // Every byte is written below: a buffer reused from a larger chunk is only shortened.
  out.resize(kHeaderBytes + 8 * kFrameColumnWords * n);
  char* header = out.data();
  put_u32(header, static_cast<std::uint32_t>(n));
  put_u32(header + 4, static_cast<std::uint32_t>(kFrameColumnWords));
  char* planes = header + kHeaderBytes;
  // Eight frames at a time: their deltas of word w, transposed, are 8 bytes of each of w's 8
  // planes, stored as one word each (the planes' bytes are the frames' order, and x86-64 and
  // every target of this build store a word lowest byte first). Byte by byte, a frame was 360
  // stores into as many planes.
  static_assert(std::endian::native == std::endian::little,
                "the planes are stored a word at a time, lowest byte first");
  std::array<std::array<std::uint64_t, 8>, kFrameColumnWords> block{};
  Words previous{};
  for (std::size_t base = 0; base < n; base += 8) {
    const std::size_t m = std::min<std::size_t>(8, n - base);
    for (std::size_t j = 0; j < m; ++j) {
      const Words words =
          to_words(frames[base + j], first_step + static_cast<std::int64_t>(base + j));
      for (std::size_t w = 0; w < kFrameColumnWords; ++w) block[w][j] = words[w] ^ previous[w];
      previous = words;
    }
    // A last block of m < 8 frames is transposed whole too, and only its planes' first m bytes
    // are stored (the words of frames m to 7 are the block before's, never stored): byte by
    // byte it was a third of the encoding for chunks of 12 or 13 frames.
    for (std::size_t w = 0; w < kFrameColumnWords; ++w) {
      char* column = planes + 8 * w * n + base;
      transpose_bytes(block[w]);
      for (std::size_t b = 0; b < 8; ++b) std::memcpy(column + b * n, &block[w][b], m);
    }
  }
}

void decode_frame_columns(std::string_view columns, std::int64_t first_step,
                          std::vector<Frame>& out) {
  out.clear();
  if (columns.size() < kHeaderBytes) throw std::runtime_error("a chunk of frame columns is cut");
  const std::size_t n = get_u32(columns.data());
  if (get_u32(columns.data() + 4) != kFrameColumnWords ||
      columns.size() != kHeaderBytes + 8 * kFrameColumnWords * n) {
    throw std::runtime_error("a chunk of frame columns is not of this build's layout");
  }
  out.reserve(n);
  const auto* planes = reinterpret_cast<const unsigned char*>(columns.data() + kHeaderBytes);
  Words words{};
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t w = 0; w < kFrameColumnWords; ++w) {
      const unsigned char* column = planes + 8 * w * n + i;
      std::uint64_t delta = 0;
      for (std::size_t b = 0; b < 8; ++b) delta |= std::uint64_t{column[b * n]} << (8 * b);
      words[w] ^= delta;
    }
    out.push_back(from_words(words, first_step + static_cast<std::int64_t>(i)));
  }
}

}  // namespace ddrive::persistence
