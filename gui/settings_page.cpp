#include "gui/settings_page.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <regex>

#include <QComboBox>
#include <QDate>
#include <QFile>
#include <QFileDialog>
#include <QFileInfo>
#include <QGridLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QLineEdit>
#include <QLocale>
#include <QPlainTextEdit>
#include <QPushButton>
#include <QSaveFile>
#include <QScrollArea>
#include <QSignalBlocker>
#include <QTabBar>
#include <QTabWidget>
#include <QTableWidget>
#include <QVBoxLayout>

#include "daq/rig_file.h"
#include "db/database.h"
#include "gui/display_units.h"
#include "model/error.h"

namespace ats::gui {
namespace {

using Json = nlohmann::ordered_json;
namespace fs = std::filesystem;

const char* kErrorStyle = "color: #c62828;";

/// A red message line, hidden until there is something to say.
QLabel* errorLabel(const QString& name, QWidget* parent) {
  auto* error = new QLabel(parent);
  error->setObjectName(name);
  error->setWordWrap(true);
  error->setStyleSheet(kErrorStyle);
  error->hide();
  return error;
}

/// The table of one rig-file list (channels, sensors), one row per entry; each heading's tooltip
/// says what the column holds and its key.
QTableWidget* listTable(const QString& name, const QStringList& headings, const QStringList& tips,
                        QWidget* parent) {
  auto* table = new QTableWidget(0, headings.size(), parent);
  table->setObjectName(name);
  table->setHorizontalHeaderLabels(headings);
  for (int c = 0; c < tips.size() && c < headings.size(); ++c)
    table->horizontalHeaderItem(c)->setToolTip(tips[c]);
  table->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  table->horizontalHeader()->setStretchLastSection(true);
  table->setSelectionBehavior(QAbstractItemView::SelectRows);
  return table;
}
const QColor kErrorBackground("#ffcdd2");
const QColor kPastDue("#c62828");
const QColor kDueSoon("#b26a00");

// The values the parser accepts (config/README.md; the combos are tested against the parser).
const QStringList kRoles = {"reservoir_pressure", "bag_pressure", "target_acceleration",
                            "fire_loopback", "spare"};
const QStringList kArefs = {"ground", "common", "diff", "other"};
const QStringList kQuantities = {"pressure", "acceleration", "voltage"};
const QStringList kSensitivityUnits = {"mV/psi", "V/psi",     "mV/kPa", "V/Pa",
                                       "mV/g",   "V/(m/s^2)", "V/V"};

/// The `limits` keys the parser knows, with the unit of the file, the parser's default (none:
/// required) and what the number measures when the display units can show it.
struct LimitKey {
  const char* key;
  const char* label;
  const char* unit;
  std::optional<double> defaultValue;
  std::optional<Quantity> quantity;
};

const std::vector<LimitKey>& limitKeys() {
  static const daq::RigLimits d;
  static const std::vector<LimitKey> keys = {
      {"max_reservoir_pressure_gauge_Pa", "Max. reservoir pressure (gauge)", "Pa", std::nullopt,
       Quantity::GaugePressure},
      {"arm_timeout_s", "Arm timeout", "s", d.armTimeoutS, std::nullopt},
      {"misfire_window_s", "Misfire window", "s", d.misfireWindowS, std::nullopt},
      {"baseline_s", "Checklist baseline", "s", d.baselineS, std::nullopt},
      {"reservoir_pressure_tolerance", "Reservoir pressure tolerance", "fraction",
       d.reservoirPressureTolerance, std::nullopt},
      {"zero_offset_max_pressure_Pa", "Max. zero offset, pressure", "Pa", d.zeroOffsetMaxPressurePa,
       Quantity::Pressure},
      {"zero_offset_max_acceleration_m_s2", "Max. zero offset, acceleration", "m/s²",
       d.zeroOffsetMaxAccelerationMS2, Quantity::Acceleration},
      {"noise_max_pressure_Pa", "Max. RMS noise, pressure", "Pa", d.noiseMaxPressurePa,
       Quantity::Pressure},
      {"noise_max_acceleration_m_s2", "Max. RMS noise, acceleration", "m/s²",
       d.noiseMaxAccelerationMS2, Quantity::Acceleration},
      {"min_free_disk_bytes", "Min. free disk space", "bytes", d.minFreeDiskBytes, std::nullopt},
      {"calibration_warning_days", "Calibration warning", "days", d.calibrationWarningDays,
       std::nullopt},
  };
  return keys;
}

const std::vector<std::string> kChannelKeys = {"name", "role",   "channel",    "range",
                                               "aref", "sensor", "threshold_V"};
const std::vector<std::string> kSensorKeys = {
    "serial",   "model",  "quantity",   "sensitivity",    "sensitivity_unit",
    "offset_V", "invert", "calibrated", "calibration_due"};

/// The field (object name) that shows a problem of a key outside the tables.
const std::map<std::string, QString>& fieldOfKey() {
  static const std::map<std::string, QString> fields = {
      {"name", "rigName"},
      {"backend", "backend"},
      {"ai", "aiDevice"},
      {"ai.device", "aiDevice"},
      {"ai.subdevice", "aiSubdevice"},
      {"ai.scan_rate_Hz", "scanRate"},
      {"ai.buffer_bytes", "bufferBytes"},
      {"ai.pretrigger_s", "pretrigger"},
      {"ai.posttrigger_s", "posttrigger"},
      {"fire_line", "fireDevice"},
      {"fire_line.device", "fireDevice"},
      {"fire_line.subdevice", "fireSubdevice"},
      {"fire_line.channel", "fireChannel"},
      {"fire_line.type", "fireType"},
      {"fire_line.active", "fireActive"},
      {"fire_line.pulse_s", "firePulse"},
  };
  return fields;
}

/// The top-level keys the form models; any other (`sim`) is kept as it is.
const std::vector<std::string> kModelledSections = {"name",    "backend",   "ai",    "channels",
                                                    "sensors", "fire_line", "limits"};

const QLocale& numberLocale() {
  static const QLocale locale = [] {
    QLocale c = QLocale::c();
    c.setNumberOptions(QLocale::RejectGroupSeparator | QLocale::OmitGroupSeparator);
    return c;
  }();
  return locale;
}

/// A JSON value as the form shows it: numbers exactly as they round-trip (0.05, 689475.73).
QString shownText(const Json& value) {
  if (value.is_null())
    return {};
  if (value.is_string())
    return QString::fromStdString(value.get<std::string>());
  return QString::fromStdString(value.dump());
}

/// A number typed in the form as JSON: null (absent) when empty, a whole number when it is one,
/// else the double; nullopt when the text is not a number.
std::optional<Json> typedNumber(const QString& text) {
  const QString t = text.trimmed();
  if (t.isEmpty())
    return Json();
  bool ok = false;
  const double value = numberLocale().toDouble(t, &ok);
  if (!ok || !std::isfinite(value))
    return std::nullopt;
  if (std::floor(value) == value && std::fabs(value) < 9e15)
    return Json(static_cast<std::int64_t>(value));
  return Json(value);
}

QString notANumber(const QString& text) {
  return QString("\"%1\" is not a number: type digits, with a dot for decimals (e.g. 0.05)")
      .arg(text.trimmed());
}

const Json& member(const Json& object, const std::string& key) {
  static const Json null;
  if (!object.is_object())
    return null;
  const auto it = object.find(key);
  return it == object.end() ? null : *it;
}

/// Sets `object[key]`, or removes the key when `value` is null (an empty field is absent).
void put(Json& object, const std::string& key, const Json& value) {
  if (value.is_null())
    object.erase(key);
  else
    object[key] = value;
}

Json textValue(const QString& text) {
  const QString t = text.trimmed();
  return t.isEmpty() ? Json() : Json(t.toStdString());
}

/// A combo of `choices`, with a first "default: …" entry meaning absent when the key has a
/// default. A value the file has that is not among them is added, so it shows (and is refused by
/// the parser) instead of being replaced.
void fillChoices(QComboBox* combo, const QStringList& choices, const QString& defaultChoice) {
  if (!defaultChoice.isEmpty())
    combo->addItem("default: " + defaultChoice, QString());
  for (const QString& choice : choices)
    combo->addItem(choice, choice);
}

void selectChoice(QComboBox* combo, const Json& value) {
  const QString text = shownText(value);
  int index = combo->findData(text);
  if (index < 0) {
    combo->addItem(text.isEmpty() ? QString("(not set)") : text, text);
    index = combo->count() - 1;
  }
  combo->setCurrentIndex(index);
}

/// The value of a cell: a combo's choice (or an editable combo's text), else the item's text.
QString cellValue(const QTableWidget* table, int row, int column) {
  if (const auto* combo = qobject_cast<const QComboBox*>(table->cellWidget(row, column))) {
    return combo->isEditable() ? combo->currentText().trimmed() : combo->currentData().toString();
  }
  const QTableWidgetItem* item = table->item(row, column);
  return item != nullptr ? item->text().trimmed() : QString();
}

QTableWidgetItem* readOnlyItem(const QString& text) {
  auto* item = new QTableWidgetItem(text);
  item->setFlags(Qt::ItemIsEnabled | Qt::ItemIsSelectable);
  return item;
}

/// What opening `path` with the db layer says: whether ATS Control can keep its runs there.
struct DatabaseCheck {
  bool usable = false;
  QString message;
};

/// Whether this process may write `path`, judged with its effective ids as open() would be.
bool writable(const std::string& path) {
  return ::faccessat(AT_FDCWD, path.c_str(), W_OK, AT_EACCESS) == 0;
}

DatabaseCheck checkExistingDatabase(const std::string& path) {
  const QString name = QString::fromStdString(path);
  // The database runs in WAL mode (db/database.cpp): SQLite makes its -wal and -shm files beside
  // it, so a writable file in a folder that is not would fail at the next start.
  const std::string folder = fs::path(path).parent_path().string();
  if (!writable(folder)) {
    return {false, QString("%1 is in the folder %2, which cannot be written (SQLite keeps the "
                           "database's -wal and -shm files beside it): ask for write access to "
                           "%2, or choose another folder.")
                       .arg(name, QString::fromStdString(folder))};
  }
  try {
    db::Database database = db::Database::open(path, db::OpenMode::ReadOnly);
    const db::OpenReport& report = database.report();
    if (!report.quickCheckPassed) {
      return {false, QString("%1 failed its consistency check (%2): it is damaged. Restore a "
                             "backup, or choose another file.")
                         .arg(name, QString::fromStdString(report.quickCheckMessage))};
    }
    if (report.schemaVersion > db::Database::kSchemaVersion) {
      return {false, QString("%1 was written by a newer ATS Control (schema %2; this one knows "
                             "%3): update ATS Control, or choose another file.")
                         .arg(name)
                         .arg(report.schemaVersion)
                         .arg(db::Database::kSchemaVersion)};
    }
    const auto runs = database.connection().scalarInteger("SELECT count(*) FROM runs");
    if (!writable(path)) {
      return {false, QString("%1 is an ATS Control database, but it cannot be written: ask for "
                             "write access, or choose another file.")
                         .arg(name)};
    }
    return {true, QString("%1: an ATS Control database with %2 run(s).").arg(name).arg(runs)};
  } catch (const ats::Error& e) {
    return {false, QString("%1 is not an ATS Control database (%2): choose one, or a new file "
                           "name to start a new database.")
                       .arg(name, QString::fromUtf8(e.what()))};
  }
}

DatabaseCheck checkDatabase(const std::string& path) {
  const QString name = QString::fromStdString(path);
  std::error_code ec;
  if (fs::is_directory(path, ec))
    return {false, name + " is a folder: choose a file name, e.g. runs.sqlite."};
  if (fs::exists(path, ec))
    return checkExistingDatabase(path);
  const fs::path folder = fs::path(path).parent_path();
  if (!fs::is_directory(folder, ec)) {
    return {false, QString("The folder %1 does not exist: create it first, or choose a file in "
                           "an existing folder.")
                       .arg(QString::fromStdString(folder.string()))};
  }
  try {
    db::Database::open(path, db::OpenMode::ReadWrite);
  } catch (const ats::Error& e) {
    return {false, QString("Cannot make a database at %1 (%2): choose a folder you can write.")
                       .arg(name, QString::fromUtf8(e.what()))};
  }
  return {true, name + ": a new, empty ATS Control database."};
}

}  // namespace

SettingsPage::SettingsPage(const QString& rigPath, const QString& databasePath, QWidget* parent)
    : QWidget(parent), rigPath_(rigPath) {
  askDatabasePath = [this] {
    return QFileDialog::getSaveFileName(this, "Database of the runs", databasePath_->text(),
                                        "ATS Control databases (*.sqlite);;All files (*)", nullptr,
                                        QFileDialog::DontConfirmOverwrite);
  };

  // The whole page scrolls when the screen is too small for it (1366×768 with the main window's
  // tabs and log dock); the tables scroll on their own.
  auto* outer = new QVBoxLayout(this);
  outer->setContentsMargins(0, 0, 0, 0);
  auto* scroll = new QScrollArea(this);
  scroll->setWidgetResizable(true);
  scroll->setFrameShape(QFrame::NoFrame);
  outer->addWidget(scroll);
  auto* content = new QWidget(scroll);
  auto* layout = new QVBoxLayout(content);
  layout->addWidget(buildRigEditor(), 1);
  layout->addWidget(buildDisplayAndDatabase());
  scroll->setWidget(content);

  setDatabasePath(databasePath);
  loadRig();
}

// --- building the form -------------------------------------------------------------------------

QWidget* SettingsPage::buildRigEditor() {
  auto* box = new QGroupBox("Rig file", this);
  auto* layout = new QVBoxLayout(box);

  auto* pathRow = new QHBoxLayout;
  pathRow->addWidget(new QLabel("File", box));
  rigPathEdit_ = new QLineEdit(rigPath_, box);
  rigPathEdit_->setObjectName("rigPath");
  rigPathEdit_->setReadOnly(true);
  rigPathEdit_->setToolTip("The rig file ATS Control was started with (--rig)");
  pathRow->addWidget(rigPathEdit_, 1);
  layout->addLayout(pathRow);

  tabs_ = new QTabWidget(box);
  tabs_->setObjectName("rigTabs");
  tabs_->setMinimumHeight(260);
  const auto scrolled = [this](QWidget* page) {
    auto* area = new QScrollArea(tabs_);
    area->setWidgetResizable(true);
    area->setFrameShape(QFrame::NoFrame);
    area->setWidget(page);
    return area;
  };
  tabs_->addTab(scrolled(buildGeneralTab()), "General");
  tabs_->addTab(buildChannelsTab(), "Channels");
  tabs_->addTab(buildSensorsTab(), "Sensors");
  tabs_->addTab(scrolled(buildFireTab()), "Fire line");
  tabs_->addTab(buildLimitsTab(), "Limits");
  tabs_->addTab(buildOtherTab(), "Simulator (kept as is)");
  layout->addWidget(tabs_, 1);

  rigError_ = new QLabel(box);
  rigError_->setObjectName("rigError");
  rigError_->setWordWrap(true);
  rigError_->setStyleSheet(kErrorStyle);
  rigError_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  rigError_->hide();
  layout->addWidget(rigError_);

  auto* buttons = new QHBoxLayout;
  save_ = new QPushButton("Save", box);
  save_->setObjectName("saveRig");
  save_->setToolTip("Write the rig file (the previous version is kept as .bak)");
  revert_ = new QPushButton("Revert", box);
  revert_->setObjectName("revertRig");
  revert_->setToolTip("Reload the rig file from disk, discarding the edits");
  rigMessage_ = new QLabel(box);
  rigMessage_->setObjectName("rigMessage");
  rigMessage_->setWordWrap(true);
  rigMessage_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  buttons->addWidget(save_);
  buttons->addWidget(revert_);
  buttons->addWidget(rigMessage_, 1);
  layout->addLayout(buttons);
  connect(save_, &QPushButton::clicked, this, [this] { saveRig(); });
  connect(revert_, &QPushButton::clicked, this, [this] {
    revertRig();
    showRigMessage("Reloaded " + rigPath_ + " from disk.", false);
  });
  return box;
}

QLineEdit* SettingsPage::addLineField(QWidget* parent, const QString& name, const QString& label,
                                      const QString& unit, const QString& tip, int tab) {
  auto* grid = static_cast<QGridLayout*>(parent->layout());
  const int row = grid->rowCount();
  auto* caption = new QLabel(label, parent);
  auto* edit = new QLineEdit(parent);
  edit->setObjectName(name);
  edit->setToolTip(tip);
  caption->setBuddy(edit);
  caption->setToolTip(tip);
  grid->addWidget(caption, row, 0);
  grid->addWidget(edit, row, 1);
  grid->addWidget(new QLabel(unit, parent), row, 2);
  QLabel* error = errorLabel(name + "Error", parent);
  grid->addWidget(error, row + 1, 1, 1, 2);
  fields_[name] = {edit, error, tab};
  connect(edit, &QLineEdit::textChanged, this, &SettingsPage::validate);
  return edit;
}

QComboBox* SettingsPage::addChoiceField(QWidget* parent, const QString& name, const QString& label,
                                        const QStringList& choices, const QString& defaultChoice,
                                        const QString& tip, int tab) {
  auto* grid = static_cast<QGridLayout*>(parent->layout());
  const int row = grid->rowCount();
  auto* caption = new QLabel(label, parent);
  auto* combo = new QComboBox(parent);
  combo->setObjectName(name);
  combo->setToolTip(tip);
  fillChoices(combo, choices, defaultChoice);
  caption->setBuddy(combo);
  caption->setToolTip(tip);
  grid->addWidget(caption, row, 0);
  grid->addWidget(combo, row, 1);
  QLabel* error = errorLabel(name + "Error", parent);
  grid->addWidget(error, row + 1, 1, 1, 2);
  fields_[name] = {combo, error, tab};
  connect(combo, qOverload<int>(&QComboBox::currentIndexChanged), this, &SettingsPage::validate);
  return combo;
}

namespace {
QWidget* gridPage(QWidget* parent) {
  auto* page = new QWidget(parent);
  auto* grid = new QGridLayout(page);
  grid->setColumnStretch(1, 1);
  grid->setVerticalSpacing(2);
  return page;
}

/// The space below a grid page's last field, so the fields sit at the top.
void endGrid(QWidget* page) {
  auto* grid = static_cast<QGridLayout*>(page->layout());
  grid->setRowStretch(grid->rowCount(), 1);
}
}  // namespace

QWidget* SettingsPage::buildGeneralTab() {
  QWidget* page = gridPage(this);
  addLineField(page, "rigName", "Name", "", "What the rig is called in runs and reports (name)", 0);
  addChoiceField(page, "backend", "Backend", {"sim", "comedi"}, "",
                 "sim: the simulated rig; comedi: a data-acquisition card (backend)", 0);
  addLineField(page, "aiDevice", "Analog input device", "",
               "/dev/comediN, or \"sim\" for the simulated rig (ai.device)", 0);
  addLineField(page, "aiSubdevice", "Analog input subdevice", "",
               "Empty: the first subdevice that can stream (ai.subdevice)", 0)
      ->setPlaceholderText("the first that can stream");
  addLineField(page, "scanRate", "Scan rate", "Hz",
               "Requested scans per second, 100 to 1e6; the card may grant another rate, which "
               "is used and reported (ai.scan_rate_Hz)",
               0)
      ->setPlaceholderText("5000 (default)");
  addLineField(page, "bufferBytes", "Kernel buffer", "bytes",
               "Kernel buffer to ask for; empty or 0: the driver's (ai.buffer_bytes)", 0)
      ->setPlaceholderText("the driver's");
  addLineField(page, "pretrigger", "Pre-trigger", "s",
               "Acquired before the fire line goes active, 0.01 to 10 s (ai.pretrigger_s)", 0)
      ->setPlaceholderText("0.1 (default)");
  addLineField(page, "posttrigger", "Post-trigger", "s",
               "Acquired after the fire, 0.05 to 60 s; must outlast the fire pulse plus the "
               "misfire window (ai.posttrigger_s)",
               0)
      ->setPlaceholderText("0.5 (default)");
  endGrid(page);
  return page;
}

QWidget* SettingsPage::buildFireTab() {
  QWidget* page = gridPage(this);
  addLineField(page, "fireDevice", "Device", "", "/dev/comediN, or \"sim\" (fire_line.device)", 3);
  addLineField(page, "fireSubdevice", "Subdevice", "",
               "The digital subdevice of the fire line (fire_line.subdevice)", 3);
  addLineField(page, "fireChannel", "Channel", "", "The line on it (fire_line.channel)", 3);
  addChoiceField(page, "fireType", "Type", {"dio", "do"}, "",
                 "dio: configured as an output first; do: output-only (fire_line.type)", 3);
  addChoiceField(page, "fireActive", "Active level", {"high", "low"}, "high",
                 "The level that fires (fire_line.active)", 3);
  addLineField(page, "firePulse", "Pulse", "s",
               "How long the line is held active, 0.001 to 2 s (fire_line.pulse_s)", 3)
      ->setPlaceholderText("0.05 (default)");
  endGrid(page);
  return page;
}

QWidget* SettingsPage::buildChannelsTab() {
  auto* page = new QWidget(this);
  auto* layout = new QVBoxLayout(page);
  const QStringList tips = {
      "The channel's name, e.g. P1 (name)",
      "What the input is wired to (role)",
      "The input number on the card, 0 to 255; each once (channel)",
      "Index into the card's input ranges; empty: 0 (range)",
      "Analog reference: ground, common, diff or other; default ground (aref)",
      "Serial of the channel's sensor in the Sensors tab; empty for the fire loop-back and "
      "spares (sensor)",
      "Fire loop-back only: above this voltage the line is seen active; empty: 1 V "
      "(threshold_V)"};
  channels_ =
      listTable("channels", {"Name", "Role", "Channel", "Range", "Aref", "Sensor", "Threshold (V)"},
                tips, page);
  connect(channels_, &QTableWidget::itemChanged, this, &SettingsPage::validate);
  layout->addWidget(channels_, 1);

  channelsError_ = errorLabel("channelsError", page);
  layout->addWidget(channelsError_);

  layout->addLayout(listButtons(page, "Channel", channels_, &channelRows_, [this] {
    filling_ = true;
    addChannelRow(Json{{"role", "spare"}});
    refreshSensorChoices();
    filling_ = false;
    channels_->setCurrentCell(channels_->rowCount() - 1, kChName);
  }));
  return page;
}

QHBoxLayout* SettingsPage::listButtons(QWidget* page, const QString& noun, QTableWidget* table,
                                       std::vector<Json>* keptRows,
                                       const std::function<void()>& addRow) {
  auto* buttons = new QHBoxLayout;
  auto* add = new QPushButton("Add " + noun.toLower(), page);
  add->setObjectName("add" + noun);
  auto* remove = new QPushButton("Remove " + noun.toLower(), page);
  remove->setObjectName("remove" + noun);
  remove->setToolTip("Remove the selected " + noun.toLower());
  buttons->addWidget(add);
  buttons->addWidget(remove);
  buttons->addStretch(1);
  connect(add, &QPushButton::clicked, this, [this, keptRows, addRow] {
    keptRows->push_back(Json::object());
    addRow();
    validate();
  });
  connect(remove, &QPushButton::clicked, this, [this, table, keptRows] {
    const int row = table->currentRow();
    if (row < 0)
      return;
    table->removeRow(row);
    keptRows->erase(keptRows->begin() + row);
    validate();
  });
  return buttons;
}

QWidget* SettingsPage::buildSensorsTab() {
  auto* page = new QWidget(this);
  auto* layout = new QVBoxLayout(page);
  const QStringList tips = {
      "The serial number on the sensor and its calibration sheet (serial)",
      "Make and model, in words (model)",
      "What it measures (quantity)",
      "Output per unit of the quantity, from the calibration sheet (sensitivity)",
      "The sensitivity's unit: one for the sensor's quantity (sensitivity_unit)",
      "Output at zero pressure or acceleration; empty: 0 V (offset_V)",
      "The sensor's positive direction is opposite to the rig's (invert)",
      "Date of the last calibration, YYYY-MM-DD (calibrated)",
      "Date the next calibration is due, YYYY-MM-DD; past it the checklist fails "
      "(calibration_due)",
      "Past due (red) or due within limits.calibration_warning_days (amber)"};
  sensors_ = listTable("sensors",
                       {"Serial", "Model", "Quantity", "Sensitivity", "Unit", "Offset (V)",
                        "Invert", "Calibrated", "Calibration due", "Calibration status"},
                       tips, page);
  // The model is free text: a fixed width leaves room for the calibration status at 1366 px.
  sensors_->horizontalHeader()->setSectionResizeMode(kSeModel, QHeaderView::Interactive);
  sensors_->setColumnWidth(kSeModel, 160);
  connect(sensors_, &QTableWidget::itemChanged, this, &SettingsPage::validate);
  layout->addWidget(sensors_, 1);

  sensorsError_ = errorLabel("sensorsError", page);
  layout->addWidget(sensorsError_);

  layout->addLayout(listButtons(page, "Sensor", sensors_, &sensorRows_, [this] {
    const QDate today = QDate::currentDate();
    filling_ = true;
    addSensorRow(Json{{"quantity", "pressure"},
                      {"sensitivity_unit", "mV/psi"},
                      {"calibrated", today.toString(Qt::ISODate).toStdString()},
                      {"calibration_due", today.addYears(1).toString(Qt::ISODate).toStdString()}});
    filling_ = false;
    sensors_->setCurrentCell(sensors_->rowCount() - 1, kSeSerial);
  }));
  return page;
}

QWidget* SettingsPage::buildLimitsTab() {
  auto* page = new QWidget(this);
  auto* layout = new QVBoxLayout(page);
  const auto& keys = limitKeys();
  limits_ = new QTableWidget(static_cast<int>(keys.size()), 5, page);
  limits_->setObjectName("limits");
  limits_->setHorizontalHeaderLabels({"Limit", "Value", "Unit", "Default", "In display units"});
  limits_->horizontalHeaderItem(kLiValue)->setToolTip(
      "Empty: the parser's default applies and the key is left out of the file");
  QStringList keyNames;
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const int row = static_cast<int>(i);
    const LimitKey& k = keys[i];
    keyNames << k.key;
    auto* name = readOnlyItem(k.label);
    name->setToolTip(QString("limits.%1").arg(k.key));
    limits_->setItem(row, kLiName, name);
    limits_->setItem(row, kLiValue, new QTableWidgetItem);
    limits_->setItem(row, kLiUnit, readOnlyItem(k.unit));
    limits_->setItem(
        row, kLiDefault,
        readOnlyItem(k.defaultValue
                         ? shownText(*typedNumber(QString::number(*k.defaultValue, 'g', 17)))
                         : QString("required")));
    limits_->setItem(row, kLiShown, readOnlyItem({}));
  }
  limits_->setVerticalHeaderLabels(keyNames);
  limits_->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  limits_->horizontalHeader()->setStretchLastSection(true);
  connect(limits_, &QTableWidget::itemChanged, this, &SettingsPage::validate);
  layout->addWidget(limits_, 1);

