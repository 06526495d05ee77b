// The run's HTML report: one self-contained page (no scripts, no external files) with the plots,
// the setup, checklist, metrics, ratings, events and counters; user text escaped; anomaly
// counters highlighted; written atomically. Plus the plot maths: 1-2-5 ticks and decimation.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <regex>
#include <sstream>

#include <gtest/gtest.h>

#include "model/error.h"
#include "model/units.h"
#include "rig/shot_products.h"
#include "tests/db/sample_run.h"
#include "tests/support/cases.h"
#include "tests/support/simulated_run.h"

namespace ats::rig {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

/// A stored-looking simulated shot with everything a report shows, made once.
const db::RunRecord& reportedRun() {
  static const db::RunRecord run = [] {
    db::RunRecord r = test::simulatedRun(3);
    r.id = 7;
    r.header.uuid = "5b0c7a36-1f0e-4c2a-9d5e-2f4f3b8f1a77";
    r.header.operatorName = "J. Doe";
    r.header.setup["operator"] = "J. Doe";
    r.header.setup["bag"]["case"] = test::configPath("bag_a_ats.case.json");
    r.header.notes = "standoff series, shot 1";
    r.counters = {{"overruns", 0}, {"saturated.P1", 0}, {"scans", 3000}};
    r.checklist = json::array({{{"id", "daq"},
                                {"title", "DAQ present and streaming"},
                                {"state", "pass"},
                                {"value", "5000 Hz"},
                                {"message", ""},
                                {"acknowledged_by", ""}},
                               {{"id", "calibration"},
                                {"title", "Sensor calibration"},
                                {"state", "warn"},
                                {"value", "ACC-LW4418 due 2027-05-02"},
                                {"message", "calibration due within 30 days: book it"},
                                {"acknowledged_by", "A. Engineer"},
                                {"acknowledged_utc", "2026-12-12T09:40:00.000Z"}}});
    r.events = {{"2026-12-12T09:41:07.123Z", -1, "state", "ARMED"},
                {"2026-12-12T09:41:08.000Z", *r.fireScan, "fire", "fire line active"}};
    return r;
  }();
  return run;
}

const ShotProducts& reportedProducts() {
  static const ShotProducts products =
      computeProducts(reportedRun(), test::shippedCase("bag_a_ats.case.json"));
  return products;
}

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string reportOf(const db::RunRecord& run, const ShotProducts& products) {
  db::test::ScratchDir dir;
  const std::string path = dir.path("run.html");
  writeReport(run, products, path);
  return readFile(path);
}

std::size_t occurrences(const std::string& text, const std::string& what) {
  std::size_t count = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1))
    ++count;
  return count;
}

bool contains(const std::string& text, const std::string& what) {
  return text.find(what) != std::string::npos;
}

std::string twoDecimals(double value) {
  std::ostringstream out;
  out.setf(std::ios::fixed);
  out.precision(2);
  out << value;
  return out.str();
}

// --- the page

TEST(ReportHtml, IsOneSelfContainedPageWithThePlotsAndTheRunsText) {
  ASSERT_TRUE(reportedProducts().analysis && reportedProducts().prediction);
  const std::string html = reportOf(reportedRun(), reportedProducts());
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_TRUE(contains(html, "</html>"));
  EXPECT_GE(occurrences(html, "<svg"), 3u);
  EXPECT_EQ(occurrences(html, "<svg"), occurrences(html, "</svg>"));
  EXPECT_TRUE(contains(html, "run 7")) << "the run id";
  EXPECT_TRUE(contains(html, reportedRun().header.uuid));
  EXPECT_TRUE(contains(html, "J. Doe")) << "the operator";
  // Self-contained and static: no scripts, no links to other files, prints on A4.
  EXPECT_FALSE(contains(html, "<script"));
  EXPECT_FALSE(contains(html, "src="));
  EXPECT_FALSE(contains(html, "href="));
  EXPECT_TRUE(contains(html, "size:A4"));
  // Lab units on the axes, the model beside the measurement.
  for (const char* label : {"pressure (psig)", "acceleration (g)", "velocity (ft/s)",
                            "time from T0 (ms)", "P1 model", "P2 model", "P2 measured"})
    EXPECT_TRUE(contains(html, label)) << label;
}

TEST(ReportHtml, PlotsAreDownsampledPolylines) {
  const std::string html = reportOf(reportedRun(), reportedProducts());
  const std::regex points("points=\"([^\"]*)\"");
  std::size_t polylines = 0;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), points);
       it != std::sregex_iterator(); ++it) {
    ++polylines;
    const std::string list = (*it)[1];
    const std::size_t n = occurrences(list, " ") + 1;
    EXPECT_LE(n, 1500u);
    EXPECT_GT(n, 100u) << "a curve of a 5 kHz shot has more than 100 points on screen";
  }
  // P1, P2 measured and model; acceleration; velocity measured and model.
  EXPECT_GE(polylines, 7u);
}

