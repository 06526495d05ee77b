#include "gui/settings_page.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <QComboBox>
#include <QLabel>
#include <QLineEdit>
#include <QPlainTextEdit>
#include <QPushButton>
#include <QSignalSpy>
#include <QTableWidget>

#include "daq/rig_file.h"
#include "db/database.h"
#include "db/sqlite.h"
#include "gui/display_units.h"
#include "model/error.h"
#include "model/json_reader.h"
#include "model/units.h"
#include "tests/db/sample_run.h"
#include "tests/gui/gui_fixture.h"
#include "tests/support/cases.h"

namespace ats::gui {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const char* const kArefNames[] = {"ground", "common", "diff", "other"};

std::string fileText(const std::string& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// The names in `folder`, sorted.
std::vector<std::string> fileNames(const fs::path& folder) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(folder))
    names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

/// Every value of two rig files, field by field (RigFile has no operator==).
void expectSameRig(const daq::RigFile& a, const daq::RigFile& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.backend, b.backend);
  EXPECT_EQ(a.ai.device, b.ai.device);
  EXPECT_EQ(a.ai.subdevice, b.ai.subdevice);
  EXPECT_EQ(a.ai.scanRateHz, b.ai.scanRateHz);
  EXPECT_EQ(a.ai.bufferBytes, b.ai.bufferBytes);
  EXPECT_EQ(a.ai.pretriggerS, b.ai.pretriggerS);
  EXPECT_EQ(a.ai.posttriggerS, b.ai.posttriggerS);
  ASSERT_EQ(a.channels.size(), b.channels.size());
  for (std::size_t i = 0; i < a.channels.size(); ++i) {
    SCOPED_TRACE("channel " + std::to_string(i));
    EXPECT_EQ(a.channels[i].name, b.channels[i].name);
    EXPECT_EQ(a.channels[i].role, b.channels[i].role);
    EXPECT_EQ(a.channels[i].spec.channel, b.channels[i].spec.channel);
    EXPECT_EQ(a.channels[i].spec.range, b.channels[i].spec.range);
    EXPECT_EQ(a.channels[i].spec.aref, b.channels[i].spec.aref);
    EXPECT_EQ(a.channels[i].sensorSerial, b.channels[i].sensorSerial);
    EXPECT_EQ(a.channels[i].loopbackThresholdV, b.channels[i].loopbackThresholdV);
  }
  ASSERT_EQ(a.sensors.size(), b.sensors.size());
  for (std::size_t i = 0; i < a.sensors.size(); ++i) {
    SCOPED_TRACE("sensor " + std::to_string(i));
    EXPECT_EQ(a.sensors[i].serial, b.sensors[i].serial);
    EXPECT_EQ(a.sensors[i].model, b.sensors[i].model);
    EXPECT_EQ(a.sensors[i].quantity, b.sensors[i].quantity);
    EXPECT_EQ(a.sensors[i].sensitivityVPerSi, b.sensors[i].sensitivityVPerSi);
    EXPECT_EQ(a.sensors[i].offsetV, b.sensors[i].offsetV);
    EXPECT_EQ(a.sensors[i].invert, b.sensors[i].invert);
    EXPECT_EQ(a.sensors[i].calibrationDate, b.sensors[i].calibrationDate);
    EXPECT_EQ(a.sensors[i].calibrationDueDate, b.sensors[i].calibrationDueDate);
  }
  EXPECT_EQ(a.fire.line.device, b.fire.line.device);
  EXPECT_EQ(a.fire.line.subdevice, b.fire.line.subdevice);
  EXPECT_EQ(a.fire.line.channel, b.fire.line.channel);
  EXPECT_EQ(a.fire.line.kind, b.fire.line.kind);
  EXPECT_EQ(a.fire.line.activeHigh, b.fire.line.activeHigh);
  EXPECT_EQ(a.fire.pulseS, b.fire.pulseS);
  const daq::RigLimits& l = a.limits;
  const daq::RigLimits& m = b.limits;
  EXPECT_EQ(l.maxReservoirPressureGaugePa, m.maxReservoirPressureGaugePa);
  EXPECT_EQ(l.armTimeoutS, m.armTimeoutS);
  EXPECT_EQ(l.misfireWindowS, m.misfireWindowS);
  EXPECT_EQ(l.baselineS, m.baselineS);
  EXPECT_EQ(l.reservoirPressureTolerance, m.reservoirPressureTolerance);
  EXPECT_EQ(l.zeroOffsetMaxPressurePa, m.zeroOffsetMaxPressurePa);
  EXPECT_EQ(l.zeroOffsetMaxAccelerationMS2, m.zeroOffsetMaxAccelerationMS2);
  EXPECT_EQ(l.noiseMaxPressurePa, m.noiseMaxPressurePa);
  EXPECT_EQ(l.noiseMaxAccelerationMS2, m.noiseMaxAccelerationMS2);
  EXPECT_EQ(l.minFreeDiskBytes, m.minFreeDiskBytes);
  EXPECT_EQ(l.calibrationWarningDays, m.calibrationWarningDays);
  EXPECT_EQ(a.sim, b.sim);
}