  limitsError_ = errorLabel("limitsError", page);
  layout->addWidget(limitsError_);
  connect(&DisplayUnits::instance(), &DisplayUnits::changed, this,
          &SettingsPage::updateLimitsShown);
  return page;
}

QWidget* SettingsPage::buildOtherTab() {
  auto* page = new QWidget(this);
  auto* layout = new QVBoxLayout(page);
  auto* note = new QLabel(
      "How the simulated rig behaves (hw_sim/sim_settings.h), and any other section this form "
      "does not edit: saved exactly as read. Edit them in the file with a text editor.",
      page);
  note->setWordWrap(true);
  layout->addWidget(note);
  simSection_ = new QPlainTextEdit(page);
  simSection_->setObjectName("simSection");
  simSection_->setReadOnly(true);
  layout->addWidget(simSection_, 1);
  return page;
}

QWidget* SettingsPage::buildDisplayAndDatabase() {
  auto* box = new QGroupBox("Display and database", this);
  auto* grid = new QGridLayout(box);
  grid->setColumnStretch(1, 1);

  grid->addWidget(new QLabel("Display units", box), 0, 0);
  displayUnits_ = new QComboBox(box);
  displayUnits_->setObjectName("displayUnits");
  displayUnits_->addItem("Lab: psi, in, ft/s, g", systemKey(UnitSystem::Lab));
  displayUnits_->addItem("SI: kPa, mm, m/s, m/s²", systemKey(UnitSystem::SI));
  displayUnits_->setToolTip("The units every screen shows numbers in (files stay SI)");
  grid->addWidget(displayUnits_, 0, 1, 1, 2);
  const auto follow = [this] {
    const QSignalBlocker blocker(displayUnits_);
    displayUnits_->setCurrentIndex(
        displayUnits_->findData(systemKey(DisplayUnits::instance().system())));
  };
  follow();
  connect(&DisplayUnits::instance(), &DisplayUnits::changed, this, follow);
  connect(displayUnits_, qOverload<int>(&QComboBox::currentIndexChanged), this, [this] {
    DisplayUnits::instance().setSystem(systemFromKey(displayUnits_->currentData().toString()));
  });

  grid->addWidget(new QLabel("Database", box), 1, 0);
  databasePath_ = new QLineEdit(box);
  databasePath_->setObjectName("databasePath");
  databasePath_->setReadOnly(true);
  databasePath_->setToolTip("The SQLite file that holds every run");
  grid->addWidget(databasePath_, 1, 1);
  chooseDatabase_ = new QPushButton("Choose…", box);
  chooseDatabase_->setObjectName("chooseDatabase");
  chooseDatabase_->setToolTip(
      "Choose another database: an existing ATS Control database, or a new file");
  grid->addWidget(chooseDatabase_, 1, 2);
  databaseMessage_ = new QLabel(box);
  databaseMessage_->setObjectName("databaseMessage");
  databaseMessage_->setWordWrap(true);
  databaseMessage_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  grid->addWidget(databaseMessage_, 2, 1, 1, 2);
  connect(chooseDatabase_, &QPushButton::clicked, this, [this] {
    if (askDatabasePath)
      chooseDatabasePath(askDatabasePath());
  });
  return box;
}