TEST(ReportHtml, EscapesWhatTheUserTyped) {
  db::RunRecord run = reportedRun();
  run.header.notes = "<script>alert(\"x\")</script> & \"quotes\"";
  run.header.setup["bag"]["id"] = "Bag <A> & 'B'";
  const std::string html = reportOf(run, reportedProducts());
  EXPECT_TRUE(
      contains(html, "&lt;script&gt;alert(&quot;x&quot;)&lt;/script&gt; &amp; &quot;quotes&quot;"))
      << "the notes, escaped";
  EXPECT_TRUE(contains(html, "Bag &lt;A&gt; &amp; &#39;B&#39;"));
  EXPECT_FALSE(contains(html, "<script"));
  EXPECT_FALSE(contains(html, "<A>"));
}

TEST(ReportHtml, HighlightsNonZeroAnomalyCountersOnly) {
  db::RunRecord run = reportedRun();
  run.counters["overruns"] = 1;
  const std::string html = reportOf(run, reportedProducts());
  EXPECT_TRUE(contains(html, "<tr class=\"anomaly\"><td>overruns</td><td class=\"num\">1</td>"));
  EXPECT_TRUE(contains(html, "<tr><td>saturated.P1</td><td class=\"num\">0</td>"));
  EXPECT_TRUE(contains(html, "<tr><td>scans</td><td class=\"num\">3000</td>"));

  const std::string clean = reportOf(reportedRun(), reportedProducts());
  EXPECT_TRUE(contains(clean, "<tr><td>overruns</td><td class=\"num\">0</td>"));
}

TEST(ReportHtml, ListsTheChecklistWithItsAcknowledgement) {
  const std::string html = reportOf(reportedRun(), reportedProducts());
  EXPECT_TRUE(contains(html, "Sensor calibration"));
  EXPECT_TRUE(contains(html, "<td class=\"state-warn\">warn</td>"));
  EXPECT_TRUE(contains(html, "<td class=\"state-pass\">pass</td>"));
  EXPECT_TRUE(contains(html, "calibration due within 30 days: book it"));
  EXPECT_TRUE(contains(html, "A. Engineer, 2026-12-12T09:40:00.000Z"));
}

TEST(ReportHtml, ShowsTheResultInLabUnitsWithSiAndTheRatings) {
  const ShotProducts& p = reportedProducts();
  const std::string html = reportOf(reportedRun(), p);
  const double v = p.analysis->metrics.peakTargetVelocityMS;
  EXPECT_TRUE(contains(html, twoDecimals(v / units::kMetrePerFoot) + " ft/s"));
  EXPECT_TRUE(contains(
      html, twoDecimals(p.prediction->peakTargetVelocityMS / units::kMetrePerFoot) + " ft/s"));
  EXPECT_TRUE(contains(html, "m/s)"));
  EXPECT_TRUE(contains(html, "ISO 18571"));
  EXPECT_TRUE(contains(html, p.prediction->velocityRating.grade()));
  EXPECT_TRUE(contains(html, "psig ("));
  EXPECT_TRUE(contains(html, " kPa)"));
  // The events, with their time from T0.
  EXPECT_TRUE(contains(html, "fire line active"));
  EXPECT_TRUE(contains(html, "ms from T0"));
}

TEST(ReportHtml, AMisfireStillGetsAReportWithItsProblemAndTheRecordedChannels) {
  db::RunRecord run = reportedRun();
  run.status = db::RunStatus::Misfire;
  for (auto& c : run.channels) {
    if (c.role != "fire_loopback")
      std::fill(c.raw.begin(), c.raw.end(), c.raw.at(static_cast<std::size_t>(*run.fireScan)));
  }
  const ShotProducts p = computeProducts(run, test::shippedCase("bag_a_ats.case.json"));
  ASSERT_FALSE(p.analysis.has_value());
  const std::string html = reportOf(run, p);
  EXPECT_TRUE(contains(html, "no T0: "));
  EXPECT_TRUE(contains(html, "misfire"));
  EXPECT_TRUE(contains(html, "as recorded"));
  EXPECT_TRUE(contains(html, "time from the fire command (ms)"));
  EXPECT_GE(occurrences(html, "<svg"), 2u);
}

// --- the file