/// The message daq::parseRigFile gives for the shipped rig with `change` applied.
std::string parserMessage(const std::function<void(json&)>& change) {
  json document = readJsonFile(test::configPath("sim.rig.json"));
  change(document);
  try {
    daq::parseRigFile(document, "sim.rig.json", ".");
  } catch (const InputError& e) {
    return e.detail();
  }
  ADD_FAILURE() << "the parser accepted the change";
  return {};
}

/// The display units, put back to the lab's when the test ends (other tests expect them).
struct LabUnitsAfterwards {
  ~LabUnitsAfterwards() { DisplayUnits::instance().setSystem(UnitSystem::Lab); }
};

class SettingsPageTest : public ::testing::Test {
 protected:
  SettingsPageTest() { fs::copy_file(test::configPath("sim.rig.json"), rigPath()); }

  /// The rig file of the page: a copy of the shipped one. (parseRigFile does not open the
  /// `sim.case` it names, so the case file need not be copied.)
  std::string rigPath() const { return dir_.path("sim.rig.json"); }
  SettingsPage& page() {
    if (!page_) {
      page_ = std::make_unique<SettingsPage>(QString::fromStdString(rigPath()),
                                             QString::fromStdString(dir_.path("runs.sqlite")));
    }
    return *page_;
  }
  template <typename T>
  T* find(const char* name) {
    T* widget = page().findChild<T*>(name);
    EXPECT_NE(widget, nullptr) << name;
    return widget;
  }
  QLineEdit* edit(const char* name) { return find<QLineEdit>(name); }
  QLabel* label(const char* name) { return find<QLabel>(name); }
  QComboBox* combo(const char* name) { return find<QComboBox>(name); }
  QTableWidget* table(const char* name) { return find<QTableWidget>(name); }
  QComboBox* cellCombo(const char* name, int row, int column) {
    return qobject_cast<QComboBox*>(table(name)->cellWidget(row, column));
  }
  QString cell(const char* name, int row, int column) {
    return table(name)->item(row, column)->text();
  }
  void setCell(const char* name, int row, int column, const QString& text) {
    table(name)->item(row, column)->setText(text);
  }
  bool marked(const char* name, int row, int column) {
    return table(name)->item(row, column)->background().color() == QColor("#ffcdd2");
  }
  bool saveEnabled() { return find<QPushButton>("saveRig")->isEnabled(); }
  QString rigError() { return label("rigError")->text(); }
  int limitRow(const QString& key) {
    QTableWidget* limits = table("limits");
    for (int r = 0; r < limits->rowCount(); ++r) {
      if (limits->verticalHeaderItem(r)->text() == key)
        return r;
    }
    ADD_FAILURE() << "no limit " << key.toStdString();
    return 0;
  }

  // The application first: members are made in declaration order, and the page needs it.
  QApplication& app_ = test::guiApplication();
  db::test::ScratchDir dir_;
  std::unique_ptr<SettingsPage> page_;
};