// --- loading and filling -----------------------------------------------------------------------

void SettingsPage::loadRig() {
  loaded_ = Json::object();
  loadedOk_ = false;
  loadError_.clear();
  QFile file(rigPath_);
  if (!file.open(QIODevice::ReadOnly)) {
    loadError_ = QString(
                     "Cannot read %1 (%2): check the path given with --rig and its "
                     "permissions.")
                     .arg(rigPath_, file.errorString());
  } else {
    try {
      loaded_ = Json::parse(file.readAll().toStdString());
      loadedOk_ = loaded_.is_object();
      if (!loadedOk_)
        loadError_ = rigPath_ + " is not a rig file: it holds no JSON object.";
    } catch (const nlohmann::json::parse_error& e) {
      loadError_ = QString(
                       "%1 is not valid JSON (%2): correct it with a text editor, then press "
                       "Revert.")
                       .arg(rigPath_, QString::fromUtf8(e.what()));
      loaded_ = Json::object();
    }
  }
  fillForm();
  validate();
}

void SettingsPage::fillForm() {
  filling_ = true;  // (also from construction until here: the fields are still being made)
  const auto setText = [this](const char* field, const Json& value) {
    static_cast<QLineEdit*>(fields_.at(field).widget)->setText(shownText(value));
  };
  const auto setChoice = [this](const char* field, const Json& value) {
    selectChoice(static_cast<QComboBox*>(fields_.at(field).widget), value);
  };
  setText("rigName", member(loaded_, "name"));
  setChoice("backend", member(loaded_, "backend"));
  const Json& ai = member(loaded_, "ai");
  setText("aiDevice", member(ai, "device"));
  setText("aiSubdevice", member(ai, "subdevice"));
  setText("scanRate", member(ai, "scan_rate_Hz"));
  setText("bufferBytes", member(ai, "buffer_bytes"));
  setText("pretrigger", member(ai, "pretrigger_s"));
  setText("posttrigger", member(ai, "posttrigger_s"));
  const Json& fire = member(loaded_, "fire_line");
  setText("fireDevice", member(fire, "device"));
  setText("fireSubdevice", member(fire, "subdevice"));
  setText("fireChannel", member(fire, "channel"));
  setChoice("fireType", member(fire, "type"));
  setChoice("fireActive", member(fire, "active"));
  setText("firePulse", member(fire, "pulse_s"));

  const auto elements = [](const Json& array) {
    std::vector<Json> items;
    if (array.is_array()) {
      for (const Json& item : array)
        items.push_back(item);
    }
    return items;
  };
  channels_->setRowCount(0);
  sensors_->setRowCount(0);
  channelRows_ = elements(member(loaded_, "channels"));
  sensorRows_ = elements(member(loaded_, "sensors"));
  for (const Json& sensor : sensorRows_)
    addSensorRow(sensor);
  for (const Json& channel : channelRows_)
    addChannelRow(channel);
  refreshSensorChoices();

  const Json& limits = member(loaded_, "limits");
  const auto& keys = limitKeys();
  for (std::size_t i = 0; i < keys.size(); ++i)
    limits_->item(static_cast<int>(i), kLiValue)->setText(shownText(member(limits, keys[i].key)));

  Json other = Json::object();
  for (const auto& [key, value] : loaded_.items()) {
    if (std::find(kModelledSections.begin(), kModelledSections.end(), key) ==
        kModelledSections.end())
      other[key] = value;
  }
  simSection_->setPlainText(other.empty() ? QString("(none)")
                                          : QString::fromStdString(other.dump(2)));
  filling_ = false;
}

