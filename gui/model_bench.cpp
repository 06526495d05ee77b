#include "gui/model_bench.h"

#include <chrono>
#include <cmath>
#include <exception>
#include <filesystem>

#include <qwt_plot_barchart.h>
#include <qwt_plot_grid.h>
#include <qwt_scale_draw.h>
#include <qwt_text.h>
#include <QCheckBox>
#include <QComboBox>
#include <QFile>
#include <QGridLayout>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QLineEdit>
#include <QPlainTextEdit>
#include <QProgressBar>
#include <QPushButton>
#include <QRegularExpression>
#include <QSpinBox>
#include <QSplitter>
#include <QTabWidget>
#include <QTableWidget>
#include <QVBoxLayout>
#include <QtConcurrent>
#include <nlohmann/json.hpp>

#include "analysis/prediction.h"
#include "analysis/shot_analysis.h"
#include "db/database.h"
#include "db/run_store.h"
#include "gui/display_units.h"
#include "gui/plot.h"
#include "model/case_file.h"
#include "model/error.h"
#include "model/json_reader.h"
#include "rig/shot_products.h"

namespace ats::gui {
namespace {

namespace m = ats::model;
namespace a = ats::analysis;
using nlohmann::json;
using nlohmann::ordered_json;

const QStringList kEnergyNames = {"released", "bag internal", "bag expansion", "vent",
                                  "target kinetic"};

/// The parameters a fit may vary (analysis::fitParametersFrom's short names), their case key
/// and the unit of that key (SI, as the case file has it).
struct FitChoice {
  const char* name;
  const char* key;
  const char* unit;
  bool checked;  ///< by default: ξ and C_D set the inflation's timing and rate
};
const FitChoice kFitChoices[] = {
    {"xi", "bag.area_volume_fraction_xi", "", true},
    {"theta", "bag.contact_volume_fraction_theta", "", false},
    {"a0", "bag.a0_over_a", "", false},
    {"cd", "bag.discharge_coefficient_choked", "", true},
    {"leak", "bag.leak_area_m2", "m²", false},
    {"x0", "bag.x0_m", "m", false},
};

const FitChoice* choiceForKey(const std::string& key) {
  for (const FitChoice& choice : kFitChoices)
    if (key == choice.key || key == choice.name)
      return &choice;
  return nullptr;
}

/// Thrown from fitShots' progress callback to end a cancelled fit: fitShots holds nothing but
/// locals with destructors (analysis/fit.cpp), and calls the callback outside Eigen's solver,
/// so unwinding through it is safe. Not an std::exception, so no handler for errors takes it.
struct FitCancelled {};

/// The energy chart's x axis: the component's name under each bar.
class EnergyScaleDraw : public QwtScaleDraw {
 public:
  QwtText label(double value) const override {
    const long index = std::lround(value);
    if (std::fabs(value - static_cast<double>(index)) > 1e-6 || index < 0 ||
        index >= kEnergyNames.size())
      return QwtText();
    return QwtText(kEnergyNames[static_cast<int>(index)]);
  }
};

/// An error as the message label shows it: the message (naming the key) and its hint.
QString describe(const std::exception& e) {
  QString text = QString::fromStdString(e.what());
  if (const auto* error = dynamic_cast<const ats::Error*>(&e); error && !error->hint().empty())
    text += " (" + QString::fromStdString(error->hint()) + ")";
  return text;
}

/// The case document in the editor, parsed as JSON (throws InputError on a syntax error).
template <typename Json = json>
Json parseDocument(const QString& text) {
  try {
    return Json::parse(text.toStdString());
  } catch (const typename Json::parse_error& e) {
    throw InputError("case", std::string("not valid JSON: ") + e.what());
  }
}

QTableWidgetItem* cell(const QString& text) {
  auto* item = new QTableWidgetItem(text);
  item->setFlags(item->flags() & ~Qt::ItemIsEditable);
  return item;
}

/// A cell showing `text` that also carries `value` (Qt::UserRole) at full precision.
QTableWidgetItem* cell(const QString& text, double value) {
  QTableWidgetItem* item = cell(text);
  item->setData(Qt::UserRole, value);
  return item;
}

/// "3, 4, 5" (or "3 4 5") as run ids; throws InputError naming the entry that is not one.
std::vector<std::int64_t> parseRunIds(const QString& text) {
  std::vector<std::int64_t> ids;
  for (const QString& word : text.split(QRegularExpression("[,;\\s]+"), Qt::SkipEmptyParts)) {
    bool ok = false;
    const qlonglong id = word.toLongLong(&ok);
    if (!ok || id < 1)
      throw InputError("runs", "'" + word.toStdString() + "' is not a run id",
                       "type the ids of stored runs separated by commas, e.g. 3, 4, 5");
    ids.push_back(id);
  }
  return ids;
}

/// "0.812 (good)".
QString ratingText(const a::Iso18571Rating& rating) {
  return QString("%1 (%2)").arg(rating.total, 0, 'f', 3).arg(rating.grade());
}

QString withUnit(double value, const char* unit) {
  const QString number = QString::number(value, 'g', 6);
  return *unit != '\0' ? number + " " + QString::fromUtf8(unit) : number;
}

/// The `KEY=VALUE` overrides that put the fitted values into a case (exact: JSON numbers round
/// trip). C_D0 follows C_D when the start case uses the paper's single coefficient, as fitShots
/// varies it (analysis/fit.cpp, Applier).
std::vector<std::string> fittedOverrides(const a::FitResult& result, const m::Case& start) {
  std::vector<std::string> overrides;
  for (std::size_t j = 0; j < result.keys.size() && j < result.values.size(); ++j) {
    const std::string value = json(result.values[j]).dump();
    overrides.push_back(result.keys[j] + "=" + value);
    if (result.keys[j] == "bag.discharge_coefficient_choked" &&
        start.bag.dischargeChoked == start.bag.dischargeUnchoked)
      overrides.push_back("bag.discharge_coefficient_unchoked=" + value);
  }
  return overrides;
}

/// `"bag": "bags/bag_a.bag.json"` replaced by the file's content, so that bag keys can be set
/// in the case itself (the bag file stays as it is). Returns the file's name, or "" if the bag
/// was already inline.
std::string inlineBagFile(ordered_json& document, const std::string& baseDirectory) {
  if (!document.contains("bag") || !document["bag"].is_string())
    return {};
  const std::string name = document["bag"].get<std::string>();
  std::filesystem::path path(name);
  if (path.is_relative())
    path = std::filesystem::path(baseDirectory) / path;
  document["bag"] = ordered_json::parse(readJsonFile(path.lexically_normal().string()).dump());
  return name;
}

/// `KEY=VALUE` (a dotted case key, VALUE JSON) set in `document`, keeping the keys' order.
void setKey(ordered_json& document, const std::string& assignment) {
  const auto equals = assignment.find('=');
  ordered_json* node = &document;
  std::string key = assignment.substr(0, equals);
  for (auto dot = key.find('.'); dot != std::string::npos; dot = key.find('.')) {
    node = &(*node)[key.substr(0, dot)];
    key = key.substr(dot + 1);
  }
  (*node)[key] = ordered_json::parse(assignment.substr(equals + 1));
}

/// What a fit starts from, taken on the GUI thread.
struct FitRequest {
  QString caseText;  ///< the editor's text
  json document;     ///< caseText parsed
  std::string baseDirectory;
  std::string databasePath;
  std::vector<std::int64_t> runs;
  std::string names;  ///< "xi,cd"
};

/// A stored run as the fit uses it (cli/analyze_command.cpp runFit does the same).
struct FitShot {
  std::int64_t id = 0;
  nlohmann::json setup;
  a::ShotAnalysis analysis;
};

/// The runs of `request`, analysed. Names the run that is missing or shows no T0. A T0 only
/// assumed from the fire scan (P2 never rose: a misfire or a dead P2 channel) is refused too:
/// the fit compares P2 from T0, and fits each rupture time to within a scan of it.
/// Throws FitCancelled once `cancel` is set (checked before each run).
std::vector<FitShot> loadShots(const FitRequest& request, const std::atomic<bool>& cancel) {
  db::Database database = db::Database::open(request.databasePath, db::OpenMode::ReadOnly);
  db::RunStore store(database);
  std::vector<FitShot> shots;
  for (const std::int64_t id : request.runs) {
    if (cancel)
      throw FitCancelled{};
    const db::RunRecord run = store.load(id);  // "run 9 does not exist" with the database
    const std::string name = "run " + std::to_string(id);
    const std::string leave =
        "leave " + name + " out of the fit: select other runs or edit the run list";
    FitShot shot{id, run.header.setup, {}};
    try {
      shot.analysis = a::analyzeShot(rig::shotDataOf(run));
    } catch (const ats::Error& e) {
      throw ats::Error(name + ": " + e.what(),
                       e.hint().empty() ? leave : e.hint() + "; or " + leave);
    }
    if (shot.analysis.t0.source != a::T0Source::BagPressureRise)
      throw ats::Error(name + ": no T0 in the data (" + shot.analysis.t0.note + ")",
                       "its P2 never rose (a misfire or a dead P2 channel): " + leave);
    shots.push_back(std::move(shot));
  }
  return shots;
}

}  // namespace

/// A finished fit: the library's result and, per run, the measured velocity and the model's
/// curves with the start case and with the fitted one. SI throughout; shown in display units.
struct ModelBench::FitOutcome {
  QString caseText;  ///< the case text the fit started from: fitApply writes only into it
  std::vector<std::int64_t> runs;
  a::FitResult result;
  std::vector<std::string> overrides;  ///< the fitted values as KEY=VALUE, for fitApply
  std::vector<std::vector<double>> measuredTimeS, measuredVelocityMS;
  std::vector<a::Prediction> before, after;
  double wallTimeS = 0;