TEST_F(SettingsPageTest, ShowsTheFilesValues) {
  const daq::RigFile rig = daq::loadRigFile(rigPath());
  EXPECT_EQ(edit("rigPath")->text().toStdString(), rigPath());
  EXPECT_EQ(edit("rigName")->text().toStdString(), rig.name);
  EXPECT_EQ(combo("backend")->currentData().toString(), daq::toString(rig.backend));
  EXPECT_EQ(edit("aiDevice")->text().toStdString(), rig.ai.device);
  EXPECT_TRUE(edit("aiSubdevice")->text().isEmpty());  // absent: the first that streams
  EXPECT_EQ(edit("scanRate")->text().toDouble(), rig.ai.scanRateHz);
  EXPECT_EQ(edit("pretrigger")->text().toDouble(), rig.ai.pretriggerS);
  EXPECT_EQ(edit("posttrigger")->text().toDouble(), rig.ai.posttriggerS);

  ASSERT_EQ(table("channels")->rowCount(), static_cast<int>(rig.channels.size()));
  for (int r = 0; r < static_cast<int>(rig.channels.size()); ++r) {
    const daq::ChannelConfig& c = rig.channels[static_cast<std::size_t>(r)];
    EXPECT_EQ(cell("channels", r, SettingsPage::kChName).toStdString(), c.name);
    EXPECT_EQ(cellCombo("channels", r, SettingsPage::kChRole)->currentData().toString(),
              daq::toString(c.role));
    EXPECT_EQ(cell("channels", r, SettingsPage::kChChannel).toInt(), c.spec.channel);
    EXPECT_EQ(cell("channels", r, SettingsPage::kChRange).toInt(), c.spec.range);
    EXPECT_EQ(cellCombo("channels", r, SettingsPage::kChAref)->currentData().toString(),
              kArefNames[static_cast<int>(c.spec.aref)]);
    EXPECT_EQ(cellCombo("channels", r, SettingsPage::kChSensor)->currentText().toStdString(),
              c.sensorSerial);
  }
  EXPECT_EQ(cell("channels", 3, SettingsPage::kChThreshold).toDouble(),
            rig.channels[3].loopbackThresholdV);

  ASSERT_EQ(table("sensors")->rowCount(), static_cast<int>(rig.sensors.size()));
  for (int r = 0; r < static_cast<int>(rig.sensors.size()); ++r) {
    const daq::SensorRecord& s = rig.sensors[static_cast<std::size_t>(r)];
    EXPECT_EQ(cell("sensors", r, SettingsPage::kSeSerial).toStdString(), s.serial);
    EXPECT_EQ(cell("sensors", r, SettingsPage::kSeModel).toStdString(), s.model);
    EXPECT_EQ(cell("sensors", r, SettingsPage::kSeCalibrated).toStdString(), s.calibrationDate);
    EXPECT_EQ(cell("sensors", r, SettingsPage::kSeDue).toStdString(), s.calibrationDueDate);
    // The sensitivity as the calibration sheet gives it, in the unit beside it.
    const QString unit = cellCombo("sensors", r, SettingsPage::kSeUnit)->currentData().toString();
    const double factor = unit == "mV/psi" ? 1e-3 / units::kPascalPerPsi
                          : unit == "mV/g" ? 1e-3 / units::kStandardGravity
                                           : std::nan("");
    EXPECT_NEAR(cell("sensors", r, SettingsPage::kSeSensitivity).toDouble() * factor,
                s.sensitivityVPerSi, 1e-12 * s.sensitivityVPerSi);
    EXPECT_TRUE(cell("sensors", r, SettingsPage::kSeStatus).startsWith("due in"));
  }

  // Limits: the file's value where it has one, else its (empty) cell and the parser's default.
  const auto effective = [&](const char* key) {
    const int row = limitRow(key);
    const QString value = cell("limits", row, SettingsPage::kLiValue);
    return value.isEmpty() ? cell("limits", row, SettingsPage::kLiDefault).toDouble()
                           : value.toDouble();
  };
  EXPECT_EQ(effective("max_reservoir_pressure_gauge_Pa"), rig.limits.maxReservoirPressureGaugePa);
  EXPECT_EQ(effective("arm_timeout_s"), rig.limits.armTimeoutS);
  EXPECT_TRUE(cell("limits", limitRow("misfire_window_s"), SettingsPage::kLiValue).isEmpty());
  EXPECT_EQ(effective("misfire_window_s"), rig.limits.misfireWindowS);
  EXPECT_EQ(effective("baseline_s"), rig.limits.baselineS);
  EXPECT_EQ(effective("reservoir_pressure_tolerance"), rig.limits.reservoirPressureTolerance);
  EXPECT_EQ(effective("zero_offset_max_pressure_Pa"), rig.limits.zeroOffsetMaxPressurePa);
  EXPECT_EQ(effective("zero_offset_max_acceleration_m_s2"),
            rig.limits.zeroOffsetMaxAccelerationMS2);
  EXPECT_EQ(effective("noise_max_pressure_Pa"), rig.limits.noiseMaxPressurePa);
  EXPECT_EQ(effective("noise_max_acceleration_m_s2"), rig.limits.noiseMaxAccelerationMS2);
  EXPECT_EQ(effective("min_free_disk_bytes"), rig.limits.minFreeDiskBytes);
  EXPECT_EQ(effective("calibration_warning_days"), rig.limits.calibrationWarningDays);
  EXPECT_EQ(table("limits")->rowCount(), 11);

  EXPECT_EQ(edit("fireSubdevice")->text().toInt(), rig.fire.line.subdevice);
  EXPECT_EQ(edit("fireChannel")->text().toInt(), rig.fire.line.channel);
  EXPECT_EQ(combo("fireActive")->currentData().toString(),
            rig.fire.line.activeHigh ? "high" : "low");
  EXPECT_EQ(edit("firePulse")->text().toDouble(), rig.fire.pulseS);

  const QString sim = find<QPlainTextEdit>("simSection")->toPlainText();
  EXPECT_TRUE(sim.contains("bag_a_ats.case.json")) << sim.toStdString();
  EXPECT_TRUE(find<QPlainTextEdit>("simSection")->isReadOnly());

  EXPECT_TRUE(rigError().isEmpty()) << rigError().toStdString();
  EXPECT_FALSE(page().hasUnsavedChanges());
  EXPECT_FALSE(saveEnabled());  // nothing to save yet
}

