#pragma once

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <QString>
#include <QWidget>
#include <nlohmann/json.hpp>

class QComboBox;
class QHBoxLayout;
class QLabel;
class QLineEdit;
class QPlainTextEdit;
class QPushButton;
class QTabWidget;
class QTableWidget;

namespace ats::gui {

/// The settings screen (issue 7 §5).
///
/// The rig file (`*.rig.json`, config/README.md) edited as a form: general (name, backend,
/// ai.*), the channel list and the sensors as tables, the fire line, every limit the parser
/// knows (an empty limit is written back absent; its default is shown beside it). Every edit
/// rebuilds the JSON and runs daq::parseRigFile on it; the error is shown on the field or table
/// cell its key path names (red) and in `rigError`, and Save is disabled while there is one. A
/// number that does not parse is an error on its field, never clamped or dropped. Sections the
/// form does not model (`sim`) are kept verbatim and shown read-only. Save replaces the file
/// atomically and keeps the previous version as `<file>.bak`; the running shot worker keeps the
/// rig it opened, so the shot screen uses the saved file from the next start of ATS Control.
/// Calibration due dates in the past are red, due within `limits.calibration_warning_days`
/// amber. Also: the display units (DisplayUnits::instance(), both ways) and the database
/// location (checked with the db layer before `databaseChosen` is emitted).
///
/// Object names: `rigPath`, `rigTabs`; general `rigName`, `backend`, `aiDevice`, `aiSubdevice`,
/// `scanRate`, `bufferBytes`, `pretrigger`, `posttrigger`; tables `channels`, `sensors`,
/// `limits` (QTableWidget; a bad cell has a red background and the message as tooltip) with
/// `addChannel`, `removeChannel`, `addSensor`, `removeSensor` and messages `channelsError`,
/// `sensorsError`, `limitsError`; fire line `fireDevice`, `fireSubdevice`, `fireChannel`,
/// `fireType`, `fireActive`, `firePulse`; `simSection` (read-only text); per-field messages
/// `<field>Error`; `rigError` (every problem, with its key path), `saveRig`, `revertRig`,
/// `rigMessage`; `displayUnits`; `databasePath`, `chooseDatabase`, `databaseMessage`.
class SettingsPage : public QWidget {
  Q_OBJECT
 public:
  /// The table columns, for tests and for mapping key paths to cells.
  enum ChannelColumn { kChName, kChRole, kChChannel, kChRange, kChAref, kChSensor, kChThreshold };
  enum SensorColumn {
    kSeSerial,
    kSeModel,
    kSeQuantity,
    kSeSensitivity,
    kSeUnit,
    kSeOffset,
    kSeInvert,
    kSeCalibrated,
    kSeDue,
    kSeStatus,
  };
  enum LimitColumn { kLiName, kLiValue, kLiUnit, kLiDefault, kLiShown };

  /// Edits the rig file at `rigPath` (the one in use); shows `databasePath` as the database.
  SettingsPage(const QString& rigPath, const QString& databasePath, QWidget* parent = nullptr);

  /// Whether the form differs from the file as last loaded or saved.
  bool hasUnsavedChanges() const;
  /// Whether the form's rig file passes daq::parseRigFile.
  bool rigValid() const { return problems_.empty(); }
  /// The rig file the form describes (what Save would write).
  nlohmann::ordered_json rigDocument() const;
  QString rigPath() const { return rigPath_; }

  /// Writes the form to the rig file (atomically, the previous version kept as `.bak`); false
  /// with the reason in `rigMessage` when it cannot (the form keeps every edit).
  bool saveRig();
  /// Reloads the rig file from disk, discarding the form's edits.
  void revertRig();

  /// Shows `path` as the database in use (the main window calls it when it switches).
  void setDatabasePath(const QString& path);
  /// Checks `path` with the db layer and, if it is (or can be made) an ATS Control database,
  /// shows it and emits databaseChosen; otherwise says why in `databaseMessage`.
  void chooseDatabasePath(const QString& path);

