// `ats report RUN [--db FILE] [--out FILE.html|FILE.pdf] [--format html|pdf] [--case CASE]`: the
// report of a stored run, with its analysis, model prediction and ISO 18571 rating recomputed from
// the raw record: HTML (rig::writeReport) or a printable PDF (gui::writeRunReportPdf, the GUI's
// renderer, on Qt's offscreen platform).
#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>

#include <QGuiApplication>
#include <nlohmann/json.hpp>

#include "cli/command.h"
#include "db/run_store.h"
#include "gui/run_report.h"
#include "model/case_file.h"
#include "model/error.h"
#include "model/log.h"
#include "rig/shot_products.h"

namespace ats::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct ReportOptions {
  std::string dbPath;
  std::int64_t run = 0;
  std::string outPath;
  std::string format;  ///< "html", "pdf", or empty: from --out's extension, else html
  std::string casePath = kDefaultCaseFile;
};

enum class ReportFormat { Html, Pdf };

const char* extensionOf(ReportFormat format) {
  return format == ReportFormat::Pdf ? ".pdf" : ".html";
}

/// "pdf" or "html" for a file named .pdf or .html (any case), else empty.
std::string formatNamedBy(const std::string& path) {
  std::string extension = fs::path(path).extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return extension == ".pdf" || extension == ".html" ? extension.substr(1) : std::string();
}

/// The format: --out's extension (.html or .pdf) when given, which --format may repeat but not
/// contradict; else --format; else HTML. Throws ats::InputError (exit 2) otherwise.
ReportFormat reportFormat(const ReportOptions& o) {
  const std::string named = o.outPath.empty() ? std::string() : formatNamedBy(o.outPath);
  if (!named.empty() && !o.format.empty() && named != o.format) {
    throw InputError("--format",
                     o.format + " contradicts --out " + o.outPath + ", a ." + named + " file",
                     "name the file ." + o.format + ", or leave --format out");
  }
  if (!o.outPath.empty() && named.empty() && o.format.empty()) {
    const std::string extension = fs::path(o.outPath).extension().string();
    throw InputError(
        "--out",
        o.outPath + ": the report's format follows the file's extension, and " +
            (extension.empty() ? std::string("it has none") : "'" + extension + "' is neither") +
            " of the allowed .html and .pdf",
        "name the file .html or .pdf, or give --format html|pdf");
  }
  const std::string chosen = !named.empty() ? named : o.format;
  return chosen == "pdf" ? ReportFormat::Pdf : ReportFormat::Html;
}

/// Qt's messages while rendering go to the log: its notes and warnings (e.g. "XDG_RUNTIME_DIR
/// not set") at debug level, not to the script's stderr; critical ones as errors. A fatal one
/// (the offscreen platform plugin cannot be loaded) would abort the process: it ends it as a
/// failure that says what to do.
void qtToLog(QtMsgType type, const QMessageLogContext&, const QString& message) {
  const std::string text = message.toStdString();
  switch (type) {
    case QtDebugMsg:
    case QtInfoMsg:
    case QtWarningMsg:  // e.g. "XDG_RUNTIME_DIR not set" on every run as root: notes, not news
      log::get("report")->debug("Qt: {}", text);
      return;
    case QtCriticalMsg:
      log::get("report")->error("Qt: {}", text);
      return;
    case QtFatalMsg:
      std::cerr << "ats: error: cannot render the PDF: " << text
                << "\nats: what to do: install Qt's offscreen platform plugin (Debian: libqt5gui5),"
                   " check QT_PLUGIN_PATH, or write the report with --format html\n";
      std::_Exit(1);
  }
}

/// qtToLog for as long as it lives.
struct QtMessagesToLog {
  QtMessagesToLog() : previous(qInstallMessageHandler(qtToLog)) {}
  ~QtMessagesToLog() { qInstallMessageHandler(previous); }
  QtMessagesToLog(const QtMessagesToLog&) = delete;
  QtMessagesToLog& operator=(const QtMessagesToLog&) = delete;
  QtMessageHandler previous;
};