TEST_F(SettingsPageTest, EditAndSaveRoundTrips) {
  const std::string original = fileText(rigPath());
  daq::RigFile expected = daq::loadRigFile(rigPath());
  edit("scanRate")->setText("4000");
  setCell("channels", 1, SettingsPage::kChRange, "2");
  setCell("limits", limitRow("misfire_window_s"), SettingsPage::kLiValue, "0.12");
  // A limit cleared is written back absent; the parser's default then applies.
  setCell("limits", limitRow("arm_timeout_s"), SettingsPage::kLiValue, "");
  expected.ai.scanRateHz = 4000;
  expected.channels[1].spec.range = 2;
  expected.limits.misfireWindowS = 0.12;
  EXPECT_TRUE(page().hasUnsavedChanges());
  ASSERT_TRUE(saveEnabled()) << rigError().toStdString();

  find<QPushButton>("saveRig")->click();
  EXPECT_FALSE(page().hasUnsavedChanges());
  EXPECT_TRUE(label("rigMessage")->text().contains("next start of ATS Control"))
      << label("rigMessage")->text().toStdString();

  const daq::RigFile saved = daq::loadRigFile(rigPath());
  expectSameRig(saved, expected);
  const json savedJson = readJsonFile(rigPath());
  const json originalJson = json::parse(original);
  EXPECT_EQ(savedJson.at("sim"), originalJson.at("sim"));
  EXPECT_FALSE(savedJson.at("limits").contains("arm_timeout_s"));
  EXPECT_FALSE(savedJson.at("limits").contains("baseline_s"));  // never set, still absent
  EXPECT_EQ(saved.limits.armTimeoutS, daq::RigLimits{}.armTimeoutS);
  // The previous version is kept beside it; no temporary file is left.
  EXPECT_EQ(fileText(rigPath() + ".bak"), original);
  int files = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir_.dir()))
    ++files;
  EXPECT_EQ(files, 2);  // the rig file and its .bak
}

TEST_F(SettingsPageTest, SaveReplacesAnOlderBackupWithTheFileAsItWasJustBefore) {
  const std::string original = fileText(rigPath());
  std::ofstream(rigPath() + ".bak") << "an older backup\n";
  edit("scanRate")->setText("4000");
  ASSERT_TRUE(page().saveRig()) << label("rigMessage")->text().toStdString();
  EXPECT_EQ(daq::loadRigFile(rigPath()).ai.scanRateHz, 4000);
  EXPECT_EQ(fileText(rigPath() + ".bak"), original);
  EXPECT_EQ(fileNames(dir_.dir()),
            (std::vector<std::string>{"sim.rig.json", "sim.rig.json.bak"}));  // no .bak.tmp
}

TEST_F(SettingsPageTest, TwoSavesInARowKeepTheFormsEdits) {
  edit("scanRate")->setText("4000");
  ASSERT_TRUE(page().saveRig()) << label("rigMessage")->text().toStdString();
  const std::string afterFirst = fileText(rigPath());
  EXPECT_EQ(edit("scanRate")->text(), "4000");  // the form is not reset by saving
  setCell("channels", 1, SettingsPage::kChRange, "2");
  EXPECT_TRUE(page().hasUnsavedChanges());
  ASSERT_TRUE(page().saveRig()) << label("rigMessage")->text().toStdString();
  EXPECT_FALSE(page().hasUnsavedChanges());
  EXPECT_EQ(edit("scanRate")->text(), "4000");
  EXPECT_EQ(cell("channels", 1, SettingsPage::kChRange), "2");
  const daq::RigFile saved = daq::loadRigFile(rigPath());
  EXPECT_EQ(saved.ai.scanRateHz, 4000);  // the first save's edit is still in the second's file
  EXPECT_EQ(saved.channels[1].spec.range, 2);
  EXPECT_EQ(fileText(rigPath() + ".bak"), afterFirst);
  EXPECT_EQ(fileNames(dir_.dir()), (std::vector<std::string>{"sim.rig.json", "sim.rig.json.bak"}));
}

TEST_F(SettingsPageTest, OutOfRangeChannelRangeIsShownOnItsCell) {
  // The parser takes any range index 0 to 255 (the card's count is checked at scan setup), so
  // 256 is the bad value here; 99 would pass.
  setCell("channels", 2, SettingsPage::kChRange, "256");
  const std::string message = parserMessage([](json& rig) { rig["channels"][2]["range"] = 256; });
  EXPECT_TRUE(marked("channels", 2, SettingsPage::kChRange));
  EXPECT_TRUE(table("channels")
                  ->item(2, SettingsPage::kChRange)
                  ->toolTip()
                  .contains(QString::fromStdString(message)))
      << table("channels")->item(2, SettingsPage::kChRange)->toolTip().toStdString();
  EXPECT_TRUE(rigError().contains("channels[2].range")) << rigError().toStdString();
  EXPECT_FALSE(marked("channels", 2, SettingsPage::kChChannel));
  EXPECT_FALSE(saveEnabled());
  EXPECT_FALSE(page().saveRig());
  EXPECT_EQ(daq::loadRigFile(rigPath()).channels[2].spec.range, 1);  // not written

  setCell("channels", 2, SettingsPage::kChRange, "3");
  EXPECT_FALSE(marked("channels", 2, SettingsPage::kChRange));
  EXPECT_TRUE(rigError().isEmpty()) << rigError().toStdString();
  EXPECT_TRUE(saveEnabled());
}

