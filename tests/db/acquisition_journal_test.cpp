// The journal fed by the acquisition thread, as a shot runs it: the simulated rig through
// daq::Acquisition, whose chunk callback submits to db::Journal, then the run finalized from
// the acquisition's record. What was journaled and what was finalized are the scans acquired.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "daq/acquisition.h"
#include "daq/rig_file.h"
#include "db/journal.h"
#include "db/run_store.h"
#include "hw_sim/sim_backend.h"
#include "hw_sim/sim_settings.h"
#include "tests/support/cases.h"
#include "tests/support/simulated_run.h"

namespace ats::db {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

TEST(AcquisitionJournal, EveryAcquiredScanIsJournaledAndFinalized) {
  const std::string path =
      (fs::temp_directory_path() / ("ats_acq_journal_" + std::to_string(::getpid()) + ".sqlite"))
          .string();
  for (const char* suffix : {"", "-wal", "-shm"})
    fs::remove(path + suffix);

  daq::RigFile rig = daq::loadRigFile(test::configPath("sim.rig.json"));
  rig.sim["pace"] = "fast";
  hw_sim::SimBackend backend(rig, hw_sim::parseSimSettings(rig));
  const daq::ScanSetup setup = daq::negotiateScan(backend, rig);
  const auto scaling = daq::scalingOf(rig, setup);

  Database database = Database::open(path);
  RunStore store(database);
  RunHeader header;
  header.operatorName = "ci";
  header.sampleRateHz = setup.grantedRateHz();
  header.pretriggerScans =
      static_cast<std::int64_t>(daq::scansFor(rig.ai.pretriggerS, header.sampleRateHz));
  RunRecord record;
  record.header = header;
  record.channels = rig::channelRecordsOf(rig, scaling);
  record.id = store.beginRun(header, record.channels);

  Journal journal(path, record.id, setup.channelCount());
  daq::AcquisitionOptions options;
  options.onChunk = [&](const daq::Chunk& chunk) {
    journal.submit(static_cast<std::int64_t>(chunk.firstScan), chunk.scans, chunk.samples);
  };
  daq::Acquisition acquisition(backend, setup, scaling, rig.loopbackIndex(), 1.0, options);
  acquisition.start();
  ASSERT_TRUE(acquisition.wait(30s));
  journal.close();

  const JournalStats stats = journal.stats();
  EXPECT_FALSE(stats.failed) << stats.failureMessage;
  EXPECT_EQ(stats.chunksNotJournaled, 0u);
  EXPECT_EQ(stats.scansCommitted, setup.scanCount);
  EXPECT_GT(stats.commits, 0u);

  const RunRecord journaled = store.load(record.id);  // still acquiring: from the chunks
  const auto& raw = acquisition.record();
  const std::size_t n = setup.channelCount();
  ASSERT_EQ(journaled.scanCount(), setup.scanCount);
  for (std::size_t s = 0; s < setup.scanCount; ++s) {
    for (std::size_t c = 0; c < n; ++c) {
      ASSERT_EQ(journaled.channels[c].raw[s], raw[s * n + c]) << "scan " << s << " ch " << c;
    }
  }

  record.status = RunStatus::Complete;
  record.endedUtc = utcNow();
  for (auto& c : record.channels)
    c.raw.clear();  // finalize moves the journal into the channels
  store.finalize(record);
  const RunRecord finalized = store.load(record.id);
  EXPECT_EQ(finalized.status, RunStatus::Complete);
  for (std::size_t c = 0; c < n; ++c)
    EXPECT_EQ(finalized.channels[c].raw, journaled.channels[c].raw);
  EXPECT_EQ(database.connection().scalarInteger("SELECT count(*) FROM chunks"), 0);
}

}  // namespace
}  // namespace ats::db
