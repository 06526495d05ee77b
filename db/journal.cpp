#include "journal.h"

#include <exception>
#include <memory>
#include <new>
#include <utility>

#include "database.h"
#include "model/log.h"
#include "run_store.h"

namespace ats::db {
namespace {

constexpr const char* kKeptInMemory =
    "the shot's data is kept in memory: save it elsewhere (a database on another disk) when the "
    "shot ends";

std::string failureMessage(Error::Kind kind, std::int64_t run, const std::string& what) {
  const std::string journal = "the journal of run " + std::to_string(run);
  if (kind == Error::Kind::DiskFull) {
    return "the disk is full: " + journal + " stopped (" + what + "); " + kKeptInMemory;
  }
  return journal + " stopped: " + what + "; " + kKeptInMemory;
}

}  // namespace

Journal::Journal(std::string databasePath, std::int64_t run, std::size_t channels,
                 JournalOptions options)
    : databasePath_(std::move(databasePath)),
      run_(run),
      channels_(channels),
      options_(std::move(options)),
      writer_([this] { this->run(); }) {}

Journal::~Journal() {
  close();
}

bool Journal::submit(std::int64_t firstScan, std::size_t scans,
                     const std::uint32_t* interleaved) noexcept {
  bool queued = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++stats_.chunksSubmitted;
    if (!stats_.failed && !closing_ && queue_.size() < options_.queueChunks) {
      try {
        queue_.push_back(
            {firstScan, scans,
             std::vector<std::uint32_t>(interleaved, interleaved + scans * channels_)});
        queued = true;
      } catch (const std::bad_alloc&) {
        // No memory for the copy: counted below, like a full queue.
      }
    }
    if (!queued) {
      ++stats_.chunksNotJournaled;
    }
  }
  if (queued) {
    wake_.notify_one();
  }
  return queued;
}

void Journal::close() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    closing_ = true;
  }
  wake_.notify_all();
  if (writer_.joinable()) {
    writer_.join();
  }
}

JournalStats Journal::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

std::unique_ptr<Database> Journal::openDatabase() {
  try {
    auto database = std::make_unique<Database>(Database::open(databasePath_, OpenMode::Writer));
    if (options_.onConnectionOpened) {
      options_.onConnectionOpened(database->connection());
    }
    return database;
  } catch (const Error& e) {
    fail(e.kind(), e.what());
  } catch (const std::exception& e) {
    fail(Error::Kind::Other, e.what());
  }
  return nullptr;
}

void Journal::run() {
  // Its own connection: the acquisition's thread never waits for SQLite, and this thread never
  // shares a connection with another.
  const std::unique_ptr<Database> database = openDatabase();
  const std::unique_ptr<RunStore> store =
      database ? std::make_unique<RunStore>(*database) : nullptr;
  // A batch is taken one commit interval after the last one was (or at once after a pause), so
  // that while data flows commits start every commitInterval; a half-full queue goes earlier.
  auto lastTaken = std::chrono::steady_clock::now() - options_.commitInterval;
  bool closing = false;
  while (!closing) {
    std::deque<Chunk> batch;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [&] { return closing_ || !queue_.empty(); });
      wake_.wait_until(lock, lastTaken + options_.commitInterval,
                       [&] { return closing_ || 2 * queue_.size() >= options_.queueChunks; });
      batch.swap(queue_);
      closing = closing_;
    }
    lastTaken = std::chrono::steady_clock::now();
    write(stats().failed ? nullptr : store.get(), batch);
    reportTurnedAway();
  }
}

void Journal::write(RunStore* store, std::deque<Chunk>& batch) {
  if (batch.empty()) {
    return;
  }
  if (store) {
    bool committed = false;
    JournalStats now;
    try {
      std::vector<JournalChunk> chunks;
      std::uint64_t scans = 0;
      for (const auto& chunk : batch) {
        chunks.push_back({chunk.firstScan, chunk.scans, chunk.samples.data()});
        scans += chunk.scans;
      }
      store->appendChunks(run_, chunks);
      std::lock_guard<std::mutex> lock(mutex_);
      ++stats_.commits;
      stats_.chunksCommitted += batch.size();
      stats_.scansCommitted += scans;
      now = stats_;
      committed = true;
    } catch (const Error& e) {
      fail(e.kind(), e.what());
    } catch (const std::exception& e) {
      fail(Error::Kind::Other, e.what());
    }
    if (committed) {
      notifyCommitted(now);
      return;
    }
  }
  std::lock_guard<std::mutex> lock(mutex_);
  stats_.chunksNotJournaled += batch.size();
}

// The observer runs on the writer thread; whatever it throws must not stop the journal nor
// count a committed batch as lost.
void Journal::notifyCommitted(const JournalStats& stats) {
  if (!options_.onCommitted) {
    return;
  }
  try {
    options_.onCommitted(stats);
  } catch (...) {
    log::get("db")->warn("run {}: the journal's commit observer failed; journaling goes on", run_);
  }
}

void Journal::fail(Error::Kind kind, const std::string& what) {
  const std::string message = failureMessage(kind, run_, what);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stats_.failed = true;
    stats_.failure = kind;
    stats_.failureMessage = message;
  }
  log::get("db")->error("{}", message);
}

void Journal::reportTurnedAway() {
  const JournalStats now = stats();
  if (now.failed || now.chunksNotJournaled == turnedAwayReported_) {
    return;
  }
  log::get("db")->warn(
      "{} chunks of run {} were not journaled: the writer fell behind and its queue of {} "
      "chunks was full; they are kept in memory only (the acquisition keeps every scan)",
      now.chunksNotJournaled - turnedAwayReported_, run_, options_.queueChunks);
  turnedAwayReported_ = now.chunksNotJournaled;
}

}  // namespace ats::db