  /// Asks for a database file (tests replace it); an empty answer cancels. Default: a save
  /// dialog for *.sqlite that does not ask before picking an existing file.
  std::function<QString()> askDatabasePath;

 signals:
  /// A database the user chose and the db layer opened; the main window stores and uses it.
  void databaseChosen(const QString& path);
  /// After a successful save.
  void rigSaved(const QString& path);

 private:
  struct Field {
    QWidget* widget = nullptr;  ///< QLineEdit or QComboBox
    QLabel* error = nullptr;
    int tab = 0;
  };
  /// A problem of the rig file: its key path and the message.
  struct Problem {
    std::string path;
    QString message;
  };

  QWidget* buildRigEditor();
  QWidget* buildGeneralTab();
  QWidget* buildChannelsTab();
  QWidget* buildSensorsTab();
  /// "Add <noun>" (a new entry: an empty kept row, then `addRow` fills the table's row) and
  /// "Remove <noun>" (the selected row and its kept JSON) under a list table.
  QHBoxLayout* listButtons(QWidget* page, const QString& noun, QTableWidget* table,
                           std::vector<nlohmann::ordered_json>* keptRows,
                           const std::function<void()>& addRow);
  QWidget* buildFireTab();
  QWidget* buildLimitsTab();
  QWidget* buildOtherTab();
  QWidget* buildDisplayAndDatabase();
  QLineEdit* addLineField(QWidget* parent, const QString& name, const QString& label,
                          const QString& unit, const QString& tip, int tab);
  QComboBox* addChoiceField(QWidget* parent, const QString& name, const QString& label,
                            const QStringList& choices, const QString& defaultChoice,
                            const QString& tip, int tab);

  void loadRig();
  void fillForm();
  void addChannelRow(const nlohmann::ordered_json& channel);
  void addSensorRow(const nlohmann::ordered_json& sensor);
  QComboBox* cellCombo(QTableWidget* table, int row, int column, const QStringList& choices,
                       const QString& defaultChoice, const nlohmann::ordered_json& value);
  void refreshSensorChoices();
  /// The document the form describes; numbers that do not parse go in as their text, each with
  /// a problem in `problems`.
  nlohmann::ordered_json build(std::vector<Problem>& problems) const;
  /// What daq::parseRigFile says of `doc`, if anything.
  std::optional<Problem> parserProblem(const nlohmann::ordered_json& doc) const;
  void validate();
  void showProblems();
  void markCell(QTableWidget* table, int row, int column, const QString& message);
  void updateCalibrationStatus();
  void updateLimitsShown();
  void showRigMessage(const QString& text, bool error);
  /// The widget (field, or table + cell) a key path names; false if the form has none.
  bool placeProblem(const Problem& problem);

  QString rigPath_;
  nlohmann::ordered_json loaded_;  ///< the file as last loaded or saved
  bool loadedOk_ = false;          ///< the file could be read as JSON
  QString loadError_;              ///< why not
  /// The file's array elements and sections behind the rows, so keys the form does not model
  /// survive (and are reported by the parser).
  std::vector<nlohmann::ordered_json> channelRows_, sensorRows_;
  std::map<QString, Field> fields_;
  std::vector<Problem> problems_;
  bool filling_ = true;  ///< no validation while the form is made, filled or marked

  QLineEdit* rigPathEdit_ = nullptr;
  QTabWidget* tabs_ = nullptr;
  QTableWidget* channels_ = nullptr;
  QTableWidget* sensors_ = nullptr;
  QTableWidget* limits_ = nullptr;
  QLabel* channelsError_ = nullptr;
  QLabel* sensorsError_ = nullptr;
  QLabel* limitsError_ = nullptr;
  QPlainTextEdit* simSection_ = nullptr;
  QLabel* rigError_ = nullptr;
  QPushButton* save_ = nullptr;
  QPushButton* revert_ = nullptr;
  QLabel* rigMessage_ = nullptr;
  QComboBox* displayUnits_ = nullptr;
  QLineEdit* databasePath_ = nullptr;
  QPushButton* chooseDatabase_ = nullptr;
  QLabel* databaseMessage_ = nullptr;
};

}  // namespace ats::gui
