#include "gui/model_bench.h"

#include <cmath>
#include <exception>
#include <filesystem>

#include <qwt_plot_barchart.h>
#include <qwt_plot_grid.h>
#include <qwt_scale_draw.h>
#include <qwt_text.h>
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
#include <QSpinBox>
#include <QSplitter>
#include <QTableWidget>
#include <QVBoxLayout>
#include <QtConcurrent>
#include <nlohmann/json.hpp>

#include "gui/plot.h"
#include "model/case_file.h"
#include "model/error.h"
#include "model/simulation.h"
#include "model/units.h"

namespace ats::gui {
namespace {

namespace m = ats::model;
namespace u = ats::units;
using nlohmann::json;

const QStringList kEnergyNames = {"released", "bag internal", "bag expansion", "vent",
                                  "target kinetic"};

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
json parseDocument(const QString& text) {
  try {
    return json::parse(text.toStdString());
  } catch (const json::parse_error& e) {
    throw InputError("case", std::string("not valid JSON: ") + e.what());
  }
}

QTableWidgetItem* cell(const QString& text) {
  auto* item = new QTableWidgetItem(text);
  item->setFlags(item->flags() & ~Qt::ItemIsEditable);
  return item;
}

}  // namespace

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
  cancel_->setEnabled(false);
  progress_ = new QProgressBar;
  progress_->setObjectName("progress");
  progress_->setRange(0, 100);
  progress_->setValue(0);

  curvesPlot_ = new Plot(tr("Deployment"), tr("time (ms)"), tr("P gauge (psig), v (ft/s)"));
  curvesPlot_->setObjectName("curvesPlot");
  sweepPlot_ = new Plot(tr("Sweep"), tr("swept value (SI)"), tr("peak target velocity (ft/s)"));
  sweepPlot_->setObjectName("sweepPlot");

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
  plotGrid->addWidget(curvesPlot_, 0, 0, 1, 2);
  plotGrid->addWidget(energyPlot_, 1, 0);
  plotGrid->addWidget(sweepPlot_, 1, 1);

  auto* splitter = new QSplitter;
  splitter->addWidget(left);
  splitter->addWidget(plots);
  splitter->setStretchFactor(1, 2);

  auto* layout = new QVBoxLayout(this);
  layout->addLayout(fileRow);
  layout->addWidget(message_);
  layout->addWidget(splitter, 1);
  layout->addLayout(sweepRow);

  connect(load_, &QPushButton::clicked, this, &ModelBench::loadCase);
  connect(run_, &QPushButton::clicked, this, &ModelBench::runCase);
  connect(sweep_, &QPushButton::clicked, this, &ModelBench::startSweep);
  connect(cancel_, &QPushButton::clicked, this, &ModelBench::cancelSweep);
  connect(caseText_, &QPlainTextEdit::textChanged, this, &ModelBench::validateText);

  loadCase();
}

ModelBench::~ModelBench() {
  cancelRequested_ = true;
  worker_.waitForFinished();
}

void ModelBench::showMessage(const QString& text, bool error) {
  message_->setStyleSheet(error ? "color: red;" : QString());
  message_->setText(text);
}

void ModelBench::loadCase() {
  const QString path = casePath_->text();
  QFile file(path);
  if (!file.open(QIODevice::ReadOnly | QIODevice::Text)) {
    showMessage(tr("%1: cannot be read (%2)").arg(path, file.errorString()), true);
    return;
  }
  baseDirectory_ = std::filesystem::path(path.toStdString()).parent_path().string();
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
  sweep_->setEnabled(textValid_ && !sweeping_);
}

