// `ats report RUN [--db FILE] [--out FILE.html] [--case CASE]`: the HTML report of a stored run,
// with its analysis, model prediction and ISO 18571 rating recomputed from the raw record.
#include <filesystem>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "cli/command.h"
#include "db/run_store.h"
#include "model/case_file.h"
#include "model/error.h"
#include "rig/shot_products.h"

namespace ats::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct ReportOptions {
  std::string dbPath;
  std::int64_t run = 0;
  std::string outPath;
  std::string casePath = kDefaultCaseFile;
};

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
    out = (folder / ("run-" + std::to_string(run.id) + ".html")).string();
  }
  rig::writeReport(run, products, out);
  std::cout << out << "\n";
}

}  // namespace

Command addReportCommand(CLI::App& app) {
  auto o = std::make_shared<ReportOptions>();
  CLI::App* report = app.add_subcommand(
      "report", "The HTML report of a stored run (analysis, model, ISO 18571 rating, plots)");
  report->add_option("RUN", o->run, "Run id")->required();
  report->add_option("--db", o->dbPath,
                     "Database file (default: $ATS_DB, else "
                     "$XDG_DATA_HOME/ats/runs.sqlite)");
  report->add_option("--out", o->outPath,
                     "The report file (default: reports/run-<id>.html beside the database)");
  report
      ->add_option("--case", o->casePath,
                   "The bag's case the model prediction starts from when the run's setup "
                   "names none that exists (bag.case)")
      ->capture_default_str();
  return {report, [o] { runReport(*o); }};
}

}  // namespace ats::cli
