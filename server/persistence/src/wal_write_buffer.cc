// The WAL write-gathering VFS (wal_write_buffer.h): a shim over the default VFS in SQLite's
// documented way (sqlite3_vfs and sqlite3_io_methods, as ext/misc/vfstrace.c does), a file of
// ours holding the default VFS's file right after it.
#include "ddrive/persistence/wal_write_buffer.h"

#include <sqlite3.h>

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <stdexcept>

namespace ddrive::persistence {
namespace {

std::atomic<std::uint64_t> g_writes{0};
std::atomic<std::uint64_t> g_pwrites{0};

sqlite3_vfs* g_default = nullptr;  // the VFS wrapped, set once before registration
sqlite3_vfs g_vfs{};

// [B] WAL layout (https://sqlite.org/fileformat2.html#walformat): a 32-byte file header, then
// frames of a 24-byte header and a page. A frame header's bytes 4-7 (big-endian) are the
// database's size in pages after the commit for a transaction's last frame, zero otherwise.
constexpr sqlite3_int64 kWalHeaderBytes = 32;
constexpr int kFrameHeaderBytes = 24;

struct File {
  sqlite3_file base;      // pMethods: kWalMethods, kOtherMethods, or null (the open failed)
  sqlite3_file* real;     // the default VFS's file
  File* wal;              // a database file: its connection's WAL file while that is open
  File* database;         // a WAL file: its connection's database file (may be null)
  char* buffer;           // a WAL file: bytes not yet written, from `offset` on
  std::size_t buffered;   // [B] in `buffer`
  sqlite3_int64 offset;   // [B] where buffer[0] goes in the file
  bool commit_page_next;  // the last write was a commit frame's header: its page is next
  int deferred_error;     // a flush that had no caller to tell (xShmBarrier): told next
};

// The default VFS's file sits at the first 8-byte boundary after ours.
constexpr std::size_t kRealOffset = (sizeof(File) + 7) & ~std::size_t{7};

File* file_of(sqlite3_file* f) { return reinterpret_cast<File*>(f); }
const sqlite3_io_methods& real_methods(File* f) { return *f->real->pMethods; }

// Writes the buffer (one pwrite); its error, or an error deferred earlier.
int flush(File* f) {
  int rc = f->deferred_error;
  f->deferred_error = SQLITE_OK;
  if (f->buffered > 0) {
    const int wrote =
        real_methods(f).xWrite(f->real, f->buffer, static_cast<int>(f->buffered), f->offset);
    g_pwrites.fetch_add(1, std::memory_order_relaxed);
    f->buffered = 0;
    if (rc == SQLITE_OK) rc = wrote;
  }
  return rc;
}

std::uint32_t big_endian_u32(const void* bytes) {
  const auto* b = static_cast<const unsigned char*>(bytes);
  return (std::uint32_t{b[0]} << 24) | (std::uint32_t{b[1]} << 16) | (std::uint32_t{b[2]} << 8) |
         std::uint32_t{b[3]};
}

// --- the methods both kinds of file forward ----------------------------------------------

int x_lock(sqlite3_file* f, int level) {
  return real_methods(file_of(f)).xLock(file_of(f)->real, level);
}
int x_unlock(sqlite3_file* f, int level) {
  return real_methods(file_of(f)).xUnlock(file_of(f)->real, level);
}
int x_check_reserved_lock(sqlite3_file* f, int* out) {
  return real_methods(file_of(f)).xCheckReservedLock(file_of(f)->real, out);
}
int x_sector_size(sqlite3_file* f) {
  return real_methods(file_of(f)).xSectorSize(file_of(f)->real);
}
int x_device_characteristics(sqlite3_file* f) {
  return real_methods(file_of(f)).xDeviceCharacteristics(file_of(f)->real);
}
int x_shm_map(sqlite3_file* f, int region, int size, int extend, void volatile** out) {
  File* file = file_of(f);
  if (real_methods(file).iVersion < 2) return SQLITE_IOERR_SHMMAP;
  return real_methods(file).xShmMap(file->real, region, size, extend, out);
}
int x_shm_unmap(sqlite3_file* f, int delete_flag) {
  File* file = file_of(f);
  if (real_methods(file).iVersion < 2) return SQLITE_OK;
  return real_methods(file).xShmUnmap(file->real, delete_flag);
}
int x_fetch(sqlite3_file* f, sqlite3_int64 offset, int amount, void** out) {
  File* file = file_of(f);
  *out = nullptr;
  if (real_methods(file).iVersion < 3) return SQLITE_OK;
  return real_methods(file).xFetch(file->real, offset, amount, out);
}
int x_unfetch(sqlite3_file* f, sqlite3_int64 offset, void* page) {
  File* file = file_of(f);
  if (real_methods(file).iVersion < 3) return SQLITE_OK;
  return real_methods(file).xUnfetch(file->real, offset, page);
}

// --- any file but a WAL ---------------------------------------------------------------------

int other_close(sqlite3_file* f) {
  File* file = file_of(f);
  if (file->wal) file->wal->database = nullptr;
  return real_methods(file).xClose(file->real);
}
int other_read(sqlite3_file* f, void* out, int amount, sqlite3_int64 offset) {
  return real_methods(file_of(f)).xRead(file_of(f)->real, out, amount, offset);
}
int other_write(sqlite3_file* f, const void* bytes, int amount, sqlite3_int64 offset) {
  return real_methods(file_of(f)).xWrite(file_of(f)->real, bytes, amount, offset);
}
int other_truncate(sqlite3_file* f, sqlite3_int64 size) {
  return real_methods(file_of(f)).xTruncate(file_of(f)->real, size);
}
int other_sync(sqlite3_file* f, int flags) {
  return real_methods(file_of(f)).xSync(file_of(f)->real, flags);
}
int other_file_size(sqlite3_file* f, sqlite3_int64* size) {
  return real_methods(file_of(f)).xFileSize(file_of(f)->real, size);
}
int other_file_control(sqlite3_file* f, int op, void* arg) {
  return real_methods(file_of(f)).xFileControl(file_of(f)->real, op, arg);
}
// The database file's shared-memory calls are where a commit becomes visible to readers (the
// WAL index's header is written around a barrier, under the shm locks): its WAL's bytes go
// first.
int other_shm_lock(sqlite3_file* f, int offset, int n, int flags) {
  File* file = file_of(f);
  if (real_methods(file).iVersion < 2) return SQLITE_IOERR_SHMLOCK;
  if (file->wal) {
    const int rc = flush(file->wal);
    if (rc != SQLITE_OK) return rc;
  }
  return real_methods(file).xShmLock(file->real, offset, n, flags);
}
void other_shm_barrier(sqlite3_file* f) {
  File* file = file_of(f);
  if (file->wal) file->wal->deferred_error = flush(file->wal);  // told by its next call
  if (real_methods(file).iVersion >= 2) real_methods(file).xShmBarrier(file->real);
}

// --- a WAL file -------------------------------------------------------------------------------

int wal_close(sqlite3_file* f) {
  File* file = file_of(f);
  const int flushed = flush(file);
  if (file->database) file->database->wal = nullptr;
  std::free(file->buffer);
  file->buffer = nullptr;
  const int closed = real_methods(file).xClose(file->real);
  return flushed != SQLITE_OK ? flushed : closed;
}

int wal_read(sqlite3_file* f, void* out, int amount, sqlite3_int64 offset) {
  File* file = file_of(f);
  const int rc = flush(file);
  if (rc != SQLITE_OK) return rc;
  return real_methods(file).xRead(file->real, out, amount, offset);
}

int wal_write(sqlite3_file* f, const void* bytes, int amount, sqlite3_int64 offset) {
  File* file = file_of(f);
  g_writes.fetch_add(1, std::memory_order_relaxed);
  const bool commit_page = file->commit_page_next;
  file->commit_page_next = amount == kFrameHeaderBytes && offset >= kWalHeaderBytes &&
                           big_endian_u32(static_cast<const char*>(bytes) + 4) != 0;
  const auto size = static_cast<std::size_t>(amount);
  const bool continues = file->buffered > 0 &&
                         offset == file->offset + static_cast<sqlite3_int64>(file->buffered) &&
                         file->buffered + size <= kWalWriteBufferBytes;
  if (!continues) {
    const int rc = flush(file);
    if (rc != SQLITE_OK) return rc;
    if (size > kWalWriteBufferBytes) {
      g_pwrites.fetch_add(1, std::memory_order_relaxed);
      return real_methods(file).xWrite(file->real, bytes, amount, offset);
    }
    if (file->buffer == nullptr) {
      file->buffer = static_cast<char*>(std::malloc(kWalWriteBufferBytes));
      if (file->buffer == nullptr) {  // no memory for it: unbuffered, as the default VFS
        g_pwrites.fetch_add(1, std::memory_order_relaxed);
        return real_methods(file).xWrite(file->real, bytes, amount, offset);
      }
    }
    file->offset = offset;
  }
  std::memcpy(file->buffer + file->buffered, bytes, size);
  file->buffered += size;
  // A transaction's last frame is on the file when its write returns, as without the buffer: a
  // full disk fails this write, and the commit with it, whatever the synchronous mode (with
  // NORMAL no sync follows before the WAL index names the frame to readers).
  if (commit_page) return flush(file);
  return SQLITE_OK;
}

int wal_truncate(sqlite3_file* f, sqlite3_int64 size) {
  File* file = file_of(f);
  const int rc = flush(file);
  if (rc != SQLITE_OK) return rc;
  return real_methods(file).xTruncate(file->real, size);
}

int wal_sync(sqlite3_file* f, int flags) {
  File* file = file_of(f);
  const int rc = flush(file);
  if (rc != SQLITE_OK) return rc;
  return real_methods(file).xSync(file->real, flags);
}

int wal_file_size(sqlite3_file* f, sqlite3_int64* size) {
  File* file = file_of(f);
  const int rc = flush(file);
  if (rc != SQLITE_OK) return rc;
  return real_methods(file).xFileSize(file->real, size);
}

int wal_file_control(sqlite3_file* f, int op, void* arg) {
  File* file = file_of(f);
  const int rc = flush(file);
  if (rc != SQLITE_OK) return rc;
  return real_methods(file).xFileControl(file->real, op, arg);
}

int wal_shm_lock(sqlite3_file* f, int offset, int n, int flags) {
  File* file = file_of(f);
  if (real_methods(file).iVersion < 2) return SQLITE_IOERR_SHMLOCK;
  return real_methods(file).xShmLock(file->real, offset, n, flags);
}
int wal_fetch(sqlite3_file* f, sqlite3_int64 offset, int amount, void** out) {
  File* file = file_of(f);
  *out = nullptr;
  const int rc = flush(file);
  if (rc != SQLITE_OK) return rc;
  if (real_methods(file).iVersion < 3) return SQLITE_OK;
  return real_methods(file).xFetch(file->real, offset, amount, out);
}
void wal_shm_barrier(sqlite3_file* f) {
  File* file = file_of(f);
  if (real_methods(file).iVersion >= 2) real_methods(file).xShmBarrier(file->real);
}

const sqlite3_io_methods kOtherMethods = {
    3,
    other_close,
    other_read,
    other_write,
    other_truncate,
    other_sync,
    other_file_size,
    x_lock,
    x_unlock,
    x_check_reserved_lock,
    other_file_control,
    x_sector_size,
    x_device_characteristics,
    x_shm_map,
    other_shm_lock,
    other_shm_barrier,
    x_shm_unmap,
    x_fetch,
    x_unfetch,
};

const sqlite3_io_methods kWalMethods = {
    3,
    wal_close,
    wal_read,
    wal_write,
    wal_truncate,
    wal_sync,
    wal_file_size,
    x_lock,
    x_unlock,
    x_check_reserved_lock,
    wal_file_control,
    x_sector_size,
    x_device_characteristics,
    x_shm_map,
    wal_shm_lock,
    wal_shm_barrier,
    x_shm_unmap,
    wal_fetch,
    x_unfetch,
};

// --- the VFS -----------------------------------------------------------------------------------

int vfs_open(sqlite3_vfs*, sqlite3_filename name, sqlite3_file* f, int flags, int* out_flags) {
  File* file = file_of(f);
  file->base.pMethods = nullptr;
  file->real = reinterpret_cast<sqlite3_file*>(reinterpret_cast<char*>(f) + kRealOffset);
  file->wal = nullptr;
  file->database = nullptr;
  file->buffer = nullptr;
  file->buffered = 0;
  file->offset = 0;
  file->commit_page_next = false;
  file->deferred_error = SQLITE_OK;
  const int rc = g_default->xOpen(g_default, name, file->real, flags, out_flags);
  if (rc != SQLITE_OK) {
    // The default VFS may have set its methods on a failed open: then its xClose is due.
    if (file->real->pMethods) file->real->pMethods->xClose(file->real);
    return rc;
  }
  if ((flags & SQLITE_OPEN_WAL) != 0) {
    file->base.pMethods = &kWalMethods;
    // The database file this WAL belongs to (a file of ours: the connection opened it here).
    if (name != nullptr) {
      sqlite3_file* database = sqlite3_database_file_object(name);
      if (database != nullptr && database->pMethods == &kOtherMethods) {
        file->database = file_of(database);
        file->database->wal = file;
      }
    }
  } else {
    file->base.pMethods = &kOtherMethods;
  }
  return SQLITE_OK;
}

int vfs_delete(sqlite3_vfs*, const char* name, int sync_dir) {
  return g_default->xDelete(g_default, name, sync_dir);
}
int vfs_access(sqlite3_vfs*, const char* name, int flags, int* out) {
  return g_default->xAccess(g_default, name, flags, out);
}
int vfs_full_pathname(sqlite3_vfs*, const char* name, int size, char* out) {
  return g_default->xFullPathname(g_default, name, size, out);
}
void* vfs_dl_open(sqlite3_vfs*, const char* name) { return g_default->xDlOpen(g_default, name); }
void vfs_dl_error(sqlite3_vfs*, int size, char* out) { g_default->xDlError(g_default, size, out); }
void (*vfs_dl_sym(sqlite3_vfs*, void* handle, const char* symbol))(void) {
  return g_default->xDlSym(g_default, handle, symbol);
}
void vfs_dl_close(sqlite3_vfs*, void* handle) { g_default->xDlClose(g_default, handle); }
int vfs_randomness(sqlite3_vfs*, int size, char* out) {
  return g_default->xRandomness(g_default, size, out);
}
int vfs_sleep(sqlite3_vfs*, int microseconds) { return g_default->xSleep(g_default, microseconds); }
int vfs_current_time(sqlite3_vfs*, double* out) { return g_default->xCurrentTime(g_default, out); }
int vfs_get_last_error(sqlite3_vfs*, int size, char* out) {
  return g_default->xGetLastError ? g_default->xGetLastError(g_default, size, out) : 0;
}
int vfs_current_time_int64(sqlite3_vfs*, sqlite3_int64* out) {
  if (g_default->iVersion >= 2 && g_default->xCurrentTimeInt64) {
    return g_default->xCurrentTimeInt64(g_default, out);
  }
  double days = 0.0;
  const int rc = g_default->xCurrentTime(g_default, &days);
  *out = static_cast<sqlite3_int64>(days * 86400000.0);
  return rc;
}

constexpr const char* kVfsName = "ddrive-wal-buffer";

}  // namespace

const char* wal_write_buffer_vfs() {
  static std::once_flag registered;
  std::call_once(registered, [] {
    if (sqlite3_initialize() != SQLITE_OK) throw std::runtime_error("sqlite3_initialize failed");
    g_default = sqlite3_vfs_find(nullptr);
    if (g_default == nullptr) throw std::runtime_error("SQLite has no default VFS");
    g_vfs.iVersion = 2;
    g_vfs.szOsFile = static_cast<int>(kRealOffset) + g_default->szOsFile;
    g_vfs.mxPathname = g_default->mxPathname;
    g_vfs.zName = kVfsName;
    g_vfs.xOpen = vfs_open;
    g_vfs.xDelete = vfs_delete;
    g_vfs.xAccess = vfs_access;
    g_vfs.xFullPathname = vfs_full_pathname;
    g_vfs.xDlOpen = vfs_dl_open;
    g_vfs.xDlError = vfs_dl_error;
    g_vfs.xDlSym = vfs_dl_sym;
    g_vfs.xDlClose = vfs_dl_close;
    g_vfs.xRandomness = vfs_randomness;
    g_vfs.xSleep = vfs_sleep;
    g_vfs.xCurrentTime = vfs_current_time;
    g_vfs.xGetLastError = vfs_get_last_error;
    g_vfs.xCurrentTimeInt64 = vfs_current_time_int64;
    if (sqlite3_vfs_register(&g_vfs, 0) != SQLITE_OK) {
      throw std::runtime_error("registering SQLite's WAL write buffer failed");
    }
  });
  return kVfsName;
}

WalWriteCounts wal_write_counts() {
  return WalWriteCounts{g_writes.load(std::memory_order_relaxed),
                        g_pwrites.load(std::memory_order_relaxed)};
}

}  // namespace ddrive::persistence