TEST_F(SettingsPageTest, NegativeScanRateIsShownOnItsField) {
  edit("scanRate")->setText("-5000");
  const std::string message = parserMessage([](json& rig) { rig["ai"]["scan_rate_Hz"] = -5000; });
  EXPECT_FALSE(label("scanRateError")->isHidden());
  EXPECT_TRUE(label("scanRateError")->text().contains(QString::fromStdString(message)))
      << label("scanRateError")->text().toStdString();
  EXPECT_TRUE(label("pretriggerError")->isHidden());
  EXPECT_TRUE(rigError().contains("ai.scan_rate_Hz")) << rigError().toStdString();
  EXPECT_FALSE(saveEnabled());
}

TEST_F(SettingsPageTest, TypoedArefFromTheFileIsShownWithTheParsersSuggestion) {
  json rig = readJsonFile(rigPath());
  rig["channels"][1]["aref"] = "grund";
  std::ofstream(rigPath()) << rig.dump(2);

  QComboBox* aref = cellCombo("channels", 1, SettingsPage::kChAref);
  EXPECT_EQ(aref->currentData().toString(), "grund");  // shown as the file has it
  EXPECT_TRUE(marked("channels", 1, SettingsPage::kChAref));
  const QString tip = table("channels")->item(1, SettingsPage::kChAref)->toolTip();
  EXPECT_TRUE(tip.contains("did you mean \"ground\"")) << tip.toStdString();
  EXPECT_TRUE(rigError().contains("channels[1].aref")) << rigError().toStdString();
  EXPECT_FALSE(saveEnabled());

  aref->setCurrentIndex(aref->findData("ground"));
  EXPECT_FALSE(marked("channels", 1, SettingsPage::kChAref));
  EXPECT_TRUE(saveEnabled());
  ASSERT_TRUE(page().saveRig());
  EXPECT_EQ(daq::loadRigFile(rigPath()).channels[1].spec.aref, daq::Aref::Ground);
}

TEST_F(SettingsPageTest, SensorSerialNoSensorHasIsShownOnTheChannel) {
  // Renaming the sensor leaves channel P1 naming a serial no sensor has.
  setCell("sensors", 0, SettingsPage::kSeSerial, "P1-99999");
  EXPECT_TRUE(marked("channels", 0, SettingsPage::kChSensor));
  const QString tip = table("channels")->item(0, SettingsPage::kChSensor)->toolTip();
  EXPECT_TRUE(tip.contains("no sensor with serial \"P1-21794\"")) << tip.toStdString();
  EXPECT_FALSE(label("channelsError")->isHidden());
  EXPECT_FALSE(saveEnabled());
  // The channel's sensor combo now offers the new serial; choosing it repairs the rig.
  QComboBox* sensor = cellCombo("channels", 0, SettingsPage::kChSensor);
  ASSERT_GE(sensor->findText("P1-99999"), 0);
  sensor->setCurrentIndex(sensor->findText("P1-99999"));
  EXPECT_FALSE(marked("channels", 0, SettingsPage::kChSensor));
  EXPECT_TRUE(rigError().isEmpty()) << rigError().toStdString();
  EXPECT_TRUE(saveEnabled());
}

TEST_F(SettingsPageTest, UnparsableNumberIsAnErrorOnItsFieldNeverDropped) {
  edit("pretrigger")->setText("0,1");
  EXPECT_FALSE(label("pretriggerError")->isHidden());
  EXPECT_TRUE(label("pretriggerError")->text().contains("is not a number"))
      << label("pretriggerError")->text().toStdString();
  EXPECT_EQ(page().rigDocument()["ai"]["pretrigger_s"], "0,1");
  setCell("sensors", 1, SettingsPage::kSeSensitivity, "fifty");
  EXPECT_TRUE(marked("sensors", 1, SettingsPage::kSeSensitivity));
  setCell("limits", limitRow("baseline_s"), SettingsPage::kLiValue, "0.2s");
  EXPECT_TRUE(marked("limits", limitRow("baseline_s"), SettingsPage::kLiValue));
  EXPECT_FALSE(label("limitsError")->isHidden());
  EXPECT_FALSE(saveEnabled());
  EXPECT_FALSE(page().saveRig());
  EXPECT_EQ(fileText(rigPath()), fileText(test::configPath("sim.rig.json")));

  edit("pretrigger")->setText("0.1");
  setCell("sensors", 1, SettingsPage::kSeSensitivity, "50");
  setCell("limits", limitRow("baseline_s"), SettingsPage::kLiValue, "");
  EXPECT_TRUE(label("pretriggerError")->isHidden());
  EXPECT_TRUE(rigError().isEmpty()) << rigError().toStdString();
  EXPECT_FALSE(page().hasUnsavedChanges());  // back to what the file says
}

