// The acceptance: a process journaling a shot is killed with SIGKILL at a random moment,
// 20 times; each time the file passes integrity_check, the run is `interrupted`, and every scan
// the writer had seen committed is there, sample for sample. Also: a run whose writer is alive is
// never taken for an interrupted one, and a reviewer can read while a shot is written (WAL).
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <random>
#include <thread>

#include "db/journal.h"
#include "db/run_store.h"
#include "tests/db/sample_run.h"
#include "tests/support/log_guard.h"

namespace ats::db {
namespace {

using namespace std::chrono_literals;
using test::interleaved;

constexpr std::size_t kChunkScans = 64;

/// A forked child, killed and reaped when the test leaves early.
class Child {
 public:
  explicit Child(pid_t pid) : pid_(pid) {}
  ~Child() {
    if (!reaped_) {
      ::kill(pid_, SIGKILL);
      wait();
    }
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  /// Waits for the child's end; its wait status.
  int wait() {
    int status = 0;
    ::waitpid(pid_, &status, 0);
    reaped_ = true;
    return status;
  }
  int kill() {
    ::kill(pid_, SIGKILL);
    return wait();
  }

 private:
  pid_t pid_;
  bool reaped_ = false;
};

/// The read end of the pipe the child reports on: 8-byte integers.
class Reports {
 public:
  explicit Reports(int fd) : fd_(fd) {}
  ~Reports() { ::close(fd_); }
  Reports(const Reports&) = delete;
  Reports& operator=(const Reports&) = delete;

  /// The next report; false at the end of the pipe or after 10 s without one.
  bool next(std::int64_t& value) {
    pollfd ready{fd_, POLLIN, 0};
    if (::poll(&ready, 1, 10000) != 1) {
      return false;
    }
    return ::read(fd_, &value, sizeof value) == static_cast<ssize_t>(sizeof value);
  }

 private:
  int fd_;
};

void report(int fd, std::int64_t value) {
  // 8 bytes: one atomic pipe write (≤ PIPE_BUF).
  if (::write(fd, &value, sizeof value) != static_cast<ssize_t>(sizeof value)) {
    ::_exit(4);
  }
}

/// The child: begins a run, reports its id, then journals the synthetic shot chunk by chunk at
/// about 128 k scans/s, reporting the scans committed after every commit, until it is killed.
/// Only the child's own objects are used; it never returns.
[[noreturn]] void journalUntilKilled(const std::string& path, int fd) {
  try {
    Database db = Database::open(path);
    RunStore store(db);
    const std::int64_t run = store.beginRun(test::sampleRun(0).header, test::sampleChannels());
    report(fd, run);
    JournalOptions options;
    options.commitInterval = 15ms;
    options.onCommitted = [fd](const JournalStats& stats) {
      report(fd, static_cast<std::int64_t>(stats.scansCommitted));
    };
    Journal journal(path, run, 4, options);
    for (std::uint64_t scan = 0;; scan += kChunkScans) {
      const auto chunk = interleaved(scan, kChunkScans);
      if (!journal.submit(static_cast<std::int64_t>(scan), kChunkScans, chunk.data())) {
        ::_exit(3);
      }
      std::this_thread::sleep_for(500us);
    }
  } catch (...) {
    ::_exit(2);
  }
}

/// What a later ReadWrite open finds after the writer of `run` died with `committed` scans
/// reported committed.
void expectRecovered(const std::string& path, std::int64_t run, std::int64_t committed) {
  ats::test::ExpectedWarnings interrupted;  // opening logs the run it marks interrupted
  Database db = Database::open(path);
  EXPECT_EQ(db.integrityCheck(), "ok");
  EXPECT_EQ(db.report().interruptedRuns, 1);
  RunStore store(db);
  const RunRecord record = store.load(run);
  EXPECT_EQ(record.status, RunStatus::Interrupted);
  ASSERT_EQ(record.channels.size(), 4u);
  const std::size_t scans = record.scanCount();
  EXPECT_GE(static_cast<std::int64_t>(scans), committed) << "a committed scan was lost";
  EXPECT_EQ(scans % kChunkScans, 0u) << "only whole chunks";
  for (std::size_t c = 0; c < 4; ++c) {
    ASSERT_EQ(record.channels[c].raw.size(), scans);
    for (std::size_t s = 0; s < scans; ++s) {
      ASSERT_EQ(record.channels[c].raw[s], test::sampleRaw(s, c)) << "scan " << s << " ch " << c;
    }
  }
}

TEST(CrashSafety, AWriterKilledAtRandomLeavesAnInterruptedRunWithEveryCommittedScan) {
  test::ScratchDir dir;
  const std::string path = dir.path();
  std::mt19937 rng(20261212);
  std::uniform_int_distribution<std::int64_t> threshold(kChunkScans, 16000);
  std::uniform_int_distribution<int> extraDelayUs(0, 15000);  // up to one commit interval
  for (int iteration = 0; iteration < 20; ++iteration) {
    const std::int64_t killAfter = threshold(rng);
    const auto delay = std::chrono::microseconds(extraDelayUs(rng));
    SCOPED_TRACE("iteration " + std::to_string(iteration) + ": kill after " +
                 std::to_string(killAfter) + " scans + " + std::to_string(delay.count()) + " us");
    int fds[2];
    ASSERT_EQ(::pipe(fds), 0) << std::strerror(errno);
    // No thread runs in this process and no connection is open: the child starts clean.
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0) << std::strerror(errno);
    if (pid == 0) {
      ::close(fds[0]);
      journalUntilKilled(path, fds[1]);
    }
    ::close(fds[1]);
    Child child(pid);
    Reports reports(fds[0]);
    std::int64_t run = 0;
    ASSERT_TRUE(reports.next(run)) << "the child reported no run";
    std::int64_t committed = 0;
    for (std::int64_t value = 0; committed < killAfter && reports.next(value);) {
      committed = value;
    }
    ASSERT_GE(committed, killAfter) << "the child stopped reporting commits";
    std::this_thread::sleep_for(delay);  // a random moment, often inside a commit
    const int status = child.kill();
    ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL)
        << "the child ended by itself, status " << status;
    for (std::int64_t value = 0; reports.next(value);) {
      committed = value;  // commits it reported before it died
    }
    expectRecovered(path, run, committed);
  }
}

TEST(CrashSafety, AnotherProcessOpeningWhileTheWriterLivesLeavesTheRunAcquiring) {
  test::ScratchDir dir;
  std::int64_t run = 0;
  {
    Database db = Database::open(dir.path());
    RunStore store(db);
    run = store.beginRun(test::sampleRun(0).header, test::sampleChannels());
    const auto chunk = interleaved(0, kChunkScans);
    store.appendChunks(run, {{0, kChunkScans, chunk.data()}});
  }
  // This process is the run's writer and is alive; the child opens the file as a reviewer's
  // program would. (No thread runs and no connection is open across the fork.)
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0) << std::strerror(errno);
  if (pid == 0) {
    int code = 0;
    try {
      Database other = Database::open(dir.path());
      code = other.report().interruptedRuns != 0                                       ? 10
             : other.connection().scalarText("SELECT status FROM runs") != "acquiring" ? 11
                                                                                       : 0;
    } catch (...) {
      code = 12;
    }
    ::_exit(code);
  }
  Child child(pid);
  const int status = child.wait();
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "10: it marked the run interrupted; 11: the status "
                                       "changed; 12: it could not open the file";
  Database db = Database::open(dir.path());
  EXPECT_EQ(db.report().interruptedRuns, 0) << "nor does the writer's own process reopening";
  RunStore store(db);
  const RunRecord record = store.load(run);
  EXPECT_EQ(record.status, RunStatus::Acquiring);
  EXPECT_EQ(record.scanCount(), kChunkScans);
}

