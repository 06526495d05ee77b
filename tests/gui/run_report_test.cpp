// The printable run report (gui/run_report.h), painted into a QPdfWriter offscreen and read back
// with poppler's pdfinfo and pdftotext: content that cannot fit one page runs onto more pages and
// none of it is lost; a run whose analysis failed still renders, with its problems listed; the
// PDF file is A4 with the report's title, and a destination that cannot be written throws. And
// the PDF and the HTML report (rig::writeReport) carry the same content: every text of
// rig::reportContent.
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <variant>
#include <vector>

#include <gtest/gtest.h>
#include <QPdfWriter>

#include "gui/run_report.h"
#include "model/error.h"
#include "rig/report_content.h"
#include "rig/shot_products.h"
#include "tests/db/sample_run.h"
#include "tests/gui/gui_fixture.h"
#include "tests/support/cases.h"
#include "tests/support/pdf_text.h"
#include "tests/support/simulated_run.h"

namespace ats::gui {
namespace {

namespace fs = std::filesystem;
using test::pdfInfo;
using test::pdfText;
using test::words;

/// Paints the report into an A4 PDF at `path`; the page count the painter reports.
int paintPdf(const db::RunRecord& run, const rig::ShotProducts& products, const std::string& path) {
  QPdfWriter writer(QString::fromStdString(path));
  writer.setPageSize(QPageSize(QPageSize::A4));
  return paintRunReport(writer, run, products);
}

class RunReport : public ::testing::Test {
 protected:
  void SetUp() override { test::guiApplication(); }
  db::test::ScratchDir dir_;
};

/// A simulated shot with everything a report shows, analysed and predicted, made once.
const db::RunRecord& shotRun() {
  static const db::RunRecord run = [] {
    db::RunRecord r = test::simulatedRun(5);
    r.id = 12;
    r.checklist = nlohmann::json::array(
        {{{"id", "daq"}, {"title", "DAQ present and streaming"}, {"state", "pass"}}});
    r.counters = {{"overruns", 2}, {"scans", 3000}};
    return r;
  }();
  return run;
}
const rig::ShotProducts& shotProducts() {
  static const rig::ShotProducts products =
      rig::computeProducts(shotRun(), test::shippedCase("bag_a_ats.case.json"));
  return products;
}

TEST_F(RunReport, ManyEventsRunOntoMorePagesAndNoneIsLost) {
  ASSERT_TRUE(shotProducts().analysis.has_value());
  const std::string fewPath = dir_.path("few.pdf");
  const int few = paintPdf(shotRun(), shotProducts(), fewPath);
  EXPECT_EQ(pdfInfo(fewPath, "Pages:"), std::to_string(few));

  db::RunRecord many = shotRun();
  constexpr int kEvents = 300;  // one line each: several A4 pages of them
  for (int i = 0; i < kEvents; ++i)
    many.events.push_back({"2026-12-12T09:41:07.123Z", i, "check",
                           "listed event number " + std::to_string(i) + " of the long run"});
  const std::string manyPath = dir_.path("many.pdf");
  const int pages = paintPdf(many, shotProducts(), manyPath);
  EXPECT_EQ(pdfInfo(manyPath, "Pages:"), std::to_string(pages));
  EXPECT_GE(pages, few + 3) << "300 table rows of about 11 pt need more than 3 pages of A4";

  const std::string text = pdfText(manyPath);
  for (int i = 0; i < kEvents; ++i) {
    const std::string message = "listed event number " + std::to_string(i) + " of the long run";
    ASSERT_NE(text.find(message), std::string::npos) << "lost: " << message;
  }
  // The counters come after the events: the report goes on past the long table.
  EXPECT_NE(text.find("overruns 2"), std::string::npos) << text.substr(text.size() - 2000);
}

TEST_F(RunReport, ANoteTallerThanAPageContinuesOnTheNextPages) {
  const std::string shortPath = dir_.path("short.pdf");
  const int usual = paintPdf(shotRun(), shotProducts(), shortPath);
  db::RunRecord noted = shotRun();
  std::string note;
  for (int i = 1; i <= 3000; ++i)  // about 20 000 characters: more than two pages of one cell
    note += "word" + std::to_string(i) + " ";
  noted.header.setup["notes"] = note;
  noted.header.notes = note;
  const std::string path = dir_.path("noted.pdf");
  const int pages = paintPdf(noted, shotProducts(), path);
  EXPECT_EQ(pdfInfo(path, "Pages:"), std::to_string(pages));
  // Drawn from the top of one page and cut, it would need no page more than a short note.
  EXPECT_GE(pages, usual + 2);
  const std::string text = pdfText(path);
  EXPECT_NE(text.find("word3000"), std::string::npos);
  EXPECT_NE(text.find("overruns 2"), std::string::npos) << "the report goes on after the note";
}

TEST_F(RunReport, AFailedAnalysisStillRendersWithItsProblems) {
  // The synthetic shot of the db tests without its bag pressure channel: no P2, no T0, no
  // analysis (T0 is where P2 rises).
  db::RunRecord run = db::test::sampleRun();
  run.channels.erase(
      std::remove_if(run.channels.begin(), run.channels.end(),
                     [](const db::ChannelRecord& c) { return c.role == "bag_pressure"; }),
      run.channels.end());
  const rig::ShotProducts products =
      rig::computeProducts(run, test::shippedCase("bag_a_ats.case.json"));
  ASSERT_FALSE(products.analysis.has_value());
  ASSERT_FALSE(products.problems.empty());

  const std::string path = dir_.path("failed.pdf");
  EXPECT_GE(paintPdf(run, products, path), 1);
  const std::string text = pdfText(path);
  EXPECT_NE(text.find("Problems"), std::string::npos) << text;
  for (const std::string& problem : products.problems) {
    EXPECT_NE(text.find(words(problem)), std::string::npos)
        << "missing problem: " << problem << "\n"
        << text;
  }
  EXPECT_NE(text.find("— (no analysis)"), std::string::npos) << text;
  EXPECT_NE(text.find("as recorded (unfiltered)"), std::string::npos) << text;
}

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

/// What a reader of an HTML page sees: the tags dropped, the entities rig::writeReport writes
/// decoded (&amp; last), white space as words().
std::string htmlText(const std::string& html) {
  std::string text;
  bool inTag = false;
  for (const char c : html) {
    if (c == '<' || c == '>')
      text += ' ';
    else if (!inTag)
      text += c;
    inTag = c == '<' || (inTag && c != '>');
  }
  for (const auto& [entity, character] : {std::pair<std::string, std::string>{"&lt;", "<"},
                                          {"&gt;", ">"},
                                          {"&quot;", "\""},
                                          {"&#39;", "'"},
                                          {"&amp;", "&"}}) {
    for (auto at = text.find(entity); at != std::string::npos;
         at = text.find(entity, at + character.size()))
      text.replace(at, entity.size(), character);
  }
  return words(text);
}

/// Every text of the report that a reader must find in either rendering: the title lines, the
/// headings, the paragraphs, the problems, every table heading and cell, every figure's caption,
/// axis labels and series names. Not the footnote: it names the time it was written, which
/// differs between two renderings.
std::vector<std::string> contentTexts(const rig::ReportDocument& doc) {
  std::vector<std::string> texts = doc.subtitle;
  texts.push_back(doc.title);
  const auto add = [&](const std::string& text) {
    if (!text.empty())
      texts.push_back(words(text));
  };
  for (const rig::ReportBlock& block : doc.blocks) {
    if (const auto* h = std::get_if<rig::ReportHeading>(&block)) {
      add(h->text);
    } else if (const auto* p = std::get_if<rig::ReportParagraph>(&block)) {
      if (!p->footnote)
        add(p->text);
    } else if (const auto* problems = std::get_if<rig::ReportProblems>(&block)) {
      add(problems->title);
      for (const auto& item : problems->items)
        add(item);
    } else if (const auto* t = std::get_if<rig::ReportTable>(&block)) {
      for (const auto& heading : t->header)
        add(heading);
      for (const auto& row : t->rows)
        for (const auto& cell : row.cells)
          add(cell.text);
    } else if (const auto* f = std::get_if<rig::ReportFigure>(&block)) {
      add(f->title);
      add(f->xLabel);
      add(f->yLabel);
      for (const auto& series : f->series)
        add(series.name);
    }
  }
  return texts;
}

TEST_F(RunReport, ThePdfAndTheHtmlReportCarryTheSameContent) {
  db::RunRecord run = shotRun();
  run.header.notes = "standoff series, shot 1";
  run.header.tags = {"series-A", "nominal"};
  run.events = {{"2026-12-12T09:41:07.123Z", -1, "state", "ARMED"},
                {"2026-12-12T09:41:08.000Z", *run.fireScan, "fire", "fire line active"}};
  const rig::ReportDocument doc = rig::reportContent(run, shotProducts());
  const std::vector<std::string> texts = contentTexts(doc);
  ASSERT_GT(texts.size(), 150u) << "a report of every section";

  const std::string htmlPath = dir_.path("run.html");
  rig::writeReport(run, shotProducts(), htmlPath);
  const std::string html = htmlText(readFile(htmlPath));
  const std::string pdfPath = dir_.path("run.pdf");
  writeRunReportPdf(run, shotProducts(), pdfPath);
  const std::string pdf = pdfText(pdfPath);
  for (const std::string& text : texts) {
    EXPECT_NE(html.find(text), std::string::npos) << "not in the HTML report: " << text;
    EXPECT_NE(pdf.find(text), std::string::npos) << "not in the PDF report: " << text;
  }
}

TEST_F(RunReport, ThePdfFileIsA4WithTheReportTitle) {
  const std::string path = dir_.path("run.pdf");
  writeRunReportPdf(shotRun(), shotProducts(), path);
  EXPECT_NE(pdfInfo(path, "Page size:").find("(A4)"), std::string::npos);
  EXPECT_EQ(pdfInfo(path, "Title:"), runReportTitle(shotRun()));
  EXPECT_NE(runReportTitle(shotRun()).find("run 12"), std::string::npos);
  // Nothing but the report is left in the folder: the temporary file was renamed.
  std::size_t files = 0;
  for (const auto& entry : fs::directory_iterator(dir_.dir())) {
    (void)entry;
    ++files;
  }
  EXPECT_EQ(files, 1u);
}

TEST_F(RunReport, ADestinationThatCannotBeWrittenThrowsSayingWhatToDo) {
  try {
    writeRunReportPdf(shotRun(), shotProducts(), "/proc/no-such-folder/run.pdf");
    FAIL() << "wrote into /proc";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/proc/no-such-folder/run.pdf"), std::string::npos)
        << e.what();
    EXPECT_FALSE(e.hint().empty());
  }
}

}  // namespace
}  // namespace ats::gui
