#include "gui/setup_form.h"

#include <cmath>
#include <filesystem>
#include <limits>

#include <QFileDialog>
#include <QFileInfo>
#include <QGridLayout>
#include <QGroupBox>
#include <QLabel>
#include <QLineEdit>
#include <QLocale>
#include <QSignalBlocker>
#include <QToolButton>
#include <QVBoxLayout>
#include <nlohmann/json.hpp>

#include "gui/result_view.h"
#include "model/simulation.h"

namespace ats::gui {
namespace {

/// A number as the form shows it: up to six significant digits, no trailing zeros.
QString formNumber(double value) {
  return QLocale::c().toString(value, 'g', 6);
}

/// The dimensional fields and what they measure; the others are text or kg.
const std::map<QString, Quantity>& dimensionalFields() {
  static const std::map<QString, Quantity> fields = {{"standoff", Quantity::Length},
                                                     {"pressure", Quantity::GaugePressure},
                                                     {"orifice", Quantity::Length}};
  return fields;
}

}  // namespace

QString formFieldOf(const std::string& key) {
  static const std::map<std::string, QString> fields = {
      {"operator", "operator"},
      {"bag.id", "bagId"},
      {"bag.case", "bagCase"},
      {"target.name", "targetName"},
      {"target.mass_kg", "targetMass"},
      {"target.standoff_m", "standoff"},
      {"reservoir.pressure_gauge_Pa", "pressure"},
      {"reservoir.orifice_diameter_m", "orifice"},
      {"diaphragm", "diaphragm"},
      {"vents", "vents"},
      {"notes", "notes"},
  };
  const auto it = fields.find(key);
  return it == fields.end() ? QString() : it->second;
}

SetupForm::SetupForm(const daq::RigFile& rig, const rig::ShotSetup& initial, QWidget* parent)
    : QWidget(parent),
      limits_(rig.limits),
      initial_(initial),
      units_(DisplayUnits::instance().system()) {
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);

  auto* setupBox = new QGroupBox("1. Setup", this);
  setupBox->setObjectName("setupBox");
  formArea_ = setupBox;
  auto* grid = new QGridLayout(setupBox);
  grid->setColumnStretch(1, 1);
  grid->setVerticalSpacing(2);
  grid->setHorizontalSpacing(6);
  layout->addWidget(setupBox);

  addField("operator", "Operator", "", QString::fromStdString(initial.operatorName),
           "Who fires the shot (recorded with the run and with acknowledged warnings).", false);
  addField("bagId", "Bag", "", QString::fromStdString(initial.bagId),
           "Which bag is fired: type, lot, number.", false);
  addField("bagCase", "Bag model", "", QString::fromStdString(initial.bagCasePath),
           "The bag's parameter set (*.case.json) the model predicts the shot with.", false);
  addField("targetName", "Target", "", QString::fromStdString(initial.targetName),
           "The target plate, e.g. \"small target\".", false);
  addField("targetMass", "Target mass", "kg", formNumber(initial.targetMassKg),
           "The moving mass of the target, kg.", true);
  addField("standoff", "Standoff", "", "", "Distance from the folded bag to the target plate.",
           true);
  addField("pressure", "Reservoir pressure", "", "", "", true);
  addField("orifice", "Orifice diameter", "", "",
           "Diameter of the orifice between reservoir and bag.", true);
  showDimension("standoff", initial.standoffM);
  showDimension("pressure", initial.reservoirPressureGaugePa);
  showDimension("orifice", initial.orificeDiameterM);
  showUnitLabels();
  addField("diaphragm", "Diaphragm", "", QString::fromStdString(initial.diaphragm),
           "Material and thickness of the burst diaphragm.", false);
  addField("vents", "Vents", "", QString::fromStdString(initial.vents),
           "The bag's vents as fitted, in words.", false);
  addField("notes", "Notes", "", QString::fromStdString(initial.notes),
           "Anything else worth keeping with the run.", false);

  browse_ = new QToolButton(setupBox);
  browse_->setObjectName("bagCaseBrowse");
  browse_->setText("…");
  browse_->setToolTip("Choose the bag's *.case.json file");
  grid->addWidget(browse_, fields_.at("bagCase").row, 3);
  connect(browse_, &QToolButton::clicked, this, [this] {
    QLineEdit* edit = fields_.at("bagCase").edit;
    const QString path = QFileDialog::getOpenFileName(
        this, "Bag model", QFileInfo(edit->text()).absolutePath(), "Case files (*.case.json)");
    if (!path.isEmpty())
      edit->setText(path);
  });