QComboBox* SettingsPage::cellCombo(QTableWidget* table, int row, int column,
                                   const QStringList& choices, const QString& defaultChoice,
                                   const Json& value) {
  table->setItem(row, column, new QTableWidgetItem);  // carries the error mark and tooltip
  auto* combo = new QComboBox(table);
  fillChoices(combo, choices, defaultChoice);
  selectChoice(combo, value);
  connect(combo, qOverload<int>(&QComboBox::currentIndexChanged), this, &SettingsPage::validate);
  table->setCellWidget(row, column, combo);
  return combo;
}

void SettingsPage::addChannelRow(const Json& channel) {
  const int row = channels_->rowCount();
  channels_->insertRow(row);
  channels_->setItem(row, kChName, new QTableWidgetItem(shownText(member(channel, "name"))));
  cellCombo(channels_, row, kChRole, kRoles, "", member(channel, "role"));
  channels_->setItem(row, kChChannel, new QTableWidgetItem(shownText(member(channel, "channel"))));
  channels_->setItem(row, kChRange, new QTableWidgetItem(shownText(member(channel, "range"))));
  cellCombo(channels_, row, kChAref, kArefs, "ground", member(channel, "aref"));
  channels_->setItem(row, kChSensor, new QTableWidgetItem);
  auto* sensor = new QComboBox(channels_);
  sensor->setEditable(true);
  sensor->setInsertPolicy(QComboBox::NoInsert);
  sensor->setEditText(shownText(member(channel, "sensor")));
  connect(sensor, &QComboBox::currentTextChanged, this, &SettingsPage::validate);
  channels_->setCellWidget(row, kChSensor, sensor);
  channels_->setItem(row, kChThreshold,
                     new QTableWidgetItem(shownText(member(channel, "threshold_V"))));
}