  /// Runs the fit of `request`; `line` gets each iteration's progress line. Throws FitCancelled
  /// once `cancel` is set (checked between the runs loaded, after each line and between the
  /// model runs of the curves).
  void compute(const FitRequest& request, const std::atomic<bool>& cancel,
               const std::function<void(const std::string&)>& line) {
    const auto started = std::chrono::steady_clock::now();
    caseText = request.caseText;
    const m::Case start = m::parseCase(request.document, request.baseDirectory);
    const std::vector<FitShot> shots = loadShots(request, cancel);
    std::vector<m::Case> deployments;
    std::vector<a::ShotAnalysis> analyses;
    for (const FitShot& shot : shots) {
      runs.push_back(shot.id);
      analyses.push_back(shot.analysis);
      deployments.push_back(
          a::caseForShot(start, shot.setup, shot.analysis.metrics.reservoirPressureAtT0Pa));
    }
    a::FitOptions options;
    options.parameters = a::fitParametersFrom(request.names, start);
    if (cancel)
      throw FitCancelled{};
    result = a::fitShots(deployments, analyses, options, [&](const std::string& text) {
      line(text);
      if (cancel)
        throw FitCancelled{};
    });

    overrides = fittedOverrides(result, start);
    const m::Case fitted = m::parseCase(request.document, request.baseDirectory, overrides);
    for (std::size_t s = 0; s < shots.size(); ++s) {
      if (cancel)
        throw FitCancelled{};
      const a::ShotAnalysis& shot = analyses[s];
      const a::Prediction& model =
          before.emplace_back(a::predictShot(deployments[s], shot, options.ratingEndS));
      after.push_back(a::predictShot(
          a::caseForShot(fitted, shots[s].setup, shot.metrics.reservoirPressureAtT0Pa), shot,
          options.ratingEndS));
      // The measured velocity from a little before T0 to the end of the model's curve.
      const double endS = model.timeS.empty() ? options.ratingEndS : model.timeS.back();
      std::vector<double> t, v;
      for (std::size_t i = 0; i < shot.timeS.size() && shot.timeS[i] <= endS; ++i) {
        if (shot.timeS[i] >= -5e-3) {
          t.push_back(shot.timeS[i]);
          v.push_back(shot.velocityMS[i]);
        }
      }
      measuredTimeS.push_back(std::move(t));
      measuredVelocityMS.push_back(std::move(v));
    }
    wallTimeS = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  }
};

ModelBench::ModelBench(const std::string& casePath, QWidget* parent) : QWidget(parent) {
  casePath_ = new QLineEdit(QString::fromStdString(casePath));
  casePath_->setObjectName("casePath");
  load_ = new QPushButton(tr("Load"));
  load_->setObjectName("load");
  caseText_ = new QPlainTextEdit;
  caseText_->setObjectName("caseText");
  caseText_->setLineWrapMode(QPlainTextEdit::NoWrap);
  run_ = new QPushButton(tr("Run"));
  run_->setObjectName("run");
  message_ = new QLabel;
  message_->setObjectName("message");
  message_->setWordWrap(true);

  sweepKey_ = new QComboBox;
  sweepKey_->setObjectName("sweepKey");
  sweepKey_->setEditable(true);
  sweepKey_->addItems({"target.standoff_m", "reservoir.pressure_gauge_Pa",
                       "reservoir.orifice_diameter_m", "bag.leak_area_m2",
                       "inflator.temperature_K"});
  sweepFrom_ = new QLineEdit("0");
  sweepFrom_->setObjectName("sweepFrom");
  sweepTo_ = new QLineEdit("0.254");
  sweepTo_->setObjectName("sweepTo");
  sweepPoints_ = new QSpinBox;
  sweepPoints_->setObjectName("sweepPoints");
  sweepPoints_->setRange(2, 100);
  sweepPoints_->setValue(11);
  sweep_ = new QPushButton(tr("Sweep"));
  sweep_->setObjectName("sweep");
  cancel_ = new QPushButton(tr("Cancel"));
  cancel_->setObjectName("cancel");
  progress_ = new QProgressBar;
  progress_->setObjectName("progress");
  progress_->setRange(0, 100);
  progress_->setValue(0);

  curvesPlot_ = new Plot(tr("Deployment"), tr("time (ms)"), tr("P gauge, v"));
  curvesPlot_->setObjectName("curvesPlot");
  // Two sweep plots rather than one with a right axis: Plot zooms, scales and reads out its
  // left axis only, so each peak gets its own axis, readout and unit.
  sweepPlot_ = new Plot(tr("Sweep: peak velocity"), tr("swept value (SI)"), tr("peak velocity"));
  sweepPlot_->setObjectName("sweepPlot");
  sweepPressurePlot_ =
      new Plot(tr("Sweep: peak bag pressure"), tr("swept value (SI)"), tr("peak P2"));
  sweepPressurePlot_->setObjectName("sweepPressurePlot");

  energyPlot_ = new QwtPlot;
  energyPlot_->setObjectName("energyPlot");
  energyPlot_->setTitle(QwtText(tr("Energy at the end (J)")));
  energyPlot_->setAxisTitle(QwtPlot::yLeft, tr("energy (J)"));
  energyPlot_->setAxisScaleDraw(QwtPlot::xBottom, new EnergyScaleDraw);
  energyPlot_->setAxisScale(QwtPlot::xBottom, -0.5, kEnergyNames.size() - 0.5, 1.0);
  energyPlot_->setAxisMaxMinor(QwtPlot::xBottom, 0);
  auto* grid = new QwtPlotGrid;
  grid->enableX(false);
  grid->attach(energyPlot_);
  energyBars_ = new QwtPlotBarChart(tr("energy"));
  energyBars_->setLayoutPolicy(QwtPlotBarChart::AutoAdjustSamples);
  energyBars_->attach(energyPlot_);

  summary_ = new QTableWidget(0, 2);
  summary_->setObjectName("summary");
  summary_->setHorizontalHeaderLabels({tr("quantity"), tr("value")});
  summary_->horizontalHeader()->setStretchLastSection(true);
  summary_->verticalHeader()->setVisible(false);

  auto* fileRow = new QHBoxLayout;
  fileRow->addWidget(new QLabel(tr("Case")));
  fileRow->addWidget(casePath_, 1);
  fileRow->addWidget(load_);
  fileRow->addWidget(run_);

  auto* sweepRow = new QHBoxLayout;
  sweepRow->addWidget(new QLabel(tr("Sweep")));
  sweepRow->addWidget(sweepKey_, 1);
  sweepRow->addWidget(new QLabel(tr("from")));
  sweepRow->addWidget(sweepFrom_);
  sweepRow->addWidget(new QLabel(tr("to")));
  sweepRow->addWidget(sweepTo_);
  sweepRow->addWidget(new QLabel(tr("points")));
  sweepRow->addWidget(sweepPoints_);
  sweepRow->addWidget(sweep_);
  sweepRow->addWidget(cancel_);
  sweepRow->addWidget(progress_, 1);

  auto* left = new QWidget;
  auto* leftLayout = new QVBoxLayout(left);
  leftLayout->setContentsMargins(0, 0, 0, 0);
  leftLayout->addWidget(caseText_, 3);
  leftLayout->addWidget(summary_, 1);

  auto* plots = new QWidget;
  auto* plotGrid = new QGridLayout(plots);
  plotGrid->setContentsMargins(0, 0, 0, 0);
  plotGrid->addWidget(curvesPlot_, 0, 0, 1, 3);
  plotGrid->addWidget(energyPlot_, 1, 0);
  plotGrid->addWidget(sweepPlot_, 1, 1);
  plotGrid->addWidget(sweepPressurePlot_, 1, 2);
  auto* modelPage = new QWidget;
  auto* modelLayout = new QVBoxLayout(modelPage);
  modelLayout->addWidget(plots, 1);
  modelLayout->addLayout(sweepRow);

  pages_ = new QTabWidget;
  pages_->setObjectName("benchPages");
  pages_->addTab(modelPage, tr("Run and sweep"));
  fitPage_ = makeFitPage();
  pages_->addTab(fitPage_, tr("Fit to runs"));

  auto* splitter = new QSplitter;
  splitter->addWidget(left);
  splitter->addWidget(pages_);
  splitter->setStretchFactor(1, 2);

  auto* layout = new QVBoxLayout(this);
  layout->addLayout(fileRow);
  layout->addWidget(message_);
  layout->addWidget(splitter, 1);

  connect(load_, &QPushButton::clicked, this, &ModelBench::loadCase);
  connect(run_, &QPushButton::clicked, this, &ModelBench::runCase);
  connect(sweep_, &QPushButton::clicked, this, &ModelBench::startSweep);
  connect(cancel_, &QPushButton::clicked, this, &ModelBench::cancelSweep);
  connect(caseText_, &QPlainTextEdit::textChanged, this, &ModelBench::validateText);
  connect(fit_, &QPushButton::clicked, this, &ModelBench::startFit);
  connect(fitCancel_, &QPushButton::clicked, this, &ModelBench::cancelFit);
  connect(fitApply_, &QPushButton::clicked, this, &ModelBench::applyFit);
  connect(&DisplayUnits::instance(), &DisplayUnits::changed, this, &ModelBench::redraw);

  updateButtons();
  loadCase();
  redraw();
}

QWidget* ModelBench::makeFitPage() {
  fitDatabase_ = new QLineEdit(QString::fromStdString(db::Database::defaultPath()));
  fitDatabase_->setObjectName("fitDatabase");
  fitRuns_ = new QLineEdit;
  fitRuns_->setObjectName("fitRuns");
  fitRuns_->setPlaceholderText(tr("run ids, e.g. 3, 4, 5 (or select them in the runs browser)"));
  fit_ = new QPushButton(tr("Fit"));
  fit_->setObjectName("fit");
  fitCancel_ = new QPushButton(tr("Cancel"));
  fitCancel_->setObjectName("fitCancel");
  fitApply_ = new QPushButton(tr("Apply to case"));
  fitApply_->setObjectName("fitApply");
  fitApply_->setToolTip(tr("Write the fitted values into the case text, for Run and Sweep"));
  fitMessage_ = new QLabel;
  fitMessage_->setObjectName("fitMessage");
  fitMessage_->setWordWrap(true);
  fitProgress_ = new QPlainTextEdit;
  fitProgress_->setObjectName("fitProgress");
  fitProgress_->setReadOnly(true);
  fitProgress_->setLineWrapMode(QPlainTextEdit::NoWrap);
  fitProgress_->setMaximumBlockCount(500);
  fitTable_ = new QTableWidget(0, 3);
  fitTable_->setObjectName("fitTable");
  fitTable_->setHorizontalHeaderLabels({tr("quantity"), tr("before"), tr("after")});
  fitTable_->horizontalHeader()->setStretchLastSection(true);
  fitTable_->verticalHeader()->setVisible(false);
  fitPlot_ = new Plot(tr("Fit: target velocity"), tr("time from T0 (ms)"), tr("velocity"));
  fitPlot_->setObjectName("fitPlot");

  auto* sourceRow = new QHBoxLayout;
  sourceRow->addWidget(new QLabel(tr("Database")));
  sourceRow->addWidget(fitDatabase_, 2);
  sourceRow->addWidget(new QLabel(tr("runs")));
  sourceRow->addWidget(fitRuns_, 1);
  auto* paramRow = new QHBoxLayout;
  paramRow->addWidget(new QLabel(tr("Fit")));
  for (const FitChoice& choice : kFitChoices) {
    auto* box = new QCheckBox(QString::fromUtf8(choice.name));
    box->setObjectName(QString("fitParam_") + choice.name);
    box->setToolTip(QString::fromUtf8(choice.key));
    box->setChecked(choice.checked);
    fitParams_[choice.name] = box;
    paramRow->addWidget(box);
  }
  paramRow->addStretch(1);
  paramRow->addWidget(fit_);
  paramRow->addWidget(fitCancel_);
  paramRow->addWidget(fitApply_);

  auto* results = new QSplitter(Qt::Vertical);
  results->addWidget(fitTable_);
  results->addWidget(fitPlot_);
  results->addWidget(fitProgress_);
  // The plot gets the height; the iteration log a few lines (it scrolls).
  results->setStretchFactor(0, 2);
  results->setStretchFactor(1, 4);
  results->setStretchFactor(2, 1);
  results->setSizes({200, 320, 90});

  auto* page = new QWidget;
  auto* layout = new QVBoxLayout(page);
  layout->addLayout(sourceRow);
  layout->addLayout(paramRow);
  layout->addWidget(fitMessage_);
  layout->addWidget(results, 1);
  return page;
}

ModelBench::~ModelBench() {
  cancelRequested_ = true;
  fitCancelRequested_ = true;
  worker_.waitForFinished();
  fitWorker_.waitForFinished();
}

void ModelBench::setFitRuns(const std::string& databasePath,
                            const std::vector<std::int64_t>& runs) {
  fitDatabase_->setText(QString::fromStdString(databasePath));
  QStringList ids;
  for (const std::int64_t id : runs)
    ids << QString::number(id);
  fitRuns_->setText(ids.join(", "));
  if (!runs.empty())
    pages_->setCurrentWidget(fitPage_);  // runs were chosen to be fitted: show the fit
}

void ModelBench::showMessage(const QString& text, bool error) {
  message_->setStyleSheet(error ? "color: red;" : QString());
  message_->setText(text);
}

void ModelBench::showFitMessage(const QString& text, bool error) {
  fitMessage_->setStyleSheet(error ? "color: red;" : QString());
  fitMessage_->setText(text);
}

void ModelBench::updateButtons() {
  sweep_->setEnabled(textValid_ && !sweeping_);
  cancel_->setEnabled(sweeping_);
  fit_->setEnabled(textValid_ && !fitting_);
  fitCancel_->setEnabled(fitting_);
  fitApply_->setEnabled(fitOutcome_ != nullptr && !fitting_);
}

void ModelBench::loadCase() {
  const QString path = casePath_->text();
  QFile file(path);
  if (!file.open(QIODevice::ReadOnly | QIODevice::Text)) {
    showMessage(tr("%1: cannot be read (%2)").arg(path, file.errorString()), true);
    return;
  }
  baseDirectory_ = std::filesystem::path(path.toStdString()).parent_path().string();
  fitOutcome_.reset();  // another case: the last fit's values are not for it
  fitAppliedText_.clear();
  showFit();
  caseText_->setPlainText(QString::fromUtf8(file.readAll()));  // validates it
}

void ModelBench::validateText() {
  try {
    m::parseCase(parseDocument(caseText_->toPlainText()), baseDirectory_);
    textValid_ = true;
    showMessage(QString(), false);
  } catch (const std::exception& e) {
    textValid_ = false;
    showMessage(describe(e), true);
  }
  updateButtons();
}

void ModelBench::redraw() {
  showRun();
  showSweep();
  showFit();
}

void ModelBench::runCase() {
  RunShown shownRun;
  try {
    shownRun.deployment = m::parseCase(parseDocument(caseText_->toPlainText()), baseDirectory_);
    shownRun.result = m::simulate(shownRun.deployment);
  } catch (const std::exception& e) {
    showMessage(describe(e), true);
    return;
  }
  lastRun_ = std::move(shownRun);
  showRun();
  const m::Summary& s = lastRun_->result.summary;
  showMessage(tr("ran %1 samples in %2 ms")
                  .arg(lastRun_->result.series.size())
                  .arg(s.wallTimeS * 1e3, 0, 'f', 1),
              false);
}

void ModelBench::showRun() {
  const DisplayUnits& units = DisplayUnits::instance();
  curvesPlot_->setAxisLabel(QwtPlot::yLeft, tr("P gauge (%1), v (%2)")
                                                .arg(units.unit(Quantity::GaugePressure),
                                                     units.unit(Quantity::Velocity)));
  if (!lastRun_)
    return;
  const m::Case& c = lastRun_->deployment;
  const double ambient = c.gas.ambientPressurePa;
  std::vector<double> t, bag, reservoir, velocity;
  for (const m::Sample& s : lastRun_->result.series) {
    t.push_back(s.tS * 1e3);
    bag.push_back(units.fromSi(Quantity::GaugePressure, s.bagPressurePa - ambient));
    reservoir.push_back(units.fromSi(Quantity::GaugePressure, s.reservoirPressurePa - ambient));
    velocity.push_back(units.fromSi(Quantity::Velocity, s.targetVelocityMS));
  }
  curvesPlot_->clearCurves();
  if (c.source == m::Source::Reservoir)
    curvesPlot_->setCurve(units.titled(tr("P_R"), Quantity::GaugePressure), t, reservoir,
                          modelPen(2));
  curvesPlot_->setCurve(units.titled(tr("P_bag"), Quantity::GaugePressure), t, bag, modelPen(0));
  curvesPlot_->setCurve(units.titled(tr("target velocity"), Quantity::Velocity), t, velocity,
                        modelPen(1));

  const m::Summary& s = lastRun_->result.summary;
  const m::EnergyBudget& e = s.finalEnergy;
  energyBars_->setSamples(
      QVector<double>{e.released, e.bagInternal, e.bagExpansion, e.vent, e.targetKinetic});
  energyPlot_->replot();

  const QList<QPair<QString, QString>> rows = {
      {units.titled(tr("peak target velocity"), Quantity::Velocity),
       QString::number(units.fromSi(Quantity::Velocity, s.peakTargetVelocityMS), 'f', 3)},
      {tr("time of peak velocity (ms)"),
       QString::number(s.timeOfPeakTargetVelocityS * 1e3, 'f', 2)},
      {units.titled(tr("peak bag pressure"), Quantity::GaugePressure),
       QString::number(units.fromSi(Quantity::GaugePressure, s.peakBagPressureGaugePa), 'f', 2)},
      {tr("time of peak pressure (ms)"), QString::number(s.timeOfPeakBagPressureS * 1e3, 'f', 2)},
      {tr("energy closure error"), QString::number(s.maxClosureRelativeError, 'g', 2)},
  };
  summary_->setRowCount(rows.size());
  for (int i = 0; i < rows.size(); ++i) {
    summary_->setItem(i, 0, cell(rows[i].first));
    summary_->setItem(i, 1, cell(rows[i].second));
  }
  summary_->resizeColumnToContents(0);
}

void ModelBench::startSweep() {
  if (sweeping_)
    return;
  json document;
  try {
    document = parseDocument(caseText_->toPlainText());
  } catch (const std::exception& e) {
    showMessage(describe(e), true);
    return;
  }
  bool fromOk = false, toOk = false;
  const double from = sweepFrom_->text().toDouble(&fromOk);
  const double to = sweepTo_->text().toDouble(&toOk);
  if (!fromOk || !toOk) {
    showMessage(tr("sweep: 'from' and 'to' must be numbers (SI)"), true);
    return;
  }
  const std::string key = sweepKey_->currentText().trimmed().toStdString();
  const int n = sweepPoints_->value();
  std::vector<double> values;
  for (int i = 0; i < n; ++i)
    values.push_back(from + (to - from) * i / (n - 1));

  sweeping_ = true;
  sweepTotal_ = n;
  sweepKeyName_ = key;
  sweepX_.clear();
  sweepVelocityMS_.clear();
  sweepBagPressurePa_.clear();
  showSweep();
  progress_->setValue(0);
  cancelRequested_ = false;
  updateButtons();
  showMessage(tr("sweeping %1 over %2 points").arg(QString::fromStdString(key)).arg(n), false);

  const std::string base = baseDirectory_;
  worker_ = QtConcurrent::run([this, document = std::move(document), base, key, values] {
    QString error;
    for (std::size_t i = 0; i < values.size() && !cancelRequested_; ++i) {
      try {
        const m::Case c = m::parseCase(document, base, {key + "=" + json(values[i]).dump()});
        const m::Summary summary = m::simulateSummary(c);
        QMetaObject::invokeMethod(
            this,
            [this, x = values[i], v = summary.peakTargetVelocityMS,
             p = summary.peakBagPressureGaugePa] { onSweepPoint(x, v, p); },
            Qt::QueuedConnection);
      } catch (const std::exception& e) {
        error = describe(e);
        break;
      }
    }
    QMetaObject::invokeMethod(
        this, [this, error] { onSweepDone(error); }, Qt::QueuedConnection);
  });
}

void ModelBench::cancelSweep() {
  cancelRequested_ = true;
}

void ModelBench::onSweepPoint(double value, double peakVelocityMS, double peakBagPressureGaugePa) {
  sweepX_.push_back(value);
  sweepVelocityMS_.push_back(peakVelocityMS);
  sweepBagPressurePa_.push_back(peakBagPressureGaugePa);
  showSweep();
  progress_->setValue(100 * static_cast<int>(sweepX_.size()) / sweepTotal_);
}

/// The swept value stays in SI, with the unit its key names (the case file is SI).
void ModelBench::showSweep() {
  const DisplayUnits& units = DisplayUnits::instance();
  const QString x =
      sweepKeyName_.empty() ? tr("swept value (SI)") : QString::fromStdString(sweepKeyName_);
  const QString velocity = units.titled(tr("peak target velocity"), Quantity::Velocity);
  const QString pressure = units.titled(tr("peak bag pressure P2"), Quantity::GaugePressure);
  sweepPlot_->setAxisLabel(QwtPlot::xBottom, x);
  sweepPlot_->setAxisLabel(QwtPlot::yLeft, velocity);
  sweepPressurePlot_->setAxisLabel(QwtPlot::xBottom, x);
  sweepPressurePlot_->setAxisLabel(QwtPlot::yLeft, pressure);
  sweepPlot_->clearCurves();
  sweepPressurePlot_->clearCurves();
  if (sweepX_.empty())
    return;
  sweepPlot_->setCurve(velocity, sweepX_, units.fromSi(Quantity::Velocity, sweepVelocityMS_),
                       modelPen(0));
  sweepPressurePlot_->setCurve(
      pressure, sweepX_, units.fromSi(Quantity::GaugePressure, sweepBagPressurePa_), modelPen(1));
}

void ModelBench::onSweepDone(const QString& error) {
  sweeping_ = false;
  updateButtons();
  const int done = static_cast<int>(sweepX_.size());
  if (!error.isEmpty())
    showMessage(tr("sweep stopped after %1 of %2 points: %3").arg(done).arg(sweepTotal_).arg(error),
                true);
  else if (done < sweepTotal_)
    showMessage(tr("sweep cancelled after %1 of %2 points").arg(done).arg(sweepTotal_), false);
  else
    showMessage(tr("sweep done: %1 points").arg(done), false);
}

void ModelBench::startFit() {
  if (fitting_)
    return;
  FitRequest request;
  try {
    request.caseText = caseText_->toPlainText();
    request.document = parseDocument(request.caseText);
    request.runs = parseRunIds(fitRuns_->text());
  } catch (const std::exception& e) {
    showFitMessage(describe(e), true);
    return;
  }
  request.baseDirectory = baseDirectory_;
  request.databasePath = fitDatabase_->text().trimmed().toStdString();
  for (const FitChoice& choice : kFitChoices)
    if (fitParams_.at(choice.name)->isChecked())
      request.names += (request.names.empty() ? "" : ",") + std::string(choice.name);
  if (request.runs.empty()) {
    showFitMessage(tr("no runs to fit: select runs in the runs browser, or type their ids in "
                      "'runs' (e.g. 3, 4, 5)"),
                   true);
    return;
  }
  if (request.names.empty()) {
    showFitMessage(tr("no parameter to fit: tick at least one (e.g. xi and cd)"), true);
    return;
  }
  if (request.databasePath.empty()) {
    showFitMessage(tr("no database: type its path in 'Database'"), true);
    return;
  }

  fitting_ = true;
  fitCancelRequested_ = false;
  updateButtons();
  fitProgress_->clear();
  showFitMessage(tr("fitting %1 to %2 run(s)…")
                     .arg(QString::fromStdString(request.names))
                     .arg(request.runs.size()),
                 false);
  fitWorker_ = QtConcurrent::run([this, request = std::move(request)] {
    auto outcome = std::make_shared<FitOutcome>();
    QString error;
    bool cancelled = false;
    try {
      outcome->compute(request, fitCancelRequested_, [this](const std::string& line) {
        QMetaObject::invokeMethod(
            this,
            [this, text = QString::fromStdString(line)] { fitProgress_->appendPlainText(text); },
            Qt::QueuedConnection);
      });
    } catch (const FitCancelled&) {
      cancelled = true;
    } catch (const std::exception& e) {
      error = describe(e);
    }
    std::shared_ptr<const FitOutcome> done;
    if (!cancelled && error.isEmpty())
      done = std::move(outcome);
    QMetaObject::invokeMethod(
        this, [this, done, error, cancelled] { onFitDone(done, error, cancelled); },
        Qt::QueuedConnection);
  });
}

void ModelBench::cancelFit() {
  fitCancelRequested_ = true;
}

void ModelBench::onFitDone(const std::shared_ptr<const FitOutcome>& outcome, const QString& error,
                           bool cancelled) {
  fitting_ = false;
  if (cancelled) {
    showFitMessage(tr("fit cancelled: the results shown are those of the previous fit"), false);
  } else if (!error.isEmpty()) {
    showFitMessage(tr("fit failed: %1").arg(error), true);
  } else {
    fitOutcome_ = outcome;
    fitAppliedText_.clear();
    showFit();
    const a::FitResult& r = outcome->result;
    showFitMessage(tr("fit done in %1 s: cost %2 → %3, %4")
                       .arg(outcome->wallTimeS, 0, 'f', 2)
                       .arg(r.costBefore, 0, 'g', 4)
                       .arg(r.costAfter, 0, 'g', 4)
                       .arg(QString::fromStdString(r.stopReason)),
                   false);
  }
  updateButtons();
}

/// The table: each parameter's start value → fitted value ± standard error (SI, the case
/// key's unit); each run's ISO 18571 ratings of velocity and P2 before and after; the cost (mean
/// square residual: velocity in m/s, P2 in 10 kPa) before and after; why the fit stopped.
/// The plot: each run's measured velocity (solid), the model with the start case (dashed) and
/// with the fitted case (solid, thick), in display units against ms from T0.
void ModelBench::showFit() {
  const DisplayUnits& units = DisplayUnits::instance();
  fitTable_->setRowCount(0);
  fitPlot_->clearCurves();
  fitPlot_->setAxisLabel(QwtPlot::yLeft, units.titled(tr("target velocity"), Quantity::Velocity));
  if (!fitOutcome_)
    return;
  const FitOutcome& f = *fitOutcome_;
  const a::FitResult& r = f.result;

  auto addRow = [this](const QString& what, QTableWidgetItem* before, QTableWidgetItem* after) {
    const int row = fitTable_->rowCount();
    fitTable_->insertRow(row);
    fitTable_->setItem(row, 0, cell(what));
    fitTable_->setItem(row, 1, before);
    fitTable_->setItem(row, 2, after);
  };
  for (std::size_t j = 0; j < r.keys.size() && j < r.values.size(); ++j) {
    const FitChoice* choice = choiceForKey(r.keys[j]);
    const char* unit = choice != nullptr ? choice->unit : "";
    const QString name = choice != nullptr ? QString::fromUtf8(choice->name) : QString();
    const double se = j < r.standardErrors.size() ? r.standardErrors[j] : 0.0;
    const QString error =
        std::isfinite(se) ? QString::number(se, 'g', 2) : tr("∞ (the runs do not determine it)");
    const double initial = j < r.parameters.size() ? r.parameters[j].initial : 0.0;
    addRow(QString("%1 (%2)").arg(name, QString::fromStdString(r.keys[j])),
           cell(withUnit(initial, unit), initial),
           cell(QString("%1 ± %2%3")
                    .arg(QString::number(r.values[j], 'g', 6), error,
                         *unit != '\0' ? " " + QString::fromUtf8(unit) : QString()),
                r.values[j]));
  }
  for (std::size_t s = 0; s < f.runs.size(); ++s) {
    const QString run = tr("run %1").arg(f.runs[s]);
    if (s < r.velocityBefore.size() && s < r.velocityAfter.size())
      addRow(tr("%1 ISO 18571 velocity").arg(run),
             cell(ratingText(r.velocityBefore[s]), r.velocityBefore[s].total),
             cell(ratingText(r.velocityAfter[s]), r.velocityAfter[s].total));
    if (s < r.pressureBefore.size() && s < r.pressureAfter.size())
      addRow(tr("%1 ISO 18571 P2").arg(run),
             cell(ratingText(r.pressureBefore[s]), r.pressureBefore[s].total),
             cell(ratingText(r.pressureAfter[s]), r.pressureAfter[s].total));
  }
  addRow(tr("cost (mean square residual)"),
         cell(QString::number(r.costBefore, 'g', 4), r.costBefore),
         cell(QString::number(r.costAfter, 'g', 4), r.costAfter));
  addRow(tr("stop reason"), cell(QString()),
         cell(tr("%1 (%2 iterations, %3 model runs)")
                  .arg(QString::fromStdString(r.stopReason))
                  .arg(r.iterations)
                  .arg(r.modelRuns)));
  fitTable_->resizeColumnsToContents();

  auto ms = [](const std::vector<double>& seconds) {
    std::vector<double> out;
    out.reserve(seconds.size());
    for (const double t : seconds)
      out.push_back(t * 1e3);
    return out;
  };
  for (std::size_t s = 0; s < f.runs.size(); ++s) {
    const int index = static_cast<int>(s);
    const QString run = tr("run %1").arg(f.runs[s]);
    fitPlot_->setCurve(run + tr(" measured"), ms(f.measuredTimeS[s]),
                       units.fromSi(Quantity::Velocity, f.measuredVelocityMS[s]),
                       measuredPen(index));
    fitPlot_->setCurve(run + tr(" model before"), ms(f.before[s].timeS),
                       units.fromSi(Quantity::Velocity, f.before[s].velocityMS), modelPen(index));
    QPen afterPen = modelPen(index);
    afterPen.setStyle(Qt::SolidLine);
    afterPen.setWidthF(3.0);
    fitPlot_->setCurve(run + tr(" model after"), ms(f.after[s].timeS),
                       units.fromSi(Quantity::Velocity, f.after[s].velocityMS), afterPen);
  }
}

/// The fitted values written into the case text (Run and Sweep then use them). A bag given as
/// a file is copied into the case first: the bag file itself is left as it is. Refused when the
/// text is no longer the one the fit started from; a no-op on the text it wrote itself.
void ModelBench::applyFit() {
  if (!fitOutcome_)
    return;
  const QString current = caseText_->toPlainText();
  if (!fitAppliedText_.isEmpty() && current == fitAppliedText_) {
    showFitMessage(tr("the fitted values are already in the case"), false);
    return;
  }
  if (current != fitOutcome_->caseText) {
    showFitMessage(tr("the case changed since the fit: fit again"), true);
    return;
  }
  ordered_json document;
  std::string bagFile;
  try {
    document = parseDocument<ordered_json>(current);
    bagFile = inlineBagFile(document, baseDirectory_);
    for (const std::string& assignment : fitOutcome_->overrides)
      setKey(document, assignment);
    m::parseCase(json::parse(document.dump()), baseDirectory_);  // still a valid case
  } catch (const std::exception& e) {
    showFitMessage(tr("cannot apply the fit: %1").arg(describe(e)), true);
    return;
  }
  caseText_->setPlainText(QString::fromStdString(document.dump(2)));
  fitAppliedText_ = caseText_->toPlainText();
  QString text = tr("fitted values written into the case: Run and Sweep use them");
  if (!bagFile.empty())
    text += tr(" (the bag parameters of %1 are now in the case; that file is unchanged)")
                .arg(QString::fromStdString(bagFile));
  showFitMessage(text, false);
}

}  // namespace ats::gui