  setupError_ = new QLabel(setupBox);
  setupError_->setObjectName("setupError");
  setupError_->setWordWrap(true);
  setupError_->setStyleSheet("color: #c62828;");
  setupError_->hide();
  grid->addWidget(setupError_, grid->rowCount(), 0, 1, 4);

  auto* predictionBox = new QGroupBox("Model prediction for this setup", this);
  predictionBox->setObjectName("predictionBox");
  auto* predictionGrid = new QGridLayout(predictionBox);
  predictionGrid->setColumnStretch(1, 1);
  predictedVelocity_ = new QLabel(predictionBox);
  predictedVelocity_->setObjectName("predictedVelocity");
  predictedP2_ = new QLabel(predictionBox);
  predictedP2_->setObjectName("predictedP2");
  for (QLabel* label : {predictedVelocity_, predictedP2_}) {
    label->setWordWrap(true);
    label->setTextInteractionFlags(Qt::TextSelectableByMouse);
    QFont font = label->font();
    font.setBold(true);
    label->setFont(font);
  }
  predictionGrid->addWidget(new QLabel("Peak target velocity", predictionBox), 0, 0);
  predictionGrid->addWidget(predictedVelocity_, 0, 1);
  predictionGrid->addWidget(new QLabel("Peak bag pressure P2", predictionBox), 1, 0);
  predictionGrid->addWidget(predictedP2_, 1, 1);
  layout->addWidget(predictionBox);

  for (auto& [name, field] : fields_)
    connect(field.edit, &QLineEdit::textChanged, this, &SetupForm::validate);
  connect(&DisplayUnits::instance(), &DisplayUnits::changed, this, &SetupForm::changeUnits);
  validate();
}

void SetupForm::showUnitLabels() {
  for (const auto& [name, quantity] : dimensionalFields())
    fields_.at(name).unit->setText(unitSymbol(units_, quantity));
  const double maxPa = limits_.maxReservoirPressureGaugePa;
  // Rounded down: the limit shown is one the rig accepts.
  const QString max =
      formNumber(std::floor(fromSi(units_, Quantity::GaugePressure, maxPa) * 10) / 10);
  const QString symbol = unitSymbol(units_, Quantity::GaugePressure);
  fields_.at("pressure").unit->setText(symbol + " (≤ " + max + ")");
  fields_.at("pressure")
      .edit->setToolTip("The fill setpoint, gauge. The rig refuses more than " + max + " " +
                        symbol + ".");
}

void SetupForm::changeUnits() {
  const UnitSystem next = DisplayUnits::instance().system();
  if (next == units_)
    return;
  std::map<QString, double> si;
  for (const auto& [name, quantity] : dimensionalFields())
    si[name] = siValue(name);
  units_ = next;
  for (const auto& [name, value] : si) {
    if (!std::isnan(value))  // what cannot be read stays as typed, with its message
      showDimension(name, value);
  }
  showUnitLabels();
  validate();
}

void SetupForm::showDimension(const QString& name, double si) {
  Field& field = fields_.at(name);
  const QSignalBlocker quiet(field.edit);
  field.edit->setText(formNumber(fromSi(units_, dimensionalFields().at(name), si)));
  field.shownSi = {field.edit->text(), si};
}

double SetupForm::siValue(const QString& name) const {
  const Field& field = fields_.at(name);
  if (field.shownSi && field.shownSi->first == field.edit->text())
    return field.shownSi->second;  // as written by the form: exact, not the 6 digits shown
  return toSi(units_, dimensionalFields().at(name), number(name));
}

SetupForm::Field& SetupForm::addField(const QString& name, const QString& label,
                                      const QString& unit, const QString& text, const QString& tip,
                                      bool numeric) {
  auto* grid = static_cast<QGridLayout*>(formArea_->layout());
  const int row = grid->rowCount();
  Field field;
  field.row = row;
  auto* caption = new QLabel(label, formArea_);
  field.edit = new QLineEdit(text, formArea_);
  field.edit->setObjectName(name);
  field.edit->setToolTip(tip);
  caption->setBuddy(field.edit);
  caption->setToolTip(tip);
  grid->addWidget(caption, row, 0);
  if (numeric) {
    // A number: its lab unit, then its SI value, which follows the typing.
    field.edit->setMinimumWidth(60);
    grid->addWidget(field.edit, row, 1);
    field.unit = new QLabel(unit, formArea_);
    grid->addWidget(field.unit, row, 2);
    field.si = new QLabel(formArea_);
    field.si->setObjectName(name + "Si");
    field.si->setStyleSheet("color: #555;");
    field.si->setToolTip("The value in the other system of units");
    grid->addWidget(field.si, row, 3);
  } else {
    grid->addWidget(field.edit, row, 1, 1, name == "bagCase" ? 2 : 3);
  }
  field.error = new QLabel(formArea_);
  field.error->setObjectName(name + "Error");
  field.error->setWordWrap(true);
  field.error->setStyleSheet("color: #c62828;");
  field.error->hide();
  grid->addWidget(field.error, row + 1, 1, 1, 3);
  return fields_[name] = field;
}