void SettingsPage::addSensorRow(const Json& sensor) {
  const int row = sensors_->rowCount();
  sensors_->insertRow(row);
  const auto text = [&](int column, const char* key) {
    sensors_->setItem(row, column, new QTableWidgetItem(shownText(member(sensor, key))));
  };
  text(kSeSerial, "serial");
  text(kSeModel, "model");
  cellCombo(sensors_, row, kSeQuantity, kQuantities, "", member(sensor, "quantity"));
  text(kSeSensitivity, "sensitivity");
  cellCombo(sensors_, row, kSeUnit, kSensitivityUnits, "", member(sensor, "sensitivity_unit"));
  text(kSeOffset, "offset_V");
  auto* invert = new QTableWidgetItem;
  invert->setFlags(Qt::ItemIsEnabled | Qt::ItemIsSelectable | Qt::ItemIsUserCheckable);
  invert->setCheckState(member(sensor, "invert") == Json(true) ? Qt::Checked : Qt::Unchecked);
  sensors_->setItem(row, kSeInvert, invert);
  text(kSeCalibrated, "calibrated");
  text(kSeDue, "calibration_due");
  sensors_->setItem(row, kSeStatus, readOnlyItem({}));
}

void SettingsPage::refreshSensorChoices() {
  QStringList serials;
  for (int r = 0; r < sensors_->rowCount(); ++r) {
    const QString serial = cellValue(sensors_, r, kSeSerial);
    if (!serial.isEmpty())
      serials << serial;
  }
  for (int r = 0; r < channels_->rowCount(); ++r) {
    auto* combo = qobject_cast<QComboBox*>(channels_->cellWidget(r, kChSensor));
    const QString current = combo->currentText();
    QStringList items = QStringList{QString()} + serials;
    QStringList old;
    for (int i = 0; i < combo->count(); ++i)
      old << combo->itemText(i);
    if (old == items)
      continue;
    const QSignalBlocker blocker(combo);
    combo->clear();
    combo->addItems(items);
    combo->setEditText(current);
  }
}