TEST_F(SettingsPageTest, PastDueAndSoonDueSensorsAreMarked) {
  const QDate today = QDate::currentDate();
  setCell("sensors", 0, SettingsPage::kSeCalibrated, "2019-01-01");
  setCell("sensors", 0, SettingsPage::kSeDue, "2020-01-01");
  setCell("sensors", 1, SettingsPage::kSeCalibrated, today.addYears(-1).toString(Qt::ISODate));
  setCell("sensors", 1, SettingsPage::kSeDue, today.addDays(10).toString(Qt::ISODate));
  EXPECT_EQ(cell("sensors", 0, SettingsPage::kSeStatus),
            "past due: recalibrate before the next shot");
  EXPECT_EQ(table("sensors")->item(0, SettingsPage::kSeStatus)->foreground().color(),
            QColor("#c62828"));
  EXPECT_EQ(table("sensors")->item(0, SettingsPage::kSeDue)->foreground().color(),
            QColor("#c62828"));
  // Within the parser's default 30-day warning: amber.
  EXPECT_TRUE(cell("sensors", 1, SettingsPage::kSeStatus).startsWith("due in 10 day"));
  EXPECT_EQ(table("sensors")->item(1, SettingsPage::kSeStatus)->foreground().color(),
            QColor("#b26a00"));
  EXPECT_EQ(table("sensors")->item(2, SettingsPage::kSeStatus)->foreground().style(), Qt::NoBrush);
  // The rig's own warning period decides: at 5 days, 10 days ahead is not yet a warning.
  setCell("limits", limitRow("calibration_warning_days"), SettingsPage::kLiValue, "5");
  EXPECT_EQ(table("sensors")->item(1, SettingsPage::kSeStatus)->foreground().style(), Qt::NoBrush);
  EXPECT_TRUE(rigError().isEmpty()) << rigError().toStdString();  // a due date is not an error
}

TEST_F(SettingsPageTest, AddedChannelNeedsANameAndRemovingItRestoresTheFile) {
  find<QPushButton>("addChannel")->click();
  ASSERT_EQ(table("channels")->rowCount(), 5);
  EXPECT_TRUE(marked("channels", 4, SettingsPage::kChName));
  EXPECT_TRUE(rigError().contains("channels[4].name")) << rigError().toStdString();
  EXPECT_FALSE(saveEnabled());
  table("channels")->setCurrentCell(4, 0);
  find<QPushButton>("removeChannel")->click();
  EXPECT_EQ(table("channels")->rowCount(), 4);
  EXPECT_TRUE(rigError().isEmpty()) << rigError().toStdString();
  EXPECT_FALSE(page().hasUnsavedChanges());
}

TEST_F(SettingsPageTest, EveryChoiceTheCombosOfferIsOneTheParserAccepts) {
  QComboBox* aref = cellCombo("channels", 0, SettingsPage::kChAref);
  for (int i = 0; i < aref->count(); ++i) {
    aref->setCurrentIndex(i);
    EXPECT_TRUE(rigError().isEmpty())
        << aref->currentText().toStdString() << ": " << rigError().toStdString();
  }
  for (const char* name : {"fireType", "fireActive", "backend"}) {
    QComboBox* choice = combo(name);
    for (int i = 0; i < choice->count(); ++i) {
      choice->setCurrentIndex(i);
      EXPECT_TRUE(rigError().isEmpty())
          << name << " " << choice->currentText().toStdString() << ": " << rigError().toStdString();
    }
  }
}

/// Makes `folder` unwritable for this process: its mode, and (as root, who ignores modes) the
/// effective user, until destroyed.
class ReadOnlyFolder {
 public:
  explicit ReadOnlyFolder(const fs::path& folder) : folder_(folder) {
    ::chmod(folder_.c_str(), 0555);
    if (::geteuid() == 0)
      dropped_ = ::seteuid(65534) == 0;  // "nobody"; the real uid stays root to come back
  }
  ~ReadOnlyFolder() {
    if (dropped_) {
      EXPECT_EQ(::seteuid(0), 0);
    }
    ::chmod(folder_.c_str(), 0755);
  }

 private:
  fs::path folder_;
  bool dropped_ = false;
};

