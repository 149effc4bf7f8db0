// Stream messages whose strings and shared counts are recycled per thread.
//
// Every step makes a frame message (480-770 characters) that the session keeps as its latest
// frame and each stream client's write queue shares, and lets the step before's go: with
// make_shared, a malloc and a free of the string's buffer and of the shared block per frame,
// on memory last touched a period ago. Here the last owner to let a message go gives its
// string (capacity kept) and its count's block back to the pools of the thread it runs on,
// and the next message made on that thread takes both: a step that lets its last frame go
// before making the next one gets that frame's own string back.
#pragma once

#include <cstddef>
#include <memory>
#include <string>

namespace ddrive::server {

// An empty string with room for at least `capacity` characters, owned by the returned
// pointer and its copies. Thread-safe: each thread has its own pools, and a message let go on
// another thread than the one that made it joins that thread's. Meant for messages of a few
// kilobytes at most: a larger string is freed, not pooled.
std::shared_ptr<std::string> make_message(std::size_t capacity);

}  // namespace ddrive::server
