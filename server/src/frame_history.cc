#include "frame_history.h"

#include <algorithm>

namespace ddrive::server {

void FrameHistory::reserve(std::size_t frames) {
  std::size_t room = 0;
  for (std::size_t i = current_; i < blocks_.size(); ++i) {
    room += blocks_[i].capacity() - blocks_[i].size();
  }
  if (room >= frames) return;
  blocks_.emplace_back().reserve(frames - room);
}

void FrameHistory::push_back(const Frame& frame) {
  while (current_ < blocks_.size() && blocks_[current_].size() == blocks_[current_].capacity()) {
    ++current_;
  }
  if (current_ == blocks_.size()) blocks_.emplace_back().reserve(std::max(kMinBlock, size_ / 4));
  blocks_[current_].push_back(frame);  // within the block's capacity: it never moves
  ++size_;
}

void FrameHistory::clear() {
  blocks_.clear();
  blocks_.shrink_to_fit();
  current_ = 0;
  size_ = 0;
}

std::vector<Frame> FrameHistory::copy(std::size_t from, std::size_t to) const {
  std::vector<Frame> out;
  out.reserve(to - from);
  std::size_t first = 0;  // the index of the block's first frame
  for (const std::vector<Frame>& block : blocks_) {
    const std::size_t last = first + block.size();
    if (last > from && first < to) {
      const std::size_t begin = std::max(from, first) - first;
      const std::size_t end = std::min(to, last) - first;
      out.insert(out.end(), block.begin() + static_cast<std::ptrdiff_t>(begin),
                 block.begin() + static_cast<std::ptrdiff_t>(end));
    }
    first = last;
  }
  return out;
}

}  // namespace ddrive::server