void ModelBench::runCase() {
  m::Case c;
  m::SimulationResult result;
  try {
    c = m::parseCase(parseDocument(caseText_->toPlainText()), baseDirectory_);
    result = m::simulate(c);
  } catch (const std::exception& e) {
    showMessage(describe(e), true);
    return;
  }
  const double ambient = c.gas.ambientPressurePa;
  std::vector<double> t, bag, reservoir, velocity;
  for (const m::Sample& s : result.series) {
    t.push_back(s.tS * 1e3);
    bag.push_back(u::paToPsi(s.bagPressurePa - ambient));
    reservoir.push_back(u::paToPsi(s.reservoirPressurePa - ambient));
    velocity.push_back(u::mPerSToFtPerS(s.targetVelocityMS));
  }
  curvesPlot_->clearCurves();
  if (c.source == m::Source::Reservoir)
    curvesPlot_->setCurve(tr("P_R (psig)"), t, reservoir, modelPen(2));
  curvesPlot_->setCurve(tr("P_bag (psig)"), t, bag, modelPen(0));
  curvesPlot_->setCurve(tr("target velocity (ft/s)"), t, velocity, modelPen(1));

  const m::Summary& s = result.summary;
  const m::EnergyBudget& e = s.finalEnergy;
  energyBars_->setSamples(
      QVector<double>{e.released, e.bagInternal, e.bagExpansion, e.vent, e.targetKinetic});
  energyPlot_->replot();

  const QList<QPair<QString, QString>> rows = {
      {tr("peak target velocity (ft/s)"),
       QString::number(u::mPerSToFtPerS(s.peakTargetVelocityMS), 'f', 2)},
      {tr("peak target velocity (m/s)"), QString::number(s.peakTargetVelocityMS, 'f', 3)},
      {tr("time of peak velocity (ms)"),
       QString::number(s.timeOfPeakTargetVelocityS * 1e3, 'f', 2)},
      {tr("peak bag pressure (psig)"),
       QString::number(u::paToPsi(s.peakBagPressureGaugePa), 'f', 2)},
      {tr("peak bag pressure (kPa gauge)"),
       QString::number(s.peakBagPressureGaugePa / 1e3, 'f', 2)},
      {tr("time of peak pressure (ms)"), QString::number(s.timeOfPeakBagPressureS * 1e3, 'f', 2)},
      {tr("energy closure error"), QString::number(s.maxClosureRelativeError, 'g', 2)},
  };
  summary_->setRowCount(rows.size());
  for (int i = 0; i < rows.size(); ++i) {
    summary_->setItem(i, 0, cell(rows[i].first));
    summary_->setItem(i, 1, cell(rows[i].second));
  }
  summary_->resizeColumnToContents(0);
  showMessage(
      tr("ran %1 samples in %2 ms").arg(result.series.size()).arg(s.wallTimeS * 1e3, 0, 'f', 1),
      false);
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
  sweepDone_ = 0;
  sweepX_.clear();
  sweepVelocityFtS_.clear();
  sweepPlot_->clearCurves();
  progress_->setValue(0);
  sweep_->setEnabled(false);
  cancel_->setEnabled(true);
  cancelRequested_ = false;
  showMessage(tr("sweeping %1 over %2 points").arg(QString::fromStdString(key)).arg(n), false);

  const std::string base = baseDirectory_;
  worker_ = QtConcurrent::run([this, document = std::move(document), base, key, values] {
    QString error;
    for (int i = 0; i < static_cast<int>(values.size()) && !cancelRequested_; ++i) {
      try {
        const m::Case c = m::parseCase(document, base, {key + "=" + json(values[i]).dump()});
        const double peak = m::simulateSummary(c).peakTargetVelocityMS;
        QMetaObject::invokeMethod(
            this, [this, i, x = values[i], peak] { onSweepPoint(i, x, peak); },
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

void ModelBench::onSweepPoint(int, double value, double peakVelocityMS) {
  ++sweepDone_;
  sweepX_.push_back(value);
  sweepVelocityFtS_.push_back(u::mPerSToFtPerS(peakVelocityMS));
  sweepPlot_->setCurve(tr("peak target velocity (ft/s)"), sweepX_, sweepVelocityFtS_, modelPen(0));
  progress_->setValue(100 * sweepDone_ / sweepTotal_);
}

void ModelBench::onSweepDone(const QString& error) {
  sweeping_ = false;
  cancel_->setEnabled(false);
  sweep_->setEnabled(textValid_);
  if (!error.isEmpty())
    showMessage(
        tr("sweep stopped after %1 of %2 points: %3").arg(sweepDone_).arg(sweepTotal_).arg(error),
        true);
  else if (sweepDone_ < sweepTotal_)
    showMessage(tr("sweep cancelled after %1 of %2 points").arg(sweepDone_).arg(sweepTotal_),
                false);
  else
    showMessage(tr("sweep done: %1 points").arg(sweepDone_), false);
}

}  // namespace ats::gui