TEST_F(SettingsPageTest, SavingToAReadOnlyFolderSaysWhatToDoAndKeepsTheEdits) {
  page();
  edit("scanRate")->setText("4000");
  bool saved = true;
  {
    const ReadOnlyFolder readOnly(dir_.dir());
    saved = page().saveRig();
  }
  EXPECT_FALSE(saved);
  const QString message = label("rigMessage")->text();
  EXPECT_TRUE(message.startsWith("Not saved")) << message.toStdString();
  EXPECT_TRUE(message.contains("write access")) << message.toStdString();
  EXPECT_EQ(edit("scanRate")->text(), "4000");
  EXPECT_TRUE(page().hasUnsavedChanges());
  EXPECT_TRUE(saveEnabled());  // try again once the folder is writable
  EXPECT_EQ(daq::loadRigFile(rigPath()).ai.scanRateHz, 5000);
  EXPECT_FALSE(fs::exists(rigPath() + ".bak"));
  ASSERT_TRUE(page().saveRig());
  EXPECT_EQ(daq::loadRigFile(rigPath()).ai.scanRateHz, 4000);
}

/// Makes `file` writable but unreadable for this process (in a folder anyone may write), so that
/// copying it fails while saving over it and removing files beside it still work: the effect of
/// a copy that cannot be completed, as on a full disk. As root, who ignores modes, the effective
/// user becomes "nobody" until destroyed.
class UnreadableFile {
 public:
  explicit UnreadableFile(const fs::path& file) : file_(file) {
    ::chmod(file_.parent_path().c_str(), 0777);
    ::chmod(file_.c_str(), 0222);
    if (::geteuid() == 0)
      dropped_ = ::seteuid(65534) == 0;
  }
  ~UnreadableFile() {
    if (dropped_) {
      EXPECT_EQ(::seteuid(0), 0);
    }
    ::chmod(file_.c_str(), 0644);
    ::chmod(file_.parent_path().c_str(), 0755);
  }

 private:
  fs::path file_;
  bool dropped_ = false;
};

TEST_F(SettingsPageTest, ABackupThatCannotBeCopiedKeepsThePreviousBackupAndTheFile) {
  const std::string original = fileText(rigPath());
  std::ofstream(rigPath() + ".bak") << "the previous backup\n";
  page();
  edit("scanRate")->setText("4000");
  bool saved = true;
  {
    const UnreadableFile unreadable(rigPath());
    saved = page().saveRig();
  }
  EXPECT_FALSE(saved);
  const QString message = label("rigMessage")->text();
  EXPECT_TRUE(message.startsWith("Not saved: cannot keep the previous version"))
      << message.toStdString();
  EXPECT_EQ(fileText(rigPath() + ".bak"), "the previous backup\n");
  EXPECT_EQ(fileText(rigPath()), original);  // not committed without its backup
  EXPECT_EQ(fileNames(dir_.dir()), (std::vector<std::string>{"sim.rig.json", "sim.rig.json.bak"}));
  EXPECT_EQ(edit("scanRate")->text(), "4000");
  EXPECT_TRUE(page().hasUnsavedChanges());
}

TEST_F(SettingsPageTest, RevertReloadsTheFile) {
  edit("rigName")->setText("renamed");
  ASSERT_TRUE(page().hasUnsavedChanges());
  find<QPushButton>("revertRig")->click();
  EXPECT_EQ(edit("rigName")->text().toStdString(), daq::loadRigFile(rigPath()).name);
  EXPECT_FALSE(page().hasUnsavedChanges());
}

TEST_F(SettingsPageTest, DisplayUnitsComboAndTheApplicationsChoiceFollowEachOther) {
  const LabUnitsAfterwards restore;
  DisplayUnits::instance().setSystem(UnitSystem::Lab);
  QComboBox* units = combo("displayUnits");
  EXPECT_EQ(units->currentData().toString(), systemKey(UnitSystem::Lab));
  const int pressureRow = limitRow("max_reservoir_pressure_gauge_Pa");
  EXPECT_TRUE(cell("limits", pressureRow, SettingsPage::kLiShown).contains("psi"));

  units->setCurrentIndex(units->findData(systemKey(UnitSystem::SI)));
  EXPECT_EQ(DisplayUnits::instance().system(), UnitSystem::SI);
  EXPECT_TRUE(cell("limits", pressureRow, SettingsPage::kLiShown).startsWith("689"))
      << cell("limits", pressureRow, SettingsPage::kLiShown).toStdString();  // 689.5 kPa

  DisplayUnits::instance().setSystem(UnitSystem::Lab);
  EXPECT_EQ(units->currentData().toString(), systemKey(UnitSystem::Lab));
  EXPECT_TRUE(cell("limits", pressureRow, SettingsPage::kLiShown).startsWith("100"))
      << cell("limits", pressureRow, SettingsPage::kLiShown).toStdString();  // 100 psig
}