TEST(ReportFile, AFolderThatDoesNotExistIsAnErrorNamingThePath) {
  db::test::ScratchDir dir;
  const std::string path = (dir.dir() / "no-such-folder" / "run-7.html").string();
  try {
    writeReport(reportedRun(), reportedProducts(), path);
    FAIL() << "a report was written into a folder that does not exist";
  } catch (const Error& e) {
    EXPECT_TRUE(contains(e.what(), path)) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir.dir() / "no-such-folder"));
}

TEST(ReportFile, ReplacesAnOldReportAndLeavesNoTemporaryFile) {
  db::test::ScratchDir dir;
  const std::string path = dir.path("run-7.html");
  {
    std::ofstream old(path);
    old << "old report";
  }
  writeReport(reportedRun(), reportedProducts(), path);
  EXPECT_EQ(readFile(path).rfind("<!DOCTYPE html>", 0), 0u);
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir.dir()))
    ++files;
  EXPECT_EQ(files, 1u);
}

// --- plot maths

TEST(ReportPlotMaths, TickStepsAreOneTwoOrFiveTimesAPowerOfTen) {
  EXPECT_DOUBLE_EQ(niceTickStep(10, 5), 2);
  EXPECT_DOUBLE_EQ(niceTickStep(10, 10), 1);
  EXPECT_DOUBLE_EQ(niceTickStep(7, 7), 1);
  EXPECT_DOUBLE_EQ(niceTickStep(1, 10), 0.1);
  EXPECT_DOUBLE_EQ(niceTickStep(0.37, 6), 0.1);  // 0.062 per interval → 0.1
  EXPECT_DOUBLE_EQ(niceTickStep(250, 6), 50);    // 41.7 → 50
  EXPECT_DOUBLE_EQ(niceTickStep(300, 6), 50);    // exactly 6 intervals of 50
  EXPECT_DOUBLE_EQ(niceTickStep(301, 6), 100);
  EXPECT_DOUBLE_EQ(niceTickStep(220, 10), 50);  // a 0.2 s plot in ms: 22 → 50
  EXPECT_DOUBLE_EQ(niceTickStep(12, 10), 2);
  EXPECT_DOUBLE_EQ(niceTickStep(0, 6), 1);
  EXPECT_DOUBLE_EQ(niceTickStep(-3, 6), 1);
  EXPECT_DOUBLE_EQ(niceTickStep(std::numeric_limits<double>::quiet_NaN(), 6), 1);
  // Never more intervals than asked for, over many spans.
  for (double span = 0.013; span < 5e4; span *= 1.37) {
    const double step = niceTickStep(span, 8);
    EXPECT_LE(span / step, 8 * (1 + 1e-9)) << span;
    EXPECT_GE(span / step, 8 / 2.5 * (1 - 1e-9)) << span;  // a step at most 2.5 × span / 8
  }
}

TEST(ReportPlotMaths, DecimationKeepsEveryPeakInOrder) {
  std::vector<double> values(10000, 0.0);
  for (std::size_t i = 0; i < values.size(); ++i)
    values[i] = std::sin(static_cast<double>(i) * 1e-3);
  values[4321] = 5;
  values[777] = -3;
  values[9000] = std::numeric_limits<double>::quiet_NaN();
  const std::vector<std::size_t> kept = plotDecimation(values, 0, values.size(), 1500);
  EXPECT_LE(kept.size(), 1500u);
  EXPECT_GT(kept.size(), 1000u);
  EXPECT_TRUE(std::is_sorted(kept.begin(), kept.end()));
  EXPECT_EQ(std::adjacent_find(kept.begin(), kept.end()), kept.end()) << "a scan twice";
  EXPECT_NE(std::find(kept.begin(), kept.end(), 4321u), kept.end());
  EXPECT_NE(std::find(kept.begin(), kept.end(), 777u), kept.end());
  EXPECT_EQ(std::find(kept.begin(), kept.end(), 9000u), kept.end()) << "a NaN was chosen";
  EXPECT_EQ(kept.front(), 0u);  // the first bucket's minimum: sin rises from 0

  // Few enough: every finite scan of the window, nothing outside it.
  const std::vector<std::size_t> all = plotDecimation(values, 8500, 9500, 1500);
  EXPECT_EQ(all.size(), 999u);
  EXPECT_EQ(all.front(), 8500u);
  EXPECT_EQ(all.back(), 9499u);
  EXPECT_TRUE(plotDecimation(values, 20, 10, 1500).empty());
  EXPECT_EQ(plotDecimation(values, 0, 1u << 20, 1u << 21).size(), values.size() - 1);
}

}  // namespace
}  // namespace ats::rig
