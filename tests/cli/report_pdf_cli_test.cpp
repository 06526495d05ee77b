// `ats report RUN --format pdf`: the printable PDF of a simulated shot, read back with pdftotext
// (poppler-utils, scripts/setup) and checked against the stored run; the format chosen by --out's
// extension or --format, a contradiction or an unknown extension refused as bad input, a
// destination that cannot be written an error that says what to do, and HTML still the default.

#include "analysis/shot_analysis.h"
#include "db/database.h"
#include "db/run_store.h"
#include "model/units.h"
#include "rig/shot_products.h"
#include "rig/shot_setup.h"
#include "tests/cli/cli_fixture.h"
#include "tests/support/pdf_text.h"

namespace ats::test {
namespace {

class ReportPdfCli : public Cli {
 protected:
  std::string db() const { return (dir_ / "runs.sqlite").string(); }

  /// One simulated shot on the test's database: run 1.
  void fireShot() const {
    const Outcome shot = ats({"shot", "--pace", "fast", "--db", db(), "--operator", "ci"});
    ASSERT_EQ(shot.exitCode, 0) << shot.err;
  }
  db::RunRecord storedRun(std::int64_t id) const {
    db::Database database = db::Database::open(db(), db::OpenMode::ReadOnly);
    return db::RunStore(database).load(id);
  }
};

TEST_F(ReportPdfCli, ThePdfCarriesTheStoredRun) {
  fireShot();
  const fs::path out = dir_ / "shot.pdf";
  const Outcome report =
      ats({"report", "1", "--db", db(), "--format", "pdf", "--out", out.string()});
  ASSERT_EQ(report.exitCode, 0) << report.err;
  EXPECT_NE(report.out.find(out.string()), std::string::npos) << report.out;
  ASSERT_TRUE(isWholePdf(readFile(out)));

  const db::RunRecord run = storedRun(1);
  const std::string text = pdfText(out.string());
  EXPECT_NE(text.find("run " + std::to_string(run.id)), std::string::npos) << text;
  EXPECT_NE(text.find(std::string("status ") + db::toString(run.status)), std::string::npos)
      << text;
  ASSERT_TRUE(run.checklist.is_array());
  ASSERT_FALSE(run.checklist.empty());
  for (const json& item : run.checklist) {
    for (const char* key : {"id", "title"}) {
      const std::string name = item.at(key).get<std::string>();
      EXPECT_NE(text.find(name), std::string::npos) << "checklist " << key << " " << name;
    }
  }
  // The measured peak, recomputed here from the stored raw counts, in the report's format.
  const analysis::ShotAnalysis analysis = analysis::analyzeShot(rig::shotDataOf(run));
  const std::string peak =
      rig::fixedText(units::mPerSToFtPerS(analysis.metrics.peakTargetVelocityMS), 2) + " ft/s";
  EXPECT_NE(text.find("peak target velocity, measured " + peak), std::string::npos)
      << peak << " in:\n"
      << text;
  EXPECT_NE(text.find("ISO 18571"), std::string::npos) << text;
}

TEST_F(ReportPdfCli, TheDefaultPdfGoesBesideTheDatabase) {
  fireShot();
  const Outcome report = ats({"report", "1", "--db", db(), "--format", "pdf"});
  ASSERT_EQ(report.exitCode, 0) << report.err;
  const fs::path expected = dir_ / "reports" / "run-1.pdf";
  EXPECT_NE(report.out.find(expected.string()), std::string::npos) << report.out;
  EXPECT_TRUE(isWholePdf(readFile(expected)));
}

TEST_F(ReportPdfCli, TheExtensionOfOutChoosesTheFormat) {
  fireShot();
  const fs::path pdf = dir_ / "chosen.PDF";
  const fs::path html = dir_ / "chosen.html";
  ASSERT_EQ(ats({"report", "1", "--db", db(), "--out", pdf.string()}).exitCode, 0);
  ASSERT_EQ(ats({"report", "1", "--db", db(), "--out", html.string(), "--format", "html"}).exitCode,
            0);
  EXPECT_TRUE(isWholePdf(readFile(pdf)));
  EXPECT_EQ(readFile(html).rfind("<!DOCTYPE html>", 0), 0u);
}

TEST_F(ReportPdfCli, AnUnknownExtensionOrAContradictionIsBadInput) {
  // Refused before the database is opened: there is none here.
  const fs::path txt = dir_ / "x.txt";
  const Outcome unknown = ats({"report", "1", "--db", db(), "--out", txt.string()});
  EXPECT_EQ(unknown.exitCode, kExitBadInput) << unknown.err;
  EXPECT_NE(unknown.err.find(".html"), std::string::npos) << unknown.err;
  EXPECT_NE(unknown.err.find(".pdf"), std::string::npos) << unknown.err;
  EXPECT_FALSE(fs::exists(txt));

  const Outcome contradiction =
      ats({"report", "1", "--db", db(), "--out", (dir_ / "x.pdf").string(), "--format", "html"});
  EXPECT_EQ(contradiction.exitCode, kExitBadInput) << contradiction.err;
  EXPECT_NE(contradiction.err.find("--format"), std::string::npos) << contradiction.err;

  const Outcome badFormat = ats({"report", "1", "--db", db(), "--format", "docx"});
  EXPECT_EQ(badFormat.exitCode, kExitBadInput) << badFormat.err;
}

TEST_F(ReportPdfCli, ADestinationThatCannotBeWrittenIsAnErrorSayingWhatToDo) {
  fireShot();
  const Outcome report = ats({"report", "1", "--db", db(), "--out", "/proc/x.pdf"});
  EXPECT_EQ(report.exitCode, kExitFailure) << report.err;
  EXPECT_NE(report.err.find("/proc/x.pdf"), std::string::npos) << report.err;
  EXPECT_NE(report.err.find("what to do"), std::string::npos) << report.err;
  EXPECT_FALSE(fs::exists("/proc/x.pdf"));
}

TEST_F(ReportPdfCli, HtmlIsStillTheDefault) {
  fireShot();
  const fs::path expected = dir_ / "reports" / "run-1.html";
  fs::remove(expected);  // `ats shot` wrote one; this one must come from `ats report`
  const Outcome report = ats({"report", "1", "--db", db()});
  ASSERT_EQ(report.exitCode, 0) << report.err;
  EXPECT_NE(report.out.find(expected.string()), std::string::npos) << report.out;
  EXPECT_EQ(readFile(expected).rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_FALSE(fs::exists(dir_ / "reports" / "run-1.pdf"));
}

}  // namespace
}  // namespace ats::test
