// The recorded frames of a session's run, in a few blocks that never move.
//
// The first block is sized for the whole run when it starts, so a step writes its frame into
// memory reserved before it: no allocation per step and no copy of the history, ever. A
// std::vector copies the whole history when it doubles, and the sessions started together
// all double at the same step (a lateness spike at step 512); a std::deque allocates a
// 512-byte block every second frame, which grew the allocator's heap page by page (the
// profile at 2,000 sessions: malloc, sysmalloc and page faults under the deque's push, 2-3 %
// of the server's samples). A run that outlasts its reservation (a path tracker that holds
// at a turn) takes further blocks, each a quarter of what was recorded so far.
#pragma once

#include <cstddef>
#include <iterator>
#include <vector>

#include "ddrive/core/frame.h"

namespace ddrive::server {

class FrameHistory {
 public:
  class const_iterator {
   public:
    using iterator_category = std::forward_iterator_tag;
    using value_type = Frame;
    using difference_type = std::ptrdiff_t;
    using pointer = const Frame*;
    using reference = const Frame&;

    const_iterator() = default;
    reference operator*() const { return (*blocks_)[block_][index_]; }
    pointer operator->() const { return &**this; }
    const_iterator& operator++() {
      if (++index_ == (*blocks_)[block_].size()) {
        index_ = 0;
        ++block_;
        skip_empty();
      }
      return *this;
    }
    const_iterator operator++(int) {
      const_iterator before = *this;
      ++*this;
      return before;
    }
    bool operator==(const const_iterator& other) const {
      return block_ == other.block_ && index_ == other.index_;
    }

   private:
    friend class FrameHistory;
    const_iterator(const std::vector<std::vector<Frame>>* blocks, std::size_t block)
        : blocks_(blocks), block_(block) {
      skip_empty();
    }
    void skip_empty() {
      while (block_ < blocks_->size() && (*blocks_)[block_].empty()) ++block_;
    }

    const std::vector<std::vector<Frame>>* blocks_ = nullptr;
    std::size_t block_ = 0;
    std::size_t index_ = 0;
  };

  // Room for `frames` more frames without an allocation at any step.
  void reserve(std::size_t frames);
  void push_back(const Frame& frame);
  // Frees every block.
  void clear();

  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  // Not empty().
  const Frame& back() const { return blocks_[current_].back(); }
  // Frames [from, to), with from <= to <= size().
  std::vector<Frame> copy(std::size_t from, std::size_t to) const;

  const_iterator begin() const { return {&blocks_, 0}; }
  const_iterator end() const { return {&blocks_, blocks_.size()}; }

 private:
  static constexpr std::size_t kMinBlock = 256;  // [frames], beyond the reservation

  // Blocks before current_ are full, those after it empty: push_back writes to current_.
  std::vector<std::vector<Frame>> blocks_;
  std::size_t current_ = 0;
  std::size_t size_ = 0;
};

}  // namespace ddrive::server
