// `ats analyze RUN [--cfc 60|180] [--variant j211|iso6487] [--case CASE] [--json]` and
// `ats fit RUN... --params a,b,c [--case CASE]` (CLI.md): the metrics of stored runs, the
// model's prediction scored against them, and model parameters fitted to them.
#include <iostream>
#include <memory>
#include <sstream>

#include <nlohmann/json.hpp>

#include "analysis/prediction.h"
#include "cli/command.h"
#include "cli/table.h"
#include "db/run_store.h"
#include "model/case_file.h"
#include "model/error.h"
#include "model/units.h"
#include "rig/shot_products.h"

namespace ats::cli {
namespace {

using nlohmann::json;

struct AnalyzeOptions {
  std::string dbPath;
  std::int64_t run = 0;
  int cfc = 180;
  std::string variant = "j211";
  std::string casePath = kDefaultCaseFile;
  bool json = false;
};

db::RunRecord loadRun(const std::string& dbPath, std::int64_t run) {
  db::Database database = db::Database::open(dbPath.empty() ? db::Database::defaultPath() : dbPath,
                                             db::OpenMode::ReadOnly);
  return db::RunStore(database).load(run);
}

analysis::AnalysisOptions analysisOptions(int cfc, const std::string& variant) {
  analysis::AnalysisOptions options;
  options.cfc = cfc;
  options.variant = analysis::cfcVariantFrom(variant);
  return options;
}

json ratingJson(const analysis::Iso18571Rating& r) {
  return {{"total", r.total},
          {"corridor", r.corridor},
          {"phase", r.phase},
          {"magnitude", r.magnitude},
          {"slope", r.slope},
          {"grade", r.grade()},
          {"interval_s", {r.startS, r.endS}},
          {"time_step_s", r.timeStepS}};
}

void runAnalyze(const AnalyzeOptions& o) {
  const db::RunRecord run = loadRun(o.dbPath, o.run);
  const analysis::ShotAnalysis shot =
      analysis::analyzeShot(rig::shotDataOf(run), analysisOptions(o.cfc, o.variant));
  const model::Case deployment = analysis::caseForShot(
      model::loadCase(o.casePath), run.header.setup, shot.metrics.reservoirPressureAtT0Pa);
  const analysis::Prediction prediction = analysis::predictShot(deployment, shot);
  json out = analysis::analysisJson(shot);
  out["run_id"] = run.id;
  out["model"] = {{"case", o.casePath},
                  {"peak_target_velocity_m_s", prediction.peakTargetVelocityMS},
                  {"iso18571",
                   {{"velocity", ratingJson(prediction.velocityRating)},
                    {"bag_pressure", ratingJson(prediction.bagPressureRating)}}}};
  if (o.json) {
    std::cout << out.dump(2) << "\n";
    return;
  }
  const auto& m = shot.metrics;
  Table t;
  t.row({"T0", significant(out.value("t0_s", 0.0) * 1e3, 4) + " ms", shot.t0.note});
  t.row({"peak target velocity", significant(m.peakTargetVelocityMS, 4) + " m/s",
         significant(units::mPerSToFtPerS(m.peakTargetVelocityMS), 4) + " ft/s"});
  t.row({"  at", significant(m.timeOfPeakTargetVelocityS * 1e3, 4) + " ms", "from T0"});
  t.row({"model peak velocity", significant(prediction.peakTargetVelocityMS, 4) + " m/s",
         significant(units::mPerSToFtPerS(prediction.peakTargetVelocityMS), 4) + " ft/s"});
  t.row({"ISO 18571 velocity", significant(prediction.velocityRating.total, 3),
         prediction.velocityRating.grade()});
  t.row({"ISO 18571 P2", significant(prediction.bagPressureRating.total, 3),
         prediction.bagPressureRating.grade()});
  t.print(std::cout);
}

struct FitCommandOptions {
  std::string dbPath;
  std::vector<std::int64_t> runs;
  std::string params;
  std::string casePath = kDefaultCaseFile;
  int cfc = 180;
};

void runFit(const FitCommandOptions& o) {
  const model::Case base = model::loadCase(o.casePath);
  std::vector<model::Case> deployments;
  std::vector<analysis::ShotAnalysis> shots;
  for (const std::int64_t id : o.runs) {
    const db::RunRecord run = loadRun(o.dbPath, id);
    shots.push_back(analysis::analyzeShot(rig::shotDataOf(run), analysisOptions(o.cfc, "j211")));
    deployments.push_back(analysis::caseForShot(base, run.header.setup,
                                                shots.back().metrics.reservoirPressureAtT0Pa));
  }
  analysis::FitOptions options;
  options.parameters = analysis::fitParametersFrom(o.params, base);
  const analysis::FitResult result = analysis::fitShots(
      deployments, shots, options, [](const std::string& line) { std::cerr << line << "\n"; });
  std::cout << analysis::fitJson(result).dump(2) << "\n";
}

}  // namespace

std::vector<Command> addAnalysisCommands(CLI::App& app) {
  std::vector<Command> commands;
  auto a = std::make_shared<AnalyzeOptions>();
  CLI::App* analyze = app.add_subcommand(
      "analyze", "Metrics of a stored run (T0, CFC filter, velocity) and the model's score");
  analyze->add_option("RUN", a->run, "Run id")->required();
  analyze->add_option("--db", a->dbPath,
                      "Database file (default: $ATS_DB, else "
                      "$XDG_DATA_HOME/ats/runs.sqlite)");
  analyze->add_option("--cfc", a->cfc, "Filter class of the acceleration")
      ->check(CLI::IsMember({60, 180, 600, 1000}))
      ->capture_default_str();
  analyze->add_option("--variant", a->variant, "CFC filter of SAE J211-1 or ISO 6487")
      ->check(CLI::IsMember({"j211", "iso6487"}))
      ->capture_default_str();
  analyze->add_option("--case", a->casePath, "The bag's case the model prediction starts from")
      ->capture_default_str();
  analyze->add_flag("--json", a->json, "Print one JSON object on stdout");
  commands.push_back({analyze, [a] { runAnalyze(*a); }});

  auto f = std::make_shared<FitCommandOptions>();
  CLI::App* fit = app.add_subcommand(
      "fit", "Fit model parameters to stored runs (Levenberg-Marquardt; progress on stderr)");
  fit->add_option("RUN", f->runs, "Run ids")->required();
  fit->add_option("--params", f->params,
                  "Parameters to fit, comma-separated: xi, theta, a0, cd, leak, x0 (or case keys)")
      ->required();
  fit->add_option("--db", f->dbPath, "Database file");
  fit->add_option("--case", f->casePath, "The bag's case the fit starts from")
      ->capture_default_str();
  commands.push_back({fit, [f] { runFit(*f); }});
  return commands;
}

}  // namespace ats::cli