// --- the document ------------------------------------------------------------------------------

Json SettingsPage::rigDocument() const {
  std::vector<Problem> ignored;
  return build(ignored);
}

Json SettingsPage::build(std::vector<Problem>& problems) const {
  Json doc = loaded_.is_object() ? loaded_ : Json::object();
  const auto lineText = [this](const char* field) {
    return static_cast<QLineEdit*>(fields_.at(field).widget)->text();
  };
  const auto choice = [this](const char* field) {
    return textValue(static_cast<QComboBox*>(fields_.at(field).widget)->currentData().toString());
  };
  // A number field: absent when empty; its text (refused by the parser too) when not a number.
  const auto number = [&](Json& object, const char* key, const QString& text,
                          const std::string& path) {
    const std::optional<Json> value = typedNumber(text);
    if (value) {
      put(object, key, *value);
    } else {
      object[key] = text.trimmed().toStdString();
      problems.push_back({path, notANumber(text)});
    }
  };
  const auto section = [&doc](const char* key) {
    const Json& existing = member(doc, key);
    return existing.is_object() ? existing : Json::object();
  };

  put(doc, "name", textValue(lineText("rigName")));
  put(doc, "backend", choice("backend"));

  Json ai = section("ai");
  put(ai, "device", textValue(lineText("aiDevice")));
  number(ai, "subdevice", lineText("aiSubdevice"), "ai.subdevice");
  number(ai, "scan_rate_Hz", lineText("scanRate"), "ai.scan_rate_Hz");
  number(ai, "buffer_bytes", lineText("bufferBytes"), "ai.buffer_bytes");
  number(ai, "pretrigger_s", lineText("pretrigger"), "ai.pretrigger_s");
  number(ai, "posttrigger_s", lineText("posttrigger"), "ai.posttrigger_s");
  doc["ai"] = ai;

  Json sensors = Json::array();
  for (int r = 0; r < sensors_->rowCount(); ++r) {
    Json s = sensorRows_.at(static_cast<std::size_t>(r));
    if (!s.is_object())
      s = Json::object();
    const std::string path = "sensors[" + std::to_string(r) + "].";
    const auto text = [&](const char* key, int column) {
      put(s, key, textValue(cellValue(sensors_, r, column)));
    };
    const auto num = [&](const char* key, int column) {
      number(s, key, cellValue(sensors_, r, column), path + key);
    };
    text("serial", kSeSerial);
    text("model", kSeModel);
    text("quantity", kSeQuantity);
    num("sensitivity", kSeSensitivity);
    text("sensitivity_unit", kSeUnit);
    num("offset_V", kSeOffset);
    // Written when the file had it or it is ticked: an untouched file keeps its keys.
    const bool inverted = sensors_->item(r, kSeInvert)->checkState() == Qt::Checked;
    if (inverted || s.contains("invert"))
      s["invert"] = inverted;
    text("calibrated", kSeCalibrated);
    text("calibration_due", kSeDue);
    sensors.push_back(s);
  }
  doc["sensors"] = sensors;

  Json channels = Json::array();
  for (int r = 0; r < channels_->rowCount(); ++r) {
    Json c = channelRows_.at(static_cast<std::size_t>(r));
    if (!c.is_object())
      c = Json::object();
    const std::string path = "channels[" + std::to_string(r) + "].";
    const auto text = [&](const char* key, int column) {
      put(c, key, textValue(cellValue(channels_, r, column)));
    };
    const auto num = [&](const char* key, int column) {
      number(c, key, cellValue(channels_, r, column), path + key);
    };
    text("name", kChName);
    text("role", kChRole);
    num("channel", kChChannel);
    num("range", kChRange);
    text("aref", kChAref);
    text("sensor", kChSensor);
    num("threshold_V", kChThreshold);
    channels.push_back(c);
  }
  doc["channels"] = channels;

  Json fire = section("fire_line");
  put(fire, "device", textValue(lineText("fireDevice")));
  number(fire, "subdevice", lineText("fireSubdevice"), "fire_line.subdevice");
  number(fire, "channel", lineText("fireChannel"), "fire_line.channel");
  put(fire, "type", choice("fireType"));
  put(fire, "active", choice("fireActive"));
  number(fire, "pulse_s", lineText("firePulse"), "fire_line.pulse_s");
  doc["fire_line"] = fire;

  Json limits = section("limits");
  const auto& keys = limitKeys();
  for (std::size_t i = 0; i < keys.size(); ++i) {
    number(limits, keys[i].key, limits_->item(static_cast<int>(i), kLiValue)->text(),
           std::string("limits.") + keys[i].key);
  }
  doc["limits"] = limits;
  return doc;
}