TEST_F(SettingsPageTest, CorruptOrForeignDatabaseIsRefusedAndTheCurrentOneKept) {
  const QString current = edit("databasePath")->text();
  QSignalSpy chosen(&page(), &SettingsPage::databaseChosen);
  const std::string corrupt = dir_.path("corrupt.sqlite");
  std::ofstream(corrupt) << "this is not an SQLite file, just text that looks like nothing\n";
  const std::string foreign = dir_.path("foreign.sqlite");
  {
    db::Connection connection(foreign, false);
    connection.execute("CREATE TABLE recipes (name TEXT)");
  }
  const std::string missingFolder = dir_.path("no_such_folder/runs.sqlite");
  for (const std::string& path : {corrupt, foreign, missingFolder}) {
    SCOPED_TRACE(path);
    page().askDatabasePath = [&] { return QString::fromStdString(path); };
    find<QPushButton>("chooseDatabase")->click();
    const QString message = label("databaseMessage")->text();
    EXPECT_TRUE(message.contains(QString::fromStdString(fs::path(path).parent_path().string())))
        << message.toStdString();
    EXPECT_TRUE(message.contains("stays " + current)) << message.toStdString();
    EXPECT_EQ(edit("databasePath")->text(), current);
  }
  EXPECT_EQ(chosen.count(), 0);
  EXPECT_FALSE(fs::exists(dir_.path("no_such_folder")));  // not made behind the user's back
  EXPECT_EQ(db::Connection(foreign, true).scalarInteger("SELECT count(*) FROM sqlite_master"),
            1);  // the foreign file untouched: no ATS tables added
}

TEST_F(SettingsPageTest, WritableDatabaseInAReadOnlyFolderIsRefused) {
  // SQLite keeps a WAL database's -wal and -shm files beside it: a writable file is not enough.
  const fs::path folder = dir_.dir() / "read_only";
  fs::create_directory(folder);
  const std::string path = (folder / "runs.sqlite").string();
  db::Database::open(path, db::OpenMode::ReadWrite);
  fs::permissions(path, fs::perms::owner_all | fs::perms::group_all | fs::perms::others_read |
                            fs::perms::others_write);  // writable by "nobody" too, below
  const QString current = edit("databasePath")->text();
  QSignalSpy chosen(&page(), &SettingsPage::databaseChosen);
  page().askDatabasePath = [&] { return QString::fromStdString(path); };
  // With the -wal and -shm files there (another ATS Control has it open) SQLite can read the
  // file; without them it cannot. Either way the folder is what to fix.
  for (const bool walFilesPresent : {true, false}) {
    SCOPED_TRACE(walFilesPresent ? "-wal and -shm present" : "no -wal or -shm");
    std::optional<db::Database> other;
    if (walFilesPresent) {
      other.emplace(db::Database::open(path, db::OpenMode::ReadWrite));
      ASSERT_TRUE(fs::exists(path + "-shm"));
    }
    {
      const ReadOnlyFolder readOnly(folder);
      find<QPushButton>("chooseDatabase")->click();
    }
    const QString message = label("databaseMessage")->text();
    EXPECT_TRUE(message.contains("ask for write access to " + QString::fromStdString(folder)))
        << message.toStdString();
    EXPECT_TRUE(message.contains("choose another folder")) << message.toStdString();
    EXPECT_TRUE(message.contains("stays " + current)) << message.toStdString();
    EXPECT_EQ(edit("databasePath")->text().toStdString(), current.toStdString());
    EXPECT_EQ(chosen.count(), 0);
  }
}

TEST_F(SettingsPageTest, FreshPathBecomesAnATSDatabaseAndIsEmitted) {
  QSignalSpy chosen(&page(), &SettingsPage::databaseChosen);
  const std::string path = dir_.path("new.sqlite");
  page().askDatabasePath = [&] { return QString::fromStdString(path); };
  find<QPushButton>("chooseDatabase")->click();
  ASSERT_EQ(chosen.count(), 1) << label("databaseMessage")->text().toStdString();
  EXPECT_EQ(chosen.at(0).at(0).toString().toStdString(), path);
  EXPECT_EQ(edit("databasePath")->text().toStdString(), path);
  EXPECT_EQ(db::Database::open(path, db::OpenMode::ReadOnly).report().schemaVersion,
            db::Database::kSchemaVersion);

  // Choosing it again: an existing ATS Control database, accepted as it is.
  find<QPushButton>("chooseDatabase")->click();
  EXPECT_EQ(chosen.count(), 2);
  EXPECT_TRUE(label("databaseMessage")->text().contains("0 run"))
      << label("databaseMessage")->text().toStdString();
  // A cancelled dialog changes nothing.
  page().askDatabasePath = [] { return QString(); };
  find<QPushButton>("chooseDatabase")->click();
  EXPECT_EQ(chosen.count(), 2);
}

}  // namespace
}  // namespace ats::gui
