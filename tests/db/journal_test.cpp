// The journal of a shot being acquired: chunks handed over by the acquisition thread arrive
// whole, commits happen while data flows, a full queue or a full disk is counted and reported
// without ever blocking the acquisition, and the shot kept in memory can still be saved.
#include "db/journal.h"

#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <future>
#include <thread>

#include "db/run_store.h"
#include "tests/db/sample_run.h"
#include "tests/support/log_guard.h"

namespace ats::db {
namespace {

using namespace std::chrono_literals;
using test::interleaved;
using test::sampleRun;

constexpr std::size_t kChunkScans = 64;

/// Waits up to 10 s for `condition`; true once it holds.
template <typename Condition>
bool eventually(Condition condition) {
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (!condition()) {
    if (std::chrono::steady_clock::now() > deadline) {
      return false;
    }
    std::this_thread::sleep_for(1ms);
  }
  return true;
}

/// Submits scans [first, first + scans) of the synthetic shot in 64-scan chunks; returns how many
/// chunks were accepted.
std::size_t submitScans(Journal& journal, std::size_t first, std::size_t scans) {
  std::size_t accepted = 0;
  for (std::size_t scan = first; scan < first + scans; scan += kChunkScans) {
    const std::size_t n = std::min(kChunkScans, first + scans - scan);
    const auto chunk = interleaved(scan, n);
    accepted += journal.submit(static_cast<std::int64_t>(scan), n, chunk.data()) ? 1 : 0;
  }
  return accepted;
}

class JournalTest : public ::testing::Test {
 protected:
  JournalTest() : db_(Database::open(dir_.path())), store_(db_) {
    shot_.id = store_.beginRun(shot_.header, test::sampleChannels());
  }

  /// The run as it would be finalized from the journal alone (no samples in the record).
  RunRecord endingFromJournal() const {
    RunRecord ending = shot_;
    ending.channels.clear();
    return ending;
  }

