// The runs in the database: begun, journaled, finalized, loaded sample for sample, listed with
// every filter, overlaid, annotated with an audit trail, deleted with everything they own.
// Also the plain record types (run_record.h) the store reads and writes.
#include "db/run_store.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <regex>
#include <set>

#include "model/error.h"
#include "tests/db/sample_run.h"

namespace ats::db {
namespace {

using test::interleaved;
using test::sampleRun;

// --- run_record.h ---------------------------------------------------------------------------

TEST(RunRecord, ScalingIsThePolynomialThenSensitivityOffsetAndPolarity) {
  ChannelScaling s;
  s.polynomial = {1, 2, 3, 4};
  s.polynomialOrigin = 10;
  s.polynomialOrder = 3;
  s.sensitivityVPerSi = 4;
  s.offsetV = 9;
  EXPECT_EQ(s.volts(12), 1 + 2 * 2 + 3 * 4 + 4 * 8);  // x = 12 − 10 = 2
  EXPECT_EQ(s.engineering(12), (49.0 - 9) / 4);
  s.invert = true;
  EXPECT_EQ(s.engineering(12), -(49.0 - 9) / 4);
  s.polynomialOrder = 1;  // higher coefficients ignored
  EXPECT_EQ(s.volts(12), 1 + 2 * 2);
  s.polynomialOrder = 0;
  EXPECT_EQ(s.volts(12), 1);
}

TEST(RunRecord, StatusWordsRoundTripAndAnUnknownWordNamesTheField) {
  for (const auto status : {RunStatus::Acquiring, RunStatus::Complete, RunStatus::Aborted,
                            RunStatus::Misfire, RunStatus::Fault, RunStatus::Interrupted}) {
    EXPECT_EQ(runStatusFrom(toString(status)), status);
  }
  EXPECT_STREQ(toString(RunStatus::Interrupted), "interrupted");
  try {
    runStatusFrom("finished", "filter.status");
    FAIL() << "an unknown status was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "filter.status");
    EXPECT_NE(std::string(e.what()).find("'finished'"), std::string::npos) << e.what();
    EXPECT_NE(e.hint().find("acquiring, complete, aborted, misfire, fault, interrupted"),
              std::string::npos);
  }
}

TEST(RunRecord, TimeIsFromT0ElseTheFireScanElseTheFirstScan) {
  RunRecord run;
  run.header.sampleRateHz = 5000;
  EXPECT_EQ(run.timeOfScanS(500), 0.1);
  run.fireScan = 500;
  EXPECT_EQ(run.timeOfScanS(500), 0.0);
  EXPECT_EQ(run.timeOfScanS(0), -0.1);
  run.t0Scan = 1000;
  EXPECT_EQ(run.timeOfScanS(500), -0.1);
}

TEST(RunRecord, ChannelByName) {
  const RunRecord run = sampleRun(4);
  ASSERT_NE(run.channel("ACC"), nullptr);
  EXPECT_EQ(run.channel("ACC")->role, "target_acceleration");
  EXPECT_EQ(run.channel("acc"), nullptr);
}

TEST(RunRecord, UtcNowIsIso8601WithMillisecondsAndUuidsAreRandomVersion4) {
  EXPECT_TRUE(std::regex_match(utcNow(), std::regex(R"(\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}Z)")))
      << utcNow();
  const std::regex v4("[0-9a-f]{8}-[0-9a-f]{4}-4[0-9a-f]{3}-[89ab][0-9a-f]{3}-[0-9a-f]{12}");
  std::set<std::string> seen;
  for (int i = 0; i < 100; ++i) {
    const std::string uuid = newUuid();
    EXPECT_TRUE(std::regex_match(uuid, v4)) << uuid;
    seen.insert(uuid);
  }
  EXPECT_EQ(seen.size(), 100u);
}

// --- the store ------------------------------------------------------------------------------

class RunStoreTest : public ::testing::Test {
 protected:
  RunStoreTest() : db_(Database::open(dir_.path())), store_(db_) {}

  std::int64_t rows(const std::string& table, std::int64_t run) {
    Statement count(db_.connection(), "SELECT count(*) FROM " + table + " WHERE run_id = ?");
    count.bind(1, run);
    count.step();
    return count.integer(0);
  }