TEST(CrashSafety, AReviewerReadsWhileAShotIsWritten) {
  test::ScratchDir dir;
  Database db = Database::open(dir.path());
  RunStore store(db);
  const RunRecord shot = test::sampleRun();
  const std::int64_t run = store.beginRun(shot.header, test::sampleChannels());
  JournalOptions options;
  options.commitInterval = 10ms;
  Journal journal(dir.path(), run, 4, options);
  auto submit = [&](std::size_t first, std::size_t scans) {
    for (std::size_t scan = first; scan < first + scans; scan += kChunkScans) {
      const std::size_t n = std::min(kChunkScans, first + scans - scan);
      const auto chunk = interleaved(scan, n);
      ASSERT_TRUE(journal.submit(static_cast<std::int64_t>(scan), n, chunk.data()));
    }
  };
  submit(0, 640);
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (journal.stats().scansCommitted < 640 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(1ms);
  }
  ASSERT_EQ(journal.stats().scansCommitted, 640u);

  {
    Database second = Database::open(dir.path());  // a second read-write connection
    EXPECT_EQ(second.report().interruptedRuns, 0) << "the writer is alive";
  }
  Database reviewer = Database::open(dir.path(), OpenMode::ReadOnly);
  EXPECT_TRUE(reviewer.readOnly());
  RunStore view(reviewer);
  {
    Transaction writing(db.connection());  // a writer in the middle of a transaction
    EXPECT_EQ(view.load(run).scanCount(), 640u);
    EXPECT_EQ(view.list({}).at(0).status, RunStatus::Acquiring);
    EXPECT_EQ(view.list({}).at(0).scans, 640);
  }
  submit(640, 2500 - 640);
  journal.close();
  const RunRecord seen = view.load(run);
  for (std::size_t c = 0; c < 4; ++c) {
    EXPECT_TRUE(test::sameSamples(seen.channels[c].raw, shot.channels[c].raw));
  }
}

}  // namespace
}  // namespace ats::db
