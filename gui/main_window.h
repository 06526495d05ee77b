#pragma once

#include <functional>
#include <optional>
#include <string>

#include <QMainWindow>
#include <QMessageBox>

#include "daq/rig_file.h"
#include "gui/shot_worker.h"
#include "rig/shot_setup.h"

class QTabWidget;

namespace ats::gui {

class LogPanel;
class ModelBench;
class RunsBrowser;
class SettingsPage;
class ShotScreen;
class TankPage;

/// The application window: the technician's shot screen, the engineer's runs browser, the
/// model bench, the tank test and the settings as tabs (Ctrl+1 … Ctrl+5), the log panel as a
/// dock; window layout, last tab and the display units remembered (QSettings). "Fit model…" in
/// the runs browser hands its selection to the model bench. Closing it asks about unsaved rig
/// file edits, then aborts a shot that runs.
class MainWindow : public QMainWindow {
  Q_OBJECT
 public:
  MainWindow(ShotWorker& worker, const daq::RigFile& rig, const rig::ShotSetup& setup,
             const std::string& databasePath, QWidget* parent = nullptr);

  /// The setup the shot screen starts with: the file given with --setup (`given`), else the one
  /// the last session closed with (QSettings), else the file at `path` (the shipped default). A
  /// remembered setup that no longer reads (a case file moved) is dropped with a warning.
  static rig::ShotSetup initialSetup(bool given, const std::string& path);
  /// The database to use: `given` (--db) when set, else $ATS_DB, else the one chosen in the
  /// settings (QSettings `database/path`), else db::Database::defaultPath().
  static std::string databasePath(const std::optional<std::string>& given);

  /// Asks what to do with unsaved rig file edits on close: Save, Discard or Cancel. Default: a
  /// QMessageBox. Replaceable (tests).
  std::function<QMessageBox::StandardButton(const QString& question)> askUnsavedSettings;

  ShotScreen* shotScreen() const { return shot_; }
  RunsBrowser* runsBrowser() const { return runs_; }
  ModelBench* modelBench() const { return bench_; }
  TankPage* tankPage() const { return tank_; }
  SettingsPage* settingsPage() const { return settings_; }
  QTabWidget* tabs() const { return tabs_; }

 protected:
  void closeEvent(QCloseEvent* event) override;

 private:
  void restoreLayout();
  void rememberSettings();

  ShotWorker& worker_;
  QTabWidget* tabs_ = nullptr;
  ShotScreen* shot_ = nullptr;
  RunsBrowser* runs_ = nullptr;
  ModelBench* bench_ = nullptr;
  TankPage* tank_ = nullptr;
  SettingsPage* settings_ = nullptr;
  LogPanel* log_ = nullptr;
};

}  // namespace ats::gui