  /// Begins `record`'s run and journals its samples in chunks of `chunkScans`.
  std::int64_t journal(const RunRecord& record, std::size_t chunkScans) {
    const std::int64_t run = store_.beginRun(record.header, test::sampleChannels());
    const std::size_t scans = record.scanCount();
    std::vector<std::vector<std::uint32_t>> buffers;
    std::vector<JournalChunk> chunks;
    for (std::size_t first = 0; first < scans; first += chunkScans) {
      const std::size_t n = std::min(chunkScans, scans - first);
      buffers.push_back(interleaved(first, n));
      chunks.push_back({static_cast<std::int64_t>(first), n, buffers.back().data()});
    }
    store_.appendChunks(run, chunks);
    return run;
  }

  test::ScratchDir dir_;
  Database db_;
  RunStore store_;
};

TEST_F(RunStoreTest, BeginJournalFinalizeLoadRoundTripsEverything) {
  RunRecord shot = sampleRun();
  shot.id = journal(shot, 64);
  EXPECT_EQ(rows("chunks", shot.id), (2500 + 63) / 64);
  store_.finalize(shot);

  const RunRecord loaded = store_.load(shot.id);
  EXPECT_EQ(loaded.id, shot.id);
  test::expectSameRun(loaded, shot);
  EXPECT_EQ(loaded.scanCount(), test::kSampleScans);
  EXPECT_EQ(rows("chunks", shot.id), 0) << "finalize moves the chunks into the channels";
  EXPECT_TRUE(std::regex_match(loaded.header.uuid, std::regex("[0-9a-f-]{36}")));
  EXPECT_EQ(db_.connection().scalarText("SELECT writer_pid FROM runs"), std::to_string(::getpid()));
  EXPECT_EQ(db_.connection().scalarInteger("SELECT writer_started FROM runs"),
            WriterIdentity::self().startTicks);
}

TEST_F(RunStoreTest, FinalizeFromTheJournalAloneEqualsTheChunks) {
  const RunRecord shot = sampleRun();
  for (const bool withChannels : {true, false}) {
    SCOPED_TRACE(withChannels ? "channels without samples" : "no channels in the record");
    RunRecord ending = shot;
    ending.header.uuid.clear();
    ending.id = journal(shot, 100);
    if (withChannels) {
      for (auto& channel : ending.channels) {
        channel.raw.clear();
      }
    } else {
      ending.channels.clear();
    }
    store_.finalize(ending);
    const RunRecord loaded = store_.load(ending.id);
    ASSERT_EQ(loaded.channels.size(), 4u);
    for (std::size_t c = 0; c < 4; ++c) {
      EXPECT_TRUE(test::sameSamples(loaded.channels[c].raw, shot.channels[c].raw));
    }
    EXPECT_EQ(loaded.status, RunStatus::Complete);
  }
}

TEST_F(RunStoreTest, AGapInTheJournalIsRefusedNamingTheMissingScans) {
  RunRecord shot = sampleRun(448);
  shot.id = store_.beginRun(shot.header, test::sampleChannels());
  std::vector<std::vector<std::uint32_t>> buffers;
  std::vector<JournalChunk> chunks;
  for (const std::int64_t first : {0, 128, 192, 320, 384}) {  // 64–127 and 256–319 missing
    buffers.push_back(interleaved(static_cast<std::uint64_t>(first), 64));
    chunks.push_back({first, 64, buffers.back().data()});
  }
  store_.appendChunks(shot.id, chunks);
  RunRecord ending = shot;
  ending.channels.clear();
  try {
    store_.finalize(ending);
    FAIL() << "a run with a gap in its journal was finalized";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("missing scans 64-127, 256-319"), std::string::npos)
        << e.what();
    EXPECT_NE(e.hint().find("record in memory"), std::string::npos) << e.hint();
  }
  EXPECT_EQ(db_.connection().scalarText("SELECT status FROM runs"), "acquiring")
      << "nothing of it was written";
  // Viewed before it is finished, the run shows the scans before the first gap and says so.
  const RunRecord partial = store_.load(shot.id);
  EXPECT_EQ(partial.scanCount(), 64u);
  for (std::size_t c = 0; c < partial.channels.size(); ++c) {
    for (std::size_t i = 0; i < 64; ++i) {
      ASSERT_EQ(partial.channels[c].raw[i], shot.channels[c].raw[i]) << c << " " << i;
    }
  }
  ASSERT_FALSE(partial.events.empty());
  EXPECT_EQ(partial.events.back().kind, "journal_gap");
  EXPECT_NE(partial.events.back().message.find("scans 64-127 were never journaled"),
            std::string::npos)
      << partial.events.back().message;
  EXPECT_EQ(rows("chunks", shot.id), 5);
  store_.finalize(shot);  // the whole shot from memory
  test::expectSameRun(store_.load(shot.id), shot);
}

TEST_F(RunStoreTest, AnUnfinishedRunLoadsFromItsChunks) {
  const RunRecord shot = sampleRun();
  const std::int64_t run = journal(shot, 333);
  const RunRecord loaded = store_.load(run);
  EXPECT_EQ(loaded.status, RunStatus::Acquiring);
  ASSERT_EQ(loaded.channels.size(), 4u);
  for (std::size_t c = 0; c < 4; ++c) {
    test::expectSameChannel(loaded.channels[c], shot.channels[c]);
  }
  const auto listed = store_.list({});
  ASSERT_EQ(listed.size(), 1u);
  EXPECT_EQ(listed[0].scans, 2500);
}

TEST_F(RunStoreTest, FinalizeRefusesAFinalizedRunAndChannelsNotTheRunsOwn) {
  RunRecord shot = sampleRun(10);
  shot.id = journal(shot, 10);
  RunRecord renamed = shot;
  renamed.channels[1].name = "P3";
  EXPECT_THROW(store_.finalize(renamed), InputError);
  RunRecord stillAcquiring = shot;
  stillAcquiring.status = RunStatus::Acquiring;
  EXPECT_THROW(store_.finalize(stillAcquiring), InputError);
  store_.finalize(shot);
  try {
    store_.finalize(shot);
    FAIL() << "a finalized run was written again";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("already finalized (complete)"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(store_.appendChunks(shot.id, {}), Error) << "no chunks after the end";
}

TEST_F(RunStoreTest, ChannelsThatArrivedAsValuesRoundTrip) {
  RunRecord imported = sampleRun(0);
  imported.channels.resize(2);
  imported.channels[0].values = {1.5, -2.25, 1e-300, 6.02e23};
  imported.channels[1].values = {0, 0, 0, 7};
  const std::int64_t id = store_.insertRun(imported);
  test::expectSameRun(store_.load(id), imported);
  EXPECT_EQ(store_.list({})[0].scans, 4);
}

// --- the runs list --------------------------------------------------------------------------

struct Spec {
  const char* started;
  const char* operatorName;
  const char* bag;
  const char* target;
  std::optional<double> standoffM;
  double pressureGaugePa;
  RunStatus status;
  std::vector<std::string> tags;
  const char* notes;
};

// Index: 0 … 6. The expected matches of each filter below are read off this table.
const std::vector<Spec> kRuns = {
    {"2026-11-03T10:00:00.000Z",
     "jdoe",
     "BAG-A",
     "plate-10",
     0.05,
     3e5,
     RunStatus::Complete,
     {"baseline"},
     "first of the series"},
    {"2026-11-20T10:00:00.000Z",
     "asmith",
     "BAG-A",
     "plate-20",
     0.10,
     4e5,
     RunStatus::Complete,
     {"standoff-series"},
     "windy"},
    {"2026-12-01T08:00:00.000Z",
     "jdoe",
     "BAG-B",
     "plate-20",
     0.15,
     5e5,
     RunStatus::Misfire,
     {"standoff-series", "repeat"},
     "diaphragm did not burst"},
    {"2026-12-05T09:00:00.000Z",
     "jdoe",
     "BAG-B",
     "plate-10",
     0.20,
     2e5,
     RunStatus::Aborted,
     {},
     "stopped at 100% of the fill"},
    {"2026-12-10T09:30:00.000Z",
     "mlee",
     "BAG-C",
     "dummy",
     std::nullopt,
     1e5,
     RunStatus::Fault,
     {"calibration"},
     "no standoff: bench test"},
    {"2026-12-11T14:00:00.000Z",
     "asmith",
     "BAG-C",
     "plate-10",
     0.10,
     4.5e5,
     RunStatus::Complete,
     {"standoff-series"},
     ""},
    {"2027-01-02T10:00:00.000Z",
     "mlee",
     "BAG-A",
     "plate-20",
     0.25,
     3.5e5,
     RunStatus::Interrupted,
     {"repeat"},
     "power cut"},
};

class RunsList : public RunStoreTest {
 protected:
  void SetUp() override {
    for (const Spec& spec : kRuns) {
      RunRecord run = sampleRun(8);
      run.header.startedUtc = spec.started;
      run.header.operatorName = spec.operatorName;
      run.header.setup = test::sampleSetup(spec.bag, spec.target, 0, spec.pressureGaugePa);
      if (spec.standoffM) {
        run.header.setup["target"]["standoff_m"] = *spec.standoffM;
      } else {
        run.header.setup["target"].erase("standoff_m");
      }
      run.header.tags = spec.tags;
      run.header.notes = spec.notes;
      run.status = spec.status;
      ids_.push_back(store_.insertRun(run));
    }
  }

  /// The indexes into kRuns of what `filter` lists, in the order listed.
  std::vector<int> listed(const RunFilter& filter) {
    std::vector<int> indexes;
    for (const auto& summary : store_.list(filter)) {
      indexes.push_back(
          static_cast<int>(std::find(ids_.begin(), ids_.end(), summary.id) - ids_.begin()));
    }
    return indexes;
  }
  /// The same, sorted by index (for filters whose order is not under test).
  std::vector<int> matches(RunFilter filter) {
    filter.sortBy = RunFilter::SortKey::Started;
    filter.descending = false;
    EXPECT_EQ(store_.count(filter), static_cast<std::int64_t>(listed(filter).size()));
    return listed(filter);
  }

  std::vector<std::int64_t> ids_;
};

using Indexes = std::vector<int>;

TEST_F(RunsList, ByDateRange) {
  RunFilter f;
  f.fromUtc = "2026-12";
  EXPECT_EQ(matches(f), (Indexes{2, 3, 4, 5, 6}));
  f = {};
  f.toUtc = "2026-12";
  EXPECT_EQ(matches(f), (Indexes{0, 1}));
  f.fromUtc = "2026-11-15";
  f.toUtc = "2026-12-06";
  EXPECT_EQ(matches(f), (Indexes{1, 2, 3}));
}

TEST_F(RunsList, ByOperatorBagTargetAndStatus) {
  RunFilter f;
  f.operatorName = "jdoe";
  EXPECT_EQ(matches(f), (Indexes{0, 2, 3}));
  f = {};
  f.bag = "BAG-A";
  EXPECT_EQ(matches(f), (Indexes{0, 1, 6}));
  f = {};
  f.target = "plate-10";
  EXPECT_EQ(matches(f), (Indexes{0, 3, 5}));
  f = {};
  f.status = RunStatus::Complete;
  EXPECT_EQ(matches(f), (Indexes{0, 1, 5}));
  f.status = RunStatus::Interrupted;
  EXPECT_EQ(matches(f), (Indexes{6}));
  f = {};
  f.operatorName = "jdoe";
  f.status = RunStatus::Complete;
  EXPECT_EQ(matches(f), (Indexes{0})) << "filters combine with AND";
}

TEST_F(RunsList, ByStandoffRangeInclusiveAndNeverARunWithoutStandoff) {
  RunFilter f;
  f.standoffMinM = 0.10;
  f.standoffMaxM = 0.20;
  EXPECT_EQ(matches(f), (Indexes{1, 2, 3, 5}));
  f = {};
  f.standoffMinM = 0.2;
  EXPECT_EQ(matches(f), (Indexes{3, 6}));
  f = {};
  f.standoffMaxM = 1.0;
  EXPECT_EQ(matches(f), (Indexes{0, 1, 2, 3, 5, 6}));
}

TEST_F(RunsList, ByTagIsAWholeTag) {
  RunFilter f;
  f.tag = "standoff-series";
  EXPECT_EQ(matches(f), (Indexes{1, 2, 5}));
  f.tag = "repeat";
  EXPECT_EQ(matches(f), (Indexes{2, 6}));
  f.tag = "series";
  EXPECT_EQ(matches(f), (Indexes{}));
}

TEST_F(RunsList, ByFreeTextInNotesTagsOperatorBagTargetAndUuid) {
  RunFilter f;
  f.text = "series";  // notes of 0, tags of 1, 2, 5
  EXPECT_EQ(matches(f), (Indexes{0, 1, 2, 5}));
  f.text = "BURST";  // case-insensitive
  EXPECT_EQ(matches(f), (Indexes{2}));
  f.text = "smith";
  EXPECT_EQ(matches(f), (Indexes{1, 5}));
  f.text = "bag-c";
  EXPECT_EQ(matches(f), (Indexes{4, 5}));
  f.text = "plate-2";
  EXPECT_EQ(matches(f), (Indexes{1, 2, 6}));
  f.text = store_.load(ids_[3]).header.uuid.substr(0, 13);
  EXPECT_EQ(matches(f), (Indexes{3}));
  f.text = "100%";  // % and _ are literal, not wildcards
  EXPECT_EQ(matches(f), (Indexes{3}));
  f.text = "_";
  EXPECT_EQ(matches(f), (Indexes{}));
  f.text = "%";
  EXPECT_EQ(matches(f), (Indexes{3}));
}

TEST_F(RunsList, TextThatLooksLikeSqlMatchesNothingAndBreaksNothing) {
  for (const std::string attack : {"x' OR '1'='1", "'; DROP TABLE runs; --", "\") OR 1=1 --"}) {
    SCOPED_TRACE(attack);
    RunFilter f;
    f.text = attack;
    EXPECT_EQ(matches(f), (Indexes{}));
    f = {};
    f.operatorName = attack;
    EXPECT_EQ(matches(f), (Indexes{}));
    f = {};
    f.tag = attack;
    EXPECT_EQ(matches(f), (Indexes{}));
  }
  EXPECT_EQ(store_.count({}), 7);
  EXPECT_EQ(db_.integrityCheck(), "ok");
}

TEST_F(RunsList, SortsByEveryKeyWithTheIdBreakingTies) {
  RunFilter f;
  f.descending = false;
  f.sortBy = RunFilter::SortKey::Started;
  EXPECT_EQ(listed(f), (Indexes{0, 1, 2, 3, 4, 5, 6}));
  f.descending = true;
  EXPECT_EQ(listed(f), (Indexes{6, 5, 4, 3, 2, 1, 0})) << "newest first";
  f.descending = false;
  f.sortBy = RunFilter::SortKey::Standoff;  // none first, ties (0.10) by id
  EXPECT_EQ(listed(f), (Indexes{4, 0, 1, 5, 2, 3, 6}));
  f.sortBy = RunFilter::SortKey::Operator;
  EXPECT_EQ(listed(f), (Indexes{1, 5, 0, 2, 3, 4, 6}));
  f.sortBy = RunFilter::SortKey::Bag;
  EXPECT_EQ(listed(f), (Indexes{0, 1, 6, 2, 3, 4, 5}));
  f.sortBy = RunFilter::SortKey::Target;
  EXPECT_EQ(listed(f), (Indexes{4, 0, 3, 5, 1, 2, 6}));
  f.sortBy = RunFilter::SortKey::Status;
  EXPECT_EQ(listed(f), (Indexes{3, 0, 1, 5, 4, 6, 2}));
  f.sortBy = RunFilter::SortKey::Pressure;
  f.descending = true;
  EXPECT_EQ(listed(f), (Indexes{2, 5, 1, 6, 0, 3, 4}));
}

TEST_F(RunsList, PagesWithLimitAndOffsetWhileCountCountsAll) {
  RunFilter f;
  f.descending = false;
  f.limit = 3;
  EXPECT_EQ(listed(f), (Indexes{0, 1, 2}));
  f.offset = 3;
  EXPECT_EQ(listed(f), (Indexes{3, 4, 5}));
  f.offset = 6;
  EXPECT_EQ(listed(f), (Indexes{6}));
  f.offset = 7;
  EXPECT_EQ(listed(f), (Indexes{}));
  EXPECT_EQ(store_.count(f), 7) << "count ignores paging";
  f.status = RunStatus::Complete;
  EXPECT_EQ(store_.count(f), 3);
}

TEST_F(RunsList, ARowHasTheBrowsersColumns) {
  const auto rows = store_.list({});
  ASSERT_EQ(rows.size(), 7u);
  const RunSummary& r = rows[1];  // newest first: index 5
  EXPECT_EQ(r.id, ids_[5]);
  EXPECT_EQ(r.startedUtc, "2026-12-11T14:00:00.000Z");
  EXPECT_EQ(r.operatorName, "asmith");
  EXPECT_EQ(r.status, RunStatus::Complete);
  EXPECT_EQ(r.bag, "BAG-C");
  EXPECT_EQ(r.target, "plate-10");
  EXPECT_EQ(r.standoffM, 0.10);
  EXPECT_EQ(r.reservoirPressureGaugePa, 4.5e5);
  EXPECT_EQ(r.orificeDiameterM, 0.0127);
  EXPECT_EQ(r.sampleRateHz, 5000);
  EXPECT_EQ(r.scans, 8);
  EXPECT_EQ(r.tags, (std::vector<std::string>{"standoff-series"}));
  EXPECT_EQ(r.uuid, store_.load(ids_[5]).header.uuid);
  EXPECT_FALSE(r.peakVelocityMS);
  EXPECT_FALSE(rows[2].standoffM) << "index 4 has no standoff";
}

TEST_F(RunsList, PeakVelocityAndScoreComeFromTheLatestDerivedResult) {
  DerivedRecord older{
      0,        "",     "ats_analysis 0.1.0",
      "CFC180", "j211", {{"peak_target_velocity_m_s", 9.5}, {"iso18571", {{"velocity", 0.5}}}}};
  DerivedRecord newer{0,
                      "",
                      "ats_analysis 0.2.0",
                      "CFC180",
                      "iso6487",
                      {{"peak_target_velocity_m_s", 7.25}, {"iso18571", {{"velocity", 0.91}}}}};
  DerivedRecord noScore{0,       "",     "ats_analysis 0.2.0",
                        "CFC60", "j211", {{"peak_target_velocity_m_s", 3.0}}};
  store_.storeDerived(ids_[1], older);
  store_.storeDerived(ids_[1], newer);
  store_.storeDerived(ids_[2], noScore);
  RunFilter f;
  f.sortBy = RunFilter::SortKey::PeakVelocity;
  f.descending = true;
  EXPECT_EQ(listed(f), (Indexes{1, 2, 6, 5, 4, 3, 0})) << "velocities first, then by id";
  const auto rows = store_.list(f);
  EXPECT_EQ(rows[0].peakVelocityMS, 7.25);
  EXPECT_EQ(rows[0].score, 0.91);
  EXPECT_EQ(rows[1].peakVelocityMS, 3.0);
  EXPECT_FALSE(rows[1].score);

  const auto stored = store_.derived(ids_[1]);
  ASSERT_EQ(stored.size(), 2u);
  EXPECT_EQ(stored[1].producer, "ats_analysis 0.2.0");
  EXPECT_EQ(stored[1].filterClass, "CFC180");
  EXPECT_EQ(stored[1].filterVariant, "iso6487");
  EXPECT_EQ(stored[1].metrics, newer.metrics);
  EXPECT_TRUE(std::regex_match(stored[1].createdUtc, std::regex(R"(\d{4}-.*Z)")));
}

// --- overlays, deleting, editing ------------------------------------------------------------

TEST_F(RunStoreTest, OverlayHasTheNamedChannelsOfEachRun) {
  const RunRecord a = sampleRun(300);
  RunRecord b = sampleRun(200);
  std::reverse(b.channels[2].raw.begin(), b.channels[2].raw.end());
  const std::int64_t idA = store_.insertRun(a);
  const std::int64_t idB = store_.insertRun(b);

  const auto overlay = store_.loadOverlay({idB, idA}, {"ACC", "P2"});
  ASSERT_EQ(overlay.size(), 2u);
  EXPECT_EQ(overlay[0].id, idB);
  ASSERT_EQ(overlay[0].channels.size(), 2u);
  EXPECT_EQ(overlay[0].channels[0].name, "P2") << "in the run's channel order";
  test::expectSameChannel(overlay[0].channels[1], b.channels[2]);
  test::expectSameChannel(overlay[1].channels[0], a.channels[1]);
  EXPECT_EQ(overlay[1].header.setup, a.header.setup);
  EXPECT_EQ(store_.loadOverlay({idA}, {})[0].channels.size(), 4u) << "no names: all channels";

  try {
    store_.loadOverlay({idA}, {"P2", "VEL"});
    FAIL() << "a channel the run lacks was not reported";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::NotFound);
    EXPECT_NE(std::string(e.what()).find("has no channel 'VEL'"), std::string::npos) << e.what();
  }
}

TEST_F(RunStoreTest, RemoveDeletesTheRunAndEverythingItOwns) {
  const RunRecord shot = sampleRun(100);
  const std::int64_t keep = store_.insertRun(shot);
  const std::int64_t doomed = journal(shot, 10);  // chunks too
  store_.addEvent(doomed, {"", 5, "warning", "test event"});
  store_.setNotes(doomed, "to be deleted", "kim");
  store_.storeDerived(doomed, {0, "", "p", "CFC180", "j211", {{"peak_target_velocity_m_s", 1}}});
  store_.storePrediction(doomed, {0, "", "model 1", {{"a", 1}}, {"t_s"}, {0.0, 1.0}, {}});
  RunRecord ending = shot;
  ending.id = doomed;
  ending.channels.clear();
  store_.finalize(ending);  // events, counters, checklist

  const std::vector<std::string> tables = {"channels",  "chunks",      "events",  "counters",
                                           "checklist", "predictions", "derived", "audit"};
  EXPECT_GT(rows("events", doomed), 0);
  EXPECT_GT(rows("audit", doomed), 0);
  store_.remove(doomed);
  for (const auto& table : tables) {
    EXPECT_EQ(rows(table, doomed), 0) << table;
    EXPECT_EQ(db_.connection().scalarInteger("SELECT count(*) FROM " + table +
                                             " WHERE run_id NOT IN (SELECT id FROM runs)"),
              0)
        << "orphans in " << table;
  }
  EXPECT_EQ(rows("channels", keep), 4) << "another run is untouched";
  EXPECT_EQ(rows("events", keep), 3);
  EXPECT_THROW(store_.load(doomed), Error);
}

TEST_F(RunStoreTest, NotesAndTagEditsLeaveAnAuditTrail) {
  const std::int64_t run = store_.insertRun(sampleRun(4));
  store_.setNotes(run, "diaphragm replaced", "kim");
  store_.setNotes(run, "diaphragm replaced", "kim");  // no change: no row
  store_.setTags(run, {"baseline", "rejected"}, "lee");
  store_.setNotes(run, "diaphragm replaced twice", "lee");

  const RunRecord loaded = store_.load(run);
  EXPECT_EQ(loaded.header.notes, "diaphragm replaced twice");
  EXPECT_EQ(loaded.header.tags, (std::vector<std::string>{"baseline", "rejected"}));
  const auto trail = store_.audit(run);
  ASSERT_EQ(trail.size(), 3u);
  EXPECT_EQ(trail[0].field, "notes");
  EXPECT_EQ(trail[0].editor, "kim");
  EXPECT_EQ(trail[0].before, "baseline shot, new diaphragm");
  EXPECT_EQ(trail[0].after, "diaphragm replaced");
  EXPECT_EQ(trail[1].field, "tags");
  EXPECT_EQ(trail[1].editor, "lee");
  EXPECT_EQ(trail[1].before, R"(["baseline","standoff-series"])");
  EXPECT_EQ(trail[1].after, R"(["baseline","rejected"])");
  EXPECT_EQ(trail[2].before, "diaphragm replaced");
  for (const auto& entry : trail) {
    EXPECT_TRUE(std::regex_match(entry.utc, std::regex(R"(\d{4}-\d\d-\d\dT.*Z)"))) << entry.utc;
  }
  RunFilter byTag;
  byTag.tag = "rejected";
  EXPECT_EQ(store_.count(byTag), 1) << "the list sees the new tags";
}

TEST_F(RunStoreTest, AMissingRunIsNotFoundWithWhereToLook) {
  const std::int64_t missing = 4242;
  RunRecord ending = sampleRun(1);
  ending.id = missing;
  const std::vector<std::pair<const char*, std::function<void()>>> calls = {
      {"load", [&] { store_.load(missing); }},
      {"finalize", [&] { store_.finalize(ending); }},
      {"appendChunks", [&] { store_.appendChunks(missing, {}); }},
      {"remove", [&] { store_.remove(missing); }},
      {"addEvent", [&] { store_.addEvent(missing, {}); }},
      {"setNotes", [&] { store_.setNotes(missing, "x", "kim"); }},
      {"setTags", [&] { store_.setTags(missing, {"x"}, "kim"); }},
      {"audit", [&] { store_.audit(missing); }},
      {"storeDerived", [&] { store_.storeDerived(missing, {}); }},
      {"derived", [&] { store_.derived(missing); }},
      {"storePrediction", [&] { store_.storePrediction(missing, {}); }},
      {"predictions", [&] { store_.predictions(missing); }},
      {"loadOverlay", [&] { store_.loadOverlay({missing}, {}); }},
  };
  for (const auto& [name, call] : calls) {
    SCOPED_TRACE(name);
    try {
      call();
      ADD_FAILURE() << "no error for a missing run";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), Error::Kind::NotFound);
      EXPECT_NE(std::string(e.what()).find("run 4242 does not exist"), std::string::npos)
          << e.what();
      EXPECT_EQ(e.hint(), "ats runs list shows the stored runs");
    }
  }
}

