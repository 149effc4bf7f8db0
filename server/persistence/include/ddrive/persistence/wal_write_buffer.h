// A SQLite VFS that gathers a connection's writes to its WAL into large writes.
//
// SQLite writes a WAL frame as two calls, its 24-byte header and then its page, each a pwrite
// of its own: the recording's batches made about 3,800 pwrites a second at 2,000 runs, each a
// syscall with ext4's per-call work, 0.19 of the writer's CPU (RecordPaced, perf). This VFS
// wraps the default one ("unix") and, for WAL files only, keeps consecutive writes in a buffer
// of kWalWriteBufferBytes that goes to the file as one pwrite when
//   - a write does not continue it, or would pass its size;
//   - the file is read, synced, truncated, sized, closed or given a file control;
//   - the connection publishes frames to readers (xShmBarrier or xShmLock on its database
//     file, which SQLite calls as it writes the WAL index's header at each commit, whatever
//     the synchronous mode).
// So the file's bytes are the unbuffered writes' bytes, in their order, before anything reads
// them: its own connection (a read, a checkpoint), another connection (only frames committed,
// which the index's header names after the barrier), a sync. A write that fails in a buffer's
// pwrite fails the call that flushed it, a sync or a commit, with the write's error code: the
// transaction then fails as it would have at the write (SQLITE_FULL for a full disk).
// Every other file, and every other method, goes to the default VFS untouched.
#pragma once

#include <cstddef>
#include <cstdint>

namespace ddrive::persistence {

// [B] a WAL file's buffer (allocated on its first write, freed at its close): 14 frames of 8 KiB
// pages. The default VFS writes at most 128 KiB - 1 a call (its seekAndWrite keeps the size's
// low 17 bits: SQLite itself never writes more than a 64 KiB page at once).
inline constexpr std::size_t kWalWriteBufferBytes = std::size_t{120} << 10;

// The VFS's name for sqlite3_open_v2, registered (not as the default) on the first call.
// Thread-safe. @throws std::runtime_error when SQLite has no default VFS to wrap.
const char* wal_write_buffer_vfs();

// What the VFS has done since the process started, over every connection (tests).
struct WalWriteCounts {
  std::uint64_t writes = 0;   // xWrite calls on WAL files
  std::uint64_t pwrites = 0;  // writes those became on the file
};
WalWriteCounts wal_write_counts();

}  // namespace ddrive::persistence