/// The PDF through the GUI's renderer, with a QGuiApplication made for it on the offscreen
/// platform: fonts without a display, and never a connection to X.
void writePdf(const db::RunRecord& run, const rig::ShotProducts& products,
              const std::string& path) {
  const QtMessagesToLog quiet;
  if (QGuiApplication::instance() != nullptr) {
    gui::writeRunReportPdf(run, products, path);
    return;
  }
  // Qt keeps argc and argv for the application's lifetime and takes "-platform X" out of them.
  char name[] = "ats";
  char platformOption[] = "-platform";
  char platform[] = "offscreen";
  char* argv[] = {name, platformOption, platform, nullptr};
  int argc = 3;
  const QGuiApplication application(argc, argv);
  gui::writeRunReportPdf(run, products, path);
}

/// The bag's case the prediction starts from: the setup's `bag.case` when it names a file that
/// exists (the case the shot was fired with), else `fallback`; with the setup's
/// `bag.leak_area_m2`, the one setup field analysis::caseForShot does not apply itself.
model::Case caseOf(const json& setup, const std::string& fallback) {
  std::string path = fallback;
  const json::json_pointer casePointer("/bag/case");
  if (setup.is_object() && setup.contains(casePointer) && setup.at(casePointer).is_string()) {
    const std::string named = setup.at(casePointer).get<std::string>();
    std::error_code ec;
    if (!named.empty() && fs::is_regular_file(named, ec))
      path = named;
  }
  std::vector<std::string> overrides;
  const json::json_pointer leakPointer("/bag/leak_area_m2");
  if (setup.is_object() && setup.contains(leakPointer) && setup.at(leakPointer).is_number())
    overrides.push_back("bag.leak_area_m2=" + setup.at(leakPointer).dump());
  return model::loadCase(path, overrides);
}

void runReport(const ReportOptions& o) {
  const ReportFormat format = reportFormat(o);
  const std::string dbPath = o.dbPath.empty() ? db::Database::defaultPath() : o.dbPath;
  db::RunRecord run = [&] {
    db::Database database = db::Database::open(dbPath, db::OpenMode::ReadOnly);
    return db::RunStore(database).load(o.run);
  }();
  const rig::ShotProducts products =
      rig::computeProducts(run, caseOf(run.header.setup, o.casePath));
  for (const auto& problem : products.problems)
    std::cerr << "ats: note: run " << run.id << ": " << problem << "\n";

  std::string out = o.outPath;
  if (out.empty()) {
    const fs::path folder = fs::absolute(dbPath).parent_path() / "reports";
    std::error_code ec;
    fs::create_directories(folder, ec);
    if (ec) {
      throw Error("cannot create the reports folder " + folder.string() + " (" + ec.message() + ")",
                  "check that the database's folder is writable, or give --out");
    }
    out = (folder / ("run-" + std::to_string(run.id) + extensionOf(format))).string();
  }
  if (format == ReportFormat::Pdf)
    writePdf(run, products, out);
  else
    rig::writeReport(run, products, out);
  std::cout << out << "\n";
}

}  // namespace

Command addReportCommand(CLI::App& app) {
  auto o = std::make_shared<ReportOptions>();
  CLI::App* report = app.add_subcommand(
      "report",
      "The report of a stored run, HTML or printable PDF (analysis, model, ISO 18571 rating, "
      "plots)");
  report->add_option("RUN", o->run, "Run id")->required();
  report->add_option("--db", o->dbPath,
                     "Database file (default: $ATS_DB, else "
                     "$XDG_DATA_HOME/ats/runs.sqlite)");
  report->add_option("--out", o->outPath,
                     "The report file, .html or .pdf: its extension chooses the format (default: "
                     "reports/run-<id>.html, or .pdf, beside the database)");
  report
      ->add_option("--format", o->format,
                   "html or pdf (default: --out's extension, else html); must agree with --out")
      ->check(CLI::IsMember({"html", "pdf"}));
  report
      ->add_option("--case", o->casePath,
                   "The bag's case the model prediction starts from when the run's setup "
                   "names none that exists (bag.case)")
      ->capture_default_str();
  return {report, [o] { runReport(*o); }};
}

}  // namespace ats::cli
