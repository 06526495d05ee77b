#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "sqlite.h"

/// The journal of a shot being acquired: the acquisition thread hands whole scans to `submit`,
/// which copies them into a bounded queue and returns at once (it never blocks and never touches
/// SQLite); a writer thread with its own connection commits them at least every
/// `commitInterval`. A queue that is full, or a write that fails (a full disk), is counted and
/// reported, never silent: the scans stay in the acquisition's record in memory.
namespace ats::db {

class Database;
class RunStore;

struct JournalStats {
  std::uint64_t chunksSubmitted = 0;
  std::uint64_t chunksCommitted = 0;
  std::uint64_t scansCommitted = 0;
  std::uint64_t chunksNotJournaled = 0;  ///< queue full or writing failed: kept in memory only
  std::uint64_t commits = 0;
  bool failed = false;
  Error::Kind failure = Error::Kind::Other;
  std::string failureMessage;  ///< what failed and what to do
};

struct JournalOptions {
  std::size_t queueChunks = 1024;                 ///< bounded queue of submitted chunks
  std::chrono::milliseconds commitInterval{100};  ///< at most this long between commits
  /// Called on the writer thread with its connection just opened (tests set a page limit here
  /// to make the disk "full").
  std::function<void(Connection&)> onConnectionOpened;
  /// Called on the writer thread after each commit with the statistics as they now stand (the
  /// crash test reports what is committed through it).
  std::function<void(const JournalStats&)> onCommitted;
};

class Journal {
 public:
  /// Starts the writer thread on the database file `databasePath` for run `run` (created by
  /// RunStore::beginRun) with `channels` channels per scan.
  Journal(std::string databasePath, std::int64_t run, std::size_t channels,
          JournalOptions options = {});
  ~Journal();  ///< close()
  Journal(const Journal&) = delete;
  Journal& operator=(const Journal&) = delete;

  /// Copies `scans` whole scans starting at `firstScan`. Never blocks (one short lock); returns
  /// false if the chunk was not queued (full queue or a failed journal), which is counted.
  bool submit(std::int64_t firstScan, std::size_t scans, const std::uint32_t* interleaved) noexcept;
  /// Commits what is queued and stops the writer. Idempotent.
  void close();
  JournalStats stats() const;

 private:
  struct Chunk {
    std::int64_t firstScan;
    std::size_t scans;
    std::vector<std::uint32_t> samples;
  };
  void run();
  /// The writer's own connection, or null (with the failure recorded) if it cannot be opened.
  std::unique_ptr<Database> openDatabase();
  /// Commits `batch` through `store`; with no store (the journal failed) counts it as not
  /// journaled.
  void write(RunStore* store, std::deque<Chunk>& batch);
  void fail(Error::Kind kind, const std::string& what);
  void notifyCommitted(const JournalStats& stats);
  /// Logs chunks the full queue turned away since the last report (on the writer thread, so
  /// `submit` never waits for a log sink).
  void reportTurnedAway();

  std::string databasePath_;
  std::int64_t run_;
  std::size_t channels_;
  JournalOptions options_;

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<Chunk> queue_;
  bool closing_ = false;
  JournalStats stats_;
  std::uint64_t turnedAwayReported_ = 0;  // writer thread only
  std::thread writer_;
};

}  // namespace ats::db