TEST_F(RunStoreTest, PredictionsRoundTripWithTheirSeries) {
  const std::int64_t run = store_.insertRun(sampleRun(4));
  PredictionRecord p;
  p.modelVersion = "ats_model 0.1.0";
  p.parameters = {{"case", "standoff_100mm"}, {"discharge_coefficient", 0.61}};
  p.columns = {"t_s", "p_bag_Pa", "v_target_m_s"};
  p.series = {0.0, 0.0, 0.0, 1e-4, 1234.5, 0.01, 2e-4, 2469.0, -0.02};
  p.summary = {{"peak_velocity_m_s", 7.1}};
  p.createdUtc = "2026-12-12T10:00:00.000Z";
  const std::int64_t first = store_.storePrediction(run, p);
  p.modelVersion = "ats_model 0.2.0";
  p.series.clear();
  p.columns.clear();
  const std::int64_t second = store_.storePrediction(run, p);
  const auto stored = store_.predictions(run);
  ASSERT_EQ(stored.size(), 2u);
  EXPECT_EQ(stored[0].id, first);
  EXPECT_EQ(stored[0].createdUtc, "2026-12-12T10:00:00.000Z");
  EXPECT_EQ(stored[0].modelVersion, "ats_model 0.1.0");
  EXPECT_EQ(stored[0].parameters, p.parameters);
  EXPECT_EQ(stored[0].columns, (std::vector<std::string>{"t_s", "p_bag_Pa", "v_target_m_s"}));
  EXPECT_EQ(stored[0].series,
            (std::vector<double>{0.0, 0.0, 0.0, 1e-4, 1234.5, 0.01, 2e-4, 2469.0, -0.02}));
  EXPECT_EQ(stored[0].summary, p.summary);
  EXPECT_EQ(stored[1].id, second);
  EXPECT_TRUE(stored[1].series.empty());

  PredictionRecord ragged = p;
  ragged.columns = {"t_s", "p_bag_Pa"};
  ragged.series = {0.0, 1.0, 2.0};
  EXPECT_THROW(store_.storePrediction(run, ragged), InputError);
}

TEST_F(RunStoreTest, SensorsAreUpsertedBySerial) {
  store_.upsertSensor({"P2-0932", "PCB 113B24", "pressure", 7.25e-5, "2026-03-01", "2027-03-01"});
  store_.upsertSensor({"A-22", "PCB 350C23", "acceleration", 1.02e-3, "2026-01-10", "2027-01-10"});
  store_.upsertSensor({"P2-0932", "PCB 113B24", "pressure", 7.31e-5, "2026-12-01", "2027-12-01"});
  const auto sensors = store_.sensors();
  ASSERT_EQ(sensors.size(), 2u);
  EXPECT_EQ(sensors[0].serial, "A-22");
  EXPECT_EQ(sensors[0].model, "PCB 350C23");
  EXPECT_EQ(sensors[1].serial, "P2-0932");
  EXPECT_EQ(sensors[1].sensitivityVPerSi, 7.31e-5);
  EXPECT_EQ(sensors[1].calibrationDate, "2026-12-01");
  EXPECT_EQ(sensors[1].calibrationDueDate, "2027-12-01");
  EXPECT_EQ(sensors[1].quantity, "pressure");
}

}  // namespace
}  // namespace ats::db
