#include "gui/tank_page.h"

#include <exception>
#include <optional>
#include <vector>

#include <QFileDialog>
#include <QFormLayout>
#include <QGridLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QVBoxLayout>

#include "gui/display_units.h"
#include "gui/plot.h"
#include "model/error.h"
#include "model/gas.h"
#include "model/tank_test.h"

namespace ats::gui {
namespace {

namespace m = ats::model;

constexpr double kCubicMetrePerLitre = 1e-3;
constexpr double kKilogramPerGram = 1e-3;
// T_i when no mass loss is given: the default of `ats tank` (cli/tank_command.cpp, MODEL.md §3).
constexpr double kDefaultInflatorTemperatureK = 750.0;

QLineEdit* makeEdit(const QString& name, const QString& text, QWidget* parent) {
  auto* edit = new QLineEdit(text, parent);
  edit->setObjectName(name);
  return edit;
}

QLabel* makeResult(const QString& name, QWidget* parent) {
  auto* label = new QLabel(parent);
  label->setObjectName(name);
  label->setTextInteractionFlags(Qt::TextSelectableByMouse);
  return label;
}

/// The number in `edit`, or nullopt with the reason in `error` (empty text too, unless optional).
std::optional<double> readNumber(const QLineEdit* edit, const QString& field, QString* error) {
  bool ok = false;
  const QString text = edit->text().trimmed();
  const double value = text.toDouble(&ok);
  if (!ok) {
    *error = QString("%1: '%2' is not a number").arg(field, text);
    return std::nullopt;
  }
  return value;
}

}  // namespace

TankPage::TankPage(QWidget* parent) : QWidget(parent) {
  csvPath_ = makeEdit("csvPath", QString(), this);
  csvPath_->setPlaceholderText("tank pressure CSV (t_s or t_ms, and a pressure column)");
  browse_ = new QPushButton("Browse…", this);
  browse_->setObjectName("browse");
  tankVolume_ = makeEdit("tankVolume", "60", this);
  massLoss_ = makeEdit("massLoss", QString(), this);
  massLoss_->setPlaceholderText("optional: gives T_i by Eq 5 (else T_i = 750 K)");
  reservoirVolume_ = makeEdit("reservoirVolume", "36.2", this);
  analyse_ = new QPushButton("Analyse", this);
  analyse_->setObjectName("analyse");
  message_ = makeResult("message", this);
  message_->setWordWrap(true);
  message_->setStyleSheet("color: #b00000;");

  auto* pathRow = new QHBoxLayout;
  pathRow->addWidget(csvPath_, 1);
  pathRow->addWidget(browse_);
  auto* form = new QFormLayout;
  form->addRow("Tank CSV", pathRow);
  form->addRow("Tank volume V_T (L)", tankVolume_);
  form->addRow("Inflator mass loss (g)", massLoss_);
  form->addRow("ATS reservoir volume V_R (L)", reservoirVolume_);
  form->addRow(QString(), analyse_);
  form->addRow(message_);

  peakRise_ = makeResult("peakRise", this);
  energy_ = makeResult("energy", this);
  mass_ = makeResult("mass", this);
  temperature_ = makeResult("temperature", this);
  equivalentPressure_ = makeResult("equivalentPressure", this);
  auto* results = new QFormLayout;
  results->addRow("Peak tank pressure rise (Eq 2)", peakRise_);
  results->addRow("Inflator energy E_i (Eq 2)", energy_);
  results->addRow("Inflator gas mass M_i", mass_);
  results->addRow("Inflator gas temperature T_i", temperature_);
  results->addRow("Energy-equivalent reservoir (Eq 7)", equivalentPressure_);

  risePlot_ = new Plot("Tank pressure rise", "time (ms)",
                       DisplayUnits::instance().titled("rise", Quantity::Pressure), this);
  risePlot_->setObjectName("risePlot");
  energyPlot_ = new Plot("Inflator energy", "time (ms)", "energy (kJ)", this);
  energyPlot_->setObjectName("energyPlot");
  massFlowPlot_ = new Plot("Inflator mass flow", "time (ms)", "mass flow (g/s)", this);
  massFlowPlot_->setObjectName("massFlowPlot");
  temperaturePlot_ = new Plot("Tank temperature", "time (ms)", "temperature (K)", this);
  temperaturePlot_->setObjectName("temperaturePlot");
  auto* plots = new QGridLayout;
  plots->addWidget(risePlot_, 0, 0);
  plots->addWidget(energyPlot_, 0, 1);
  plots->addWidget(massFlowPlot_, 1, 0);
  plots->addWidget(temperaturePlot_, 1, 1);

  auto* top = new QHBoxLayout;
  top->addLayout(form, 1);
  top->addLayout(results, 1);
  auto* layout = new QVBoxLayout(this);
  layout->addLayout(top);
  layout->addLayout(plots, 1);

  connect(browse_, &QPushButton::clicked, this, &TankPage::browse);
  // The result shown is shown again in the new units (not analysed again: the form may have
  // been edited since).
  connect(&DisplayUnits::instance(), &DisplayUnits::changed, this, [this] {
    if (shown_)
      showResult(*shown_);
  });
  connect(analyse_, &QPushButton::clicked, this, [this] { analyseFile(csvPath_->text()); });
  connect(csvPath_, &QLineEdit::returnPressed, this, [this] { analyseFile(csvPath_->text()); });
}

void TankPage::browse() {
  const QString path = QFileDialog::getOpenFileName(this, "Tank pressure CSV", csvPath_->text(),
                                                    "CSV files (*.csv);;All files (*)");
  if (!path.isEmpty()) {
    csvPath_->setText(path);
    analyseFile(path);
  }
}

void TankPage::clearResult() {
  shown_.reset();
  for (QLabel* label : {peakRise_, energy_, mass_, temperature_, equivalentPressure_}) {
    label->clear();
  }
  for (Plot* plot : {risePlot_, energyPlot_, massFlowPlot_, temperaturePlot_}) {
    plot->clearCurves();
  }
}

void TankPage::showError(const QString& text) {
  clearResult();
  message_->setText(text);
}

void TankPage::analyseFile(const QString& path) {
  csvPath_->setText(path);
  clearResult();
  message_->clear();

  // The form, in SI. Range checks (positive volumes and mass) are the library's (analyzeTankTest).
  QString error;
  const auto tankVolumeL = readNumber(tankVolume_, "tank volume (L)", &error);
  const auto reservoirVolumeL =
      tankVolumeL ? readNumber(reservoirVolume_, "ATS reservoir volume (L)", &error) : std::nullopt;
  std::optional<double> massLossG;
  if (reservoirVolumeL && !massLoss_->text().trimmed().isEmpty()) {
    massLossG = readNumber(massLoss_, "inflator mass loss (g)", &error);
  }
  if (!error.isEmpty()) {
    showError(error);
    return;
  }
  // As `ats tank`: T_i is the default unless a mass loss gives it (Eq 5).
  m::TankTestInput input;
  input.tankVolumeM3 = *tankVolumeL * kCubicMetrePerLitre;
  input.reservoirVolumeM3 = *reservoirVolumeL * kCubicMetrePerLitre;
  input.inflatorTemperatureK = kDefaultInflatorTemperatureK;
  if (massLossG) {
    input.massLossKg = *massLossG * kKilogramPerGram;
  }

  m::TankTestResult r;
  try {
    const m::TankCurve curve = m::readTankCsv(path.toStdString());
    r = m::analyzeTankTest(curve, m::Gas(m::kPaperAir), input);
  } catch (const Error& e) {
    QString text = QString::fromStdString(e.what());
    if (!e.hint().empty()) {
      text += " — " + QString::fromStdString(e.hint());
    }
    showError(text);
    return;
  } catch (const std::exception& e) {
    showError(path + ": " + QString::fromStdString(e.what()));
    return;
  }

  shown_ = r;
  showResult(r);
}

void TankPage::showResult(const model::TankTestResult& r) {
  const DisplayUnits& units = DisplayUnits::instance();
  peakRise_->setText(units.text(Quantity::Pressure, r.peakRiseGaugePa, 2));
  energy_->setText(QString("%1 kJ").arg(r.inflatorEnergyJ / 1e3, 0, 'f', 2));
  mass_->setText(QString("%1 g (%2)")
                     .arg(r.inflatorMassKg / kKilogramPerGram, 0, 'f', 2)
                     .arg(r.temperatureFromMassLoss ? "measured" : "Eq 4"));
  temperature_->setText(QString("%1 K (%2); tank at the peak %3 K")
                            .arg(r.inflatorTemperatureK, 0, 'f', 0)
                            .arg(r.temperatureFromMassLoss ? "Eq 5" : "given")
                            .arg(r.peakTankTemperatureK, 0, 'f', 0));
  equivalentPressure_->setText(
      units.text(Quantity::GaugePressure, r.equivalentReservoirPressureGaugePa, 1));

  std::vector<double> tMs, rise, energyKJ, massFlowGS, temperatureK;
  for (const auto& p : r.curve) {
    tMs.push_back(p.tS * 1e3);
    rise.push_back(units.fromSi(Quantity::Pressure, p.riseGaugePa));
    energyKJ.push_back(p.energyJ / 1e3);
    massFlowGS.push_back(p.massFlowKgS / kKilogramPerGram);
    temperatureK.push_back(p.tankTemperatureK);
  }
  risePlot_->setAxisLabel(QwtPlot::yLeft, units.titled("rise", Quantity::Pressure));
  risePlot_->setCurve("tank rise", tMs, rise, measuredPen(0));
  energyPlot_->setCurve("E_i", tMs, energyKJ, measuredPen(1));
  massFlowPlot_->setCurve("mass flow", tMs, massFlowGS, measuredPen(2));
  temperaturePlot_->setCurve("tank temperature", tMs, temperatureK, measuredPen(3));
}

}  // namespace ats::gui