  test::ScratchDir dir_;
  Database db_;
  RunStore store_;
  RunRecord shot_ = sampleRun();
};

TEST_F(JournalTest, ChunksFromTheAcquisitionThreadAllArriveAndCommitWhileDataFlows) {
  JournalOptions options;
  options.commitInterval = 10ms;
  Journal journal(dir_.path(), shot_.id, 4, options);
  std::size_t accepted = 0;
  std::thread acquisition([&] { accepted = submitScans(journal, 0, 1280); });
  acquisition.join();
  EXPECT_TRUE(eventually([&] { return journal.stats().scansCommitted == 1280; }))
      << "the writer commits on its own, before close()";
  acquisition = std::thread([&] { accepted += submitScans(journal, 1280, 2500 - 1280); });
  acquisition.join();
  journal.close();
  journal.close();  // idempotent

  const JournalStats stats = journal.stats();
  const std::uint64_t chunks = (2500 + kChunkScans - 1) / kChunkScans;
  EXPECT_EQ(accepted, chunks);
  EXPECT_EQ(stats.chunksSubmitted, chunks);
  EXPECT_EQ(stats.chunksCommitted, chunks);
  EXPECT_EQ(stats.scansCommitted, 2500u);
  EXPECT_EQ(stats.chunksNotJournaled, 0u);
  EXPECT_GE(stats.commits, 2u);
  EXPECT_FALSE(stats.failed);

  RunRecord journaled = store_.load(shot_.id);
  EXPECT_EQ(journaled.status, RunStatus::Acquiring);
  for (std::size_t c = 0; c < 4; ++c) {
    EXPECT_TRUE(test::sameSamples(journaled.channels[c].raw, shot_.channels[c].raw));
  }
  store_.finalize(endingFromJournal());
  test::expectSameRun(store_.load(shot_.id), shot_);
}

TEST_F(JournalTest, AFullQueueTurnsChunksAwayAtOnceAndCountsThem) {
  std::promise<void> release;
  std::shared_future<void> released = release.get_future().share();
  JournalOptions options;
  options.queueChunks = 4;
  options.commitInterval = 10ms;
  options.onConnectionOpened = [released](Connection&) { released.wait(); };  // writer stalled
  ats::test::ExpectedWarnings expected;
  {
    Journal journal(dir_.path(), shot_.id, 4, options);
    EXPECT_EQ(submitScans(journal, 0, 10 * kChunkScans), 4u)
        << "four fit in the queue; the six after them are refused without waiting";
    const JournalStats stalled = journal.stats();
    EXPECT_EQ(stalled.chunksSubmitted, 10u);
    EXPECT_EQ(stalled.chunksNotJournaled, 6u);
    EXPECT_EQ(stalled.chunksCommitted, 0u);
    release.set_value();
    journal.close();
    const JournalStats stats = journal.stats();
    EXPECT_EQ(stats.chunksCommitted, 4u);
    EXPECT_EQ(stats.chunksNotJournaled, 6u);
    EXPECT_FALSE(stats.failed) << "a full queue is not a failed journal";
  }
  EXPECT_GE(expected.count(), 1) << "the turned-away chunks are reported";
  EXPECT_EQ(store_.load(shot_.id).scanCount(), 4 * kChunkScans);
  store_.finalize(shot_);  // the shot kept in memory is whole
  test::expectSameRun(store_.load(shot_.id), shot_);
}

TEST_F(JournalTest, ADiskFullStopsTheJournalTheShotInMemoryIsSavedElsewhere) {
  JournalOptions options;
  options.commitInterval = 10ms;
  options.onConnectionOpened = [](Connection& c) {
    const auto pages = c.scalarInteger("PRAGMA page_count");
    c.execute("PRAGMA max_page_count = " + std::to_string(pages + 2));
  };
  ats::test::ExpectedWarnings expected;
  Journal journal(dir_.path(), shot_.id, 4, options);
  submitScans(journal, 0, 2500);
  ASSERT_TRUE(eventually([&] { return journal.stats().failed; })) << "the disk never filled";
  const std::vector<std::uint32_t> more = interleaved(2496, 1);
  EXPECT_FALSE(journal.submit(2496, 1, more.data())) << "a failed journal takes no more";
  journal.close();

  const JournalStats stats = journal.stats();
  EXPECT_EQ(stats.failure, Error::Kind::DiskFull);
  EXPECT_NE(stats.failureMessage.find("the disk is full"), std::string::npos)
      << stats.failureMessage;
  EXPECT_NE(stats.failureMessage.find("the shot's data is kept in memory: save it elsewhere"),
            std::string::npos)
      << stats.failureMessage;
  EXPECT_EQ(stats.chunksCommitted + stats.chunksNotJournaled, stats.chunksSubmitted);
  EXPECT_GT(stats.chunksNotJournaled, 0u);
  EXPECT_GE(expected.count(), 1) << "the failure is logged";

  // Finalizing into the full database fails with what to do ...
  db_.connection().execute("PRAGMA max_page_count = " +
                           std::to_string(db_.connection().scalarInteger("PRAGMA page_count")));
  try {
    store_.finalize(shot_);
    FAIL() << "finalize wrote into a full database";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::DiskFull);
    EXPECT_NE(std::string(e.what()).find("database or disk is full"), std::string::npos)
        << e.what();
    EXPECT_EQ(e.hint(), "the disk holding " + dir_.path() +
                            " is full: free space (or save the run elsewhere) and try again");
  }
  EXPECT_EQ(db_.connection().scalarText("SELECT status FROM runs"), "acquiring")
      << "the failed finalize left the run as it was";
  EXPECT_EQ(store_.load(shot_.id).scanCount(), stats.scansCommitted) << "its chunks are kept";

  // ... and the shot kept in memory is saved whole in a database elsewhere.
  Database elsewhere = Database::open(dir_.path("elsewhere.sqlite"));
  RunStore saved(elsewhere);
  const std::int64_t id = saved.insertRun(shot_);
  test::expectSameRun(saved.load(id), shot_);
}

TEST_F(JournalTest, AJournalThatCannotOpenItsDatabaseFailsAndCountsEverything) {
  std::ofstream(dir_.path("not-a-database.sqlite")) << "these are not the runs you are after\n";
  ats::test::ExpectedWarnings expected;
  Journal journal(dir_.path("not-a-database.sqlite"), shot_.id, 4, {});
  ASSERT_TRUE(eventually([&] { return journal.stats().failed; }));
  EXPECT_EQ(submitScans(journal, 0, 128), 0u);
  journal.close();
  const JournalStats stats = journal.stats();
  EXPECT_EQ(stats.chunksNotJournaled, 2u);
  EXPECT_EQ(stats.chunksCommitted, 0u);
  EXPECT_EQ(stats.failure, Error::Kind::Corrupt);
  EXPECT_NE(stats.failureMessage.find("kept in memory"), std::string::npos) << stats.failureMessage;
}

}  // namespace
}  // namespace ats::db