bool SettingsPage::hasUnsavedChanges() const {
  // Compared as plain JSON: key order does not matter, and 50 equals 50.0.
  return loadedOk_ &&
         nlohmann::json::parse(rigDocument().dump()) != nlohmann::json::parse(loaded_.dump());
}

// --- validation --------------------------------------------------------------------------------

std::optional<SettingsPage::Problem> SettingsPage::parserProblem(const Json& doc) const {
  try {
    const std::string base = QFileInfo(rigPath_).absolutePath().toStdString();
    daq::parseRigFile(nlohmann::json::parse(doc.dump()), rigPath_.toStdString(), base);
  } catch (const InputError& e) {
    QString message = QString::fromStdString(e.detail());
    if (!e.hint().empty())
      message += "; " + QString::fromStdString(e.hint());
    return Problem{e.field(), message};
  } catch (const std::exception& e) {
    return Problem{"", QString::fromUtf8(e.what())};
  }
  return std::nullopt;
}

void SettingsPage::validate() {
  if (filling_)
    return;
  refreshSensorChoices();
  problems_.clear();
  const Json doc = build(problems_);
  if (!loadedOk_) {
    problems_ = {{"", loadError_}};  // an empty form: the parser's complaints would be noise
  } else if (std::optional<Problem> parsed = parserProblem(doc)) {
    const bool known = std::any_of(problems_.begin(), problems_.end(),
                                   [&](const Problem& p) { return p.path == parsed->path; });
    if (!known)  // an unparsable number is already reported on its field
      problems_.push_back(*parsed);
  }
  filling_ = true;
  showProblems();
  updateCalibrationStatus();
  updateLimitsShown();
  filling_ = false;
  save_->setEnabled(loadedOk_ && rigValid() && hasUnsavedChanges());
}

void SettingsPage::markCell(QTableWidget* table, int row, int column, const QString& message) {
  if (row >= table->rowCount() || column >= table->columnCount())
    return;
  if (QTableWidgetItem* item = table->item(row, column)) {
    item->setBackground(message.isEmpty() ? QBrush() : QBrush(kErrorBackground));
    item->setToolTip(message);
  }
  if (QWidget* widget = table->cellWidget(row, column)) {
    widget->setStyleSheet(message.isEmpty() ? QString()
                                            : "background: " + kErrorBackground.name() + ";");
    widget->setToolTip(message);
  }
}

void SettingsPage::showProblems() {
  for (auto& [name, field] : fields_) {
    field.error->clear();
    field.error->hide();
  }
  for (QTableWidget* table : {channels_, sensors_, limits_}) {
    for (int r = 0; r < table->rowCount(); ++r) {
      for (int c = 0; c < table->columnCount(); ++c) {
        if (table != limits_ || c == kLiValue)
          markCell(table, r, c, {});
      }
    }
  }
  for (QLabel* label : {channelsError_, sensorsError_, limitsError_}) {
    label->clear();
    label->hide();
  }
  for (int t = 0; t < tabs_->count(); ++t)
    tabs_->tabBar()->setTabTextColor(t, QColor());

  QStringList summary;
  for (const Problem& p : problems_) {
    const QString path = QString::fromStdString(p.path);
    QString line = path.isEmpty() ? p.message : path + ": " + p.message;
    if (!p.path.empty() && !placeProblem(p)) {
      line +=
          " (the form has no field for this key: correct it in the file with a text editor, "
          "then press Revert)";
    }
    summary << line;
  }
  rigError_->setText(summary.join("\n"));
  rigError_->setVisible(!summary.isEmpty());
}

bool SettingsPage::placeProblem(const Problem& problem) {
  const auto addTo = [](QLabel* label, const QString& text) {
    label->setText(label->text().isEmpty() ? text : label->text() + "\n" + text);
    label->show();
  };
  const QColor tabColor = kPastDue;
  const auto fieldIt = fieldOfKey().find(problem.path);
  if (fieldIt != fieldOfKey().end()) {
    Field& field = fields_.at(fieldIt->second);
    addTo(field.error, problem.message);
    tabs_->tabBar()->setTabTextColor(field.tab, tabColor);
    return true;
  }
  static const std::regex element(R"((channels|sensors)(?:\[(\d+)\](?:\.(\w+))?)?)");
  static const std::regex limit(R"(limits(?:\.(\w+))?)");
  std::smatch m;
  if (std::regex_match(problem.path, m, element)) {
    const bool isChannel = m[1] == "channels";
    QTableWidget* table = isChannel ? channels_ : sensors_;
    QLabel* label = isChannel ? channelsError_ : sensorsError_;
    tabs_->tabBar()->setTabTextColor(isChannel ? 1 : 2, tabColor);
    const QString path = QString::fromStdString(problem.path);
    addTo(label, path + ": " + problem.message);
    if (!m[2].matched)
      return true;
    const int row = std::stoi(m[2].str());
    const std::vector<std::string>& keys = isChannel ? kChannelKeys : kSensorKeys;
    const auto key = std::find(keys.begin(), keys.end(), m[3].str());
    if (m[3].matched && key == keys.end())
      return false;  // a key the form has no column for
    markCell(table, row, m[3].matched ? static_cast<int>(key - keys.begin()) : 0,
             path + ": " + problem.message);
    return true;
  }
  if (std::regex_match(problem.path, m, limit)) {
    tabs_->tabBar()->setTabTextColor(4, tabColor);
    addTo(limitsError_, QString::fromStdString(problem.path) + ": " + problem.message);
    if (!m[1].matched)
      return true;
    const auto& keys = limitKeys();
    const auto key =
        std::find_if(keys.begin(), keys.end(), [&](const LimitKey& k) { return m[1] == k.key; });
    if (key == keys.end())
      return false;
    markCell(limits_, static_cast<int>(key - keys.begin()), kLiValue, problem.message);
    return true;
  }
  return false;
}