double SetupForm::number(const QString& name) const {
  bool ok = false;
  const double value = QLocale::c().toDouble(fields_.at(name).edit->text().trimmed(), &ok);
  return ok && std::isfinite(value) ? value : std::numeric_limits<double>::quiet_NaN();
}

QString SetupForm::operatorName() const {
  return fields_.at("operator").edit->text().trimmed();
}

rig::ShotSetup SetupForm::setup() const {
  rig::ShotSetup s = initial_;
  const auto text = [this](const char* name) {
    return fields_.at(name).edit->text().trimmed().toStdString();
  };
  s.operatorName = text("operator");
  s.bagId = text("bagId");
  s.bagCasePath = text("bagCase");
  if (!s.bagCasePath.empty() && std::filesystem::path(s.bagCasePath).is_relative() &&
      !initial_.baseDirectory.empty())
    s.bagCasePath = (std::filesystem::path(initial_.baseDirectory) / s.bagCasePath).string();
  s.targetName = text("targetName");
  s.targetMassKg = number("targetMass");
  s.standoffM = siValue("standoff");
  s.reservoirPressureGaugePa = siValue("pressure");
  s.orificeDiameterM = siValue("orifice");
  s.diaphragm = text("diaphragm");
  s.vents = text("vents");
  s.notes = fields_.at("notes").edit->text().toStdString();
  return s;
}

void SetupForm::setEditable(bool editable) {
  for (auto& [name, field] : fields_)
    field.edit->setReadOnly(!editable);
  browse_->setEnabled(editable);
}

void SetupForm::updateSiLabels() {
  const auto show = [this](const QString& name, double value, const QString& text) {
    fields_.at(name).si->setText(std::isnan(value) ? QString("= —") : text);
  };
  const double mass = number("targetMass");
  show("targetMass", mass, QString("= %1 kg").arg(formNumber(mass)));
  for (const auto& [name, quantity] : dimensionalFields()) {
    const double si = siValue(name);
    show(name, si, "= " + otherSystemText(units_, quantity, si));
  }
}

void SetupForm::validate() {
  updateSiLabels();
  const rig::ShotSetup s = setup();
  problems_ = rig::validateSetup(s, limits_);
  std::map<QString, QStringList> messages;
  QStringList unplaced;
  for (const rig::FieldProblem& p : problems_) {
    const QString field = formFieldOf(p.field);
    const QString message = QString::fromStdString(p.message);
    if (fields_.count(field))
      messages[field] << message;
    else
      unplaced << QString::fromStdString(p.field) + ": " + message;
  }
  for (auto& [name, field] : fields_) {
    const QString text = messages.count(name) ? messages[name].join("\n") : QString();
    field.error->setText(text);
    field.error->setVisible(!text.isEmpty());
    field.edit->setStyleSheet(text.isEmpty() ? QString() : "border: 2px solid #c62828;");
  }
  setupError_->setText(unplaced.join("\n"));
  setupError_->setVisible(!unplaced.isEmpty());
  predict(s);
  emit changed();
}

/// The model run takes about a millisecond, so it runs here on every change of what it uses.
void SetupForm::predict(const rig::ShotSetup& s) {
  if (!problems_.empty()) {
    predictedFor_.reset();
    predictedVelocity_->setText("— (correct the setup first)");
    predictedP2_->setText("—");
    return;
  }
  nlohmann::json inputs = {s.bagCasePath, s.targetMassKg, s.standoffM, s.reservoirPressureGaugePa,
                           s.orificeDiameterM};
  if (s.leakAreaM2)
    inputs.push_back(*s.leakAreaM2);
  const std::string key = inputs.dump();
  if (predictedFor_ == key)
    return;
  predictedFor_ = key;
  try {
    const model::Summary summary = model::simulateSummary(rig::caseForSetup(s));
    predictedVelocity_->setText(velocityText(summary.peakTargetVelocityMS) + " at " +
                                millisecondsText(summary.timeOfPeakTargetVelocityS));
    predictedP2_->setText(
        DisplayUnits::instance().text(Quantity::GaugePressure, summary.peakBagPressureGaugePa, 2) +
        " at " + millisecondsText(summary.timeOfPeakBagPressureS));
  } catch (const std::exception& e) {
    predictedVelocity_->setText(QString("the model cannot run this setup: ") + e.what());
    predictedP2_->setText("—");
  }
}

}  // namespace ats::gui
