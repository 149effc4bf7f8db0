// The WAL write-gathering VFS (ddrive/persistence/wal_write_buffer.h): its writes reach the file
// in fewer pwrites, and every committed transaction is on the file when its commit returns,
// for another connection at once and through a crash.
#include "ddrive/persistence/wal_write_buffer.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <random>
#include <string>

#include "ddrive/persistence/sqlite.h"

namespace ddrive::persistence {
namespace {

namespace fs = std::filesystem;

class WalWriteBufferTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::random_device random;
    dir_ = fs::temp_directory_path() /
           ("ddrive-wal-buffer-" + std::to_string(::getpid()) + "-" + std::to_string(random()));
    fs::create_directories(dir_);
    file_ = dir_ / "test.db";
  }
  void TearDown() override { fs::remove_all(dir_); }

  // A connection in WAL mode, through the buffer or the default VFS.
  static void configure(Database& db, const char* synchronous) {
    db.exec("PRAGMA page_size=8192");
    db.exec("PRAGMA journal_mode=WAL");
    db.exec(std::string("PRAGMA synchronous=") + synchronous);
    db.exec("PRAGMA wal_autocheckpoint=0");  // the WAL keeps every frame: readers read them there
  }
  static std::int64_t count_rows(Database& db) {
    auto s = db.prepare("SELECT COUNT(*) FROM t");
    return s.step() ? s.column_int(0) : -1;
  }
  static std::string integrity(Database& db) {
    auto s = db.prepare("PRAGMA integrity_check");
    return s.step() ? s.column_text(0) : "";
  }

  fs::path dir_;
  fs::path file_;
};

// 200 rows of 4,000 B in one transaction: about 100 leaf pages of 8 KiB, each a frame written
// as two calls (header, page), so at least 200 writes; they are contiguous, and the buffer's
// 120 KiB holds 14 frames of 8,216 B, so they reach the file in about 100 / 14 = 8 pwrites
// (one more for the commit's page, and a few where SQLite writes out of order), where the
// default VFS makes one a write.
TEST_F(WalWriteBufferTest, ATransactionsFramesReachTheFileInAFewWrites) {
  Database writer(file_, wal_write_buffer_vfs());
  configure(writer, "FULL");
  writer.exec("CREATE TABLE t (id INTEGER PRIMARY KEY, payload BLOB)");
  const WalWriteCounts before = wal_write_counts();
  {
    Transaction transaction(writer);
    auto insert = writer.prepare("INSERT INTO t (payload) VALUES (zeroblob(4000))");
    for (int i = 0; i < 200; ++i) insert.run();
    transaction.commit();
  }
  const WalWriteCounts after = wal_write_counts();
  const std::uint64_t writes = after.writes - before.writes;
  const std::uint64_t pwrites = after.pwrites - before.pwrites;
  EXPECT_GE(writes, 200u);
  EXPECT_LE(pwrites, writes / 10) << writes << " writes";
  Database reader(file_);
  EXPECT_EQ(count_rows(reader), 200);
  EXPECT_EQ(integrity(reader), "ok");
}

// With synchronous=NORMAL no sync follows a commit, so only the commit frame's write puts the
// buffer on the file before the WAL index names the frames: another connection (the default
// VFS, its own file handle) sees each transaction as its commit returns, 300 times over, with
// transactions of one to a hundred rows (some fill the buffer, most do not).
TEST_F(WalWriteBufferTest, AnotherConnectionReadsEachCommitAsItReturnsWithoutASync) {
  Database writer(file_, wal_write_buffer_vfs());
  configure(writer, "NORMAL");
  writer.exec("CREATE TABLE t (id INTEGER PRIMARY KEY, payload BLOB)");
  Database reader(file_);
  std::mt19937 random(7);
  std::int64_t rows = 0;
  for (int transaction_index = 0; transaction_index < 300; ++transaction_index) {
    const int n = 1 + static_cast<int>(random() % 100);
    {
      Transaction transaction(writer);
      auto insert = writer.prepare("INSERT INTO t (payload) VALUES (randomblob(?1))");
      for (int i = 0; i < n; ++i) insert.bind(1, static_cast<int>(random() % 9000)).run();
      transaction.commit();
    }
    rows += n;
    ASSERT_EQ(count_rows(reader), rows) << "transaction " << transaction_index;
  }
  EXPECT_EQ(integrity(reader), "ok");
  // The reader's checkpoint copies the frames it reads from the file: the database alone then
  // holds every row.
  reader.exec("PRAGMA wal_checkpoint(TRUNCATE)");
  EXPECT_EQ(count_rows(reader), rows);
}

// A process that commits 50 transactions with synchronous=FULL and then dies without closing
// anything (as a kill -9 leaves it): the next open (the default VFS, recovering the WAL) finds
// all 50 and an intact database.
TEST_F(WalWriteBufferTest, EveryCommittedTransactionSurvivesAProcessThatDies) {
  {
    Database setup(file_);
    configure(setup, "FULL");
    setup.exec("CREATE TABLE t (id INTEGER PRIMARY KEY, payload BLOB)");
  }
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    try {
      auto* writer = new Database(file_, wal_write_buffer_vfs());  // never closed
      writer->exec("PRAGMA synchronous=FULL");
      writer->exec("PRAGMA wal_autocheckpoint=0");
      for (int i = 0; i < 50; ++i) {
        Transaction transaction(*writer);
        auto insert = writer->prepare("INSERT INTO t (payload) VALUES (randomblob(20000))");
        insert.run();
        transaction.commit();
      }
      // An open transaction's frames, buffered or written, are not a commit: they go too.
      writer->exec("BEGIN IMMEDIATE");
      writer->exec("INSERT INTO t (payload) VALUES (randomblob(100))");
    } catch (...) {
      ::_exit(2);
    }
    ::_exit(0);  // no destructor, no close, no checkpoint
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 0);
  Database after(file_);
  EXPECT_EQ(count_rows(after), 50);
  EXPECT_EQ(integrity(after), "ok");
}

}  // namespace
}  // namespace ddrive::persistence