void SettingsPage::updateCalibrationStatus() {
  double warningDays = daq::RigLimits{}.calibrationWarningDays;
  const auto& keys = limitKeys();
  for (std::size_t i = 0; i < keys.size(); ++i) {
    if (std::string(keys[i].key) != "calibration_warning_days")
      continue;
    const std::optional<Json> typed =
        typedNumber(limits_->item(static_cast<int>(i), kLiValue)->text());
    if (typed && typed->is_number())
      warningDays = typed->get<double>();
  }
  const QDate today = QDate::currentDate();
  for (int r = 0; r < sensors_->rowCount(); ++r) {
    const QDate due = QDate::fromString(cellValue(sensors_, r, kSeDue), Qt::ISODate);
    QTableWidgetItem* status = sensors_->item(r, kSeStatus);
    QTableWidgetItem* dueItem = sensors_->item(r, kSeDue);
    QString text;
    QColor color;
    if (due.isValid()) {
      const qint64 days = today.daysTo(due);
      if (days < 0) {
        text = "past due: recalibrate before the next shot";
        color = kPastDue;
      } else if (days <= warningDays) {
        text = QString("due in %1 day(s): book the calibration").arg(days);
        color = kDueSoon;
      } else {
        text = QString("due in %1 days").arg(days);
      }
    }
    status->setText(text);
    status->setForeground(color.isValid() ? QBrush(color) : QBrush());
    dueItem->setForeground(color.isValid() ? QBrush(color) : QBrush());
    if (dueItem->background().style() == Qt::NoBrush)  // an error's tooltip stays
      dueItem->setToolTip(text);
  }
}

void SettingsPage::updateLimitsShown() {
  const bool wasFilling = filling_;
  filling_ = true;
  const DisplayUnits& display = DisplayUnits::instance();
  const auto& keys = limitKeys();
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const int row = static_cast<int>(i);
    QString shown;
    if (keys[i].quantity) {
      const std::optional<Json> typed = typedNumber(limits_->item(row, kLiValue)->text());
      std::optional<double> value = keys[i].defaultValue;
      if (typed && typed->is_number())
        value = typed->get<double>();
      if (value)
        shown = display.text(*keys[i].quantity, *value, 2);
    }
    limits_->item(row, kLiShown)->setText(shown);
  }
  filling_ = wasFilling;
}

// --- saving ------------------------------------------------------------------------------------

void SettingsPage::showRigMessage(const QString& text, bool error) {
  rigMessage_->setText(text);
  rigMessage_->setStyleSheet(error ? kErrorStyle : "");
}

bool SettingsPage::saveRig() {
  validate();
  if (!loadedOk_ || !rigValid()) {
    showRigMessage("Not saved: correct the problems listed above first.", true);
    return false;
  }
  const Json doc = rigDocument();
  const QString folder = QFileInfo(rigPath_).absolutePath();
  const auto fail = [&](const QString& why) {
    showRigMessage(QString("Not saved: %1. Your edits are kept here. Ask for write access to %2, "
                           "or copy the rig file to a folder you can write and start ATS "
                           "Control with --rig <copy>.")
                       .arg(why, folder),
                   true);
    return false;
  };
  QSaveFile out(rigPath_);
  if (!out.open(QIODevice::WriteOnly))
    return fail(QString("cannot write %1 (%2)").arg(rigPath_, out.errorString()));
  const QByteArray bytes = QByteArray::fromStdString(doc.dump(2) + "\n");
  if (out.write(bytes) != bytes.size())
    return fail(QString("cannot write %1 (%2)").arg(rigPath_, out.errorString()));
  const QString backup = rigPath_ + ".bak";
  const bool existed = QFile::exists(rigPath_);
  const QFile::Permissions permissions = QFile::permissions(rigPath_);
  if (existed) {
    // The old backup is replaced only by a complete copy (std::filesystem::rename replaces its
    // target atomically; QFile::rename would not overwrite it): if the copy fails, e.g. on a full
    // disk, the previous backup is still there.
    const QString staged = backup + ".tmp";
    QFile::remove(staged);  // left by a save that was interrupted; QFile::copy does not overwrite
    std::error_code ec;
    const bool copied = QFile::copy(rigPath_, staged);
    if (copied)
      fs::rename(staged.toStdString(), backup.toStdString(), ec);
    if (!copied || ec) {
      QFile::remove(staged);
      out.cancelWriting();
      return fail("cannot keep the previous version as " + backup);
    }
  }
  if (!out.commit())
    return fail(QString("cannot replace %1 (%2)").arg(rigPath_, out.errorString()));
  if (existed)
    QFile::setPermissions(rigPath_, permissions);
  loaded_ = doc;
  validate();
  showRigMessage(QString("Saved %1 (the previous version is %2). The shot screen uses the new "
                         "rig file from the next start of ATS Control; the running one keeps "
                         "the rig it opened.")
                     .arg(rigPath_, backup),
                 false);
  emit rigSaved(rigPath_);
  return true;
}

void SettingsPage::revertRig() {
  loadRig();
  showRigMessage({}, false);
}

// --- database ----------------------------------------------------------------------------------

void SettingsPage::setDatabasePath(const QString& path) {
  databasePath_->setText(path);
}

void SettingsPage::chooseDatabasePath(const QString& chosen) {
  if (chosen.trimmed().isEmpty())
    return;  // the dialog was cancelled
  const QString path = QFileInfo(chosen.trimmed()).absoluteFilePath();
  const DatabaseCheck check = checkDatabase(path.toStdString());
  if (!check.usable) {
    databaseMessage_->setText(check.message + " The database in use stays " +
                              databasePath_->text() + ".");
    databaseMessage_->setStyleSheet(kErrorStyle);
    return;
  }
  databaseMessage_->setText(check.message);
  databaseMessage_->setStyleSheet({});
  databasePath_->setText(path);
  emit databaseChosen(path);
}

}  // namespace ats::gui
