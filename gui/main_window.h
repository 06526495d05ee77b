#pragma once

#include <string>

#include <QMainWindow>

#include "daq/rig_file.h"
#include "gui/shot_worker.h"
#include "rig/shot_setup.h"

class QTabWidget;

namespace ats::gui {

class LogPanel;
class ModelBench;
class RunsBrowser;
class ShotScreen;
class TankPage;

/// The application window: the technician's shot screen, the engineer's runs browser, the
/// model bench and the tank test as tabs (Ctrl+1 … Ctrl+4), the log panel as a dock, window layout
/// and last tab remembered (QSettings). Closing it aborts a shot that runs.
class MainWindow : public QMainWindow {
  Q_OBJECT
 public:
  MainWindow(ShotWorker& worker, const daq::RigFile& rig, const rig::ShotSetup& setup,
             const std::string& databasePath, QWidget* parent = nullptr);

  /// The setup the shot screen starts with: the file given with --setup (`given`), else the one
  /// the last session closed with (QSettings), else the file at `path` (the shipped default). A
  /// remembered setup that no longer reads (a case file moved) is dropped with a warning.
  static rig::ShotSetup initialSetup(bool given, const std::string& path);

  ShotScreen* shotScreen() const { return shot_; }
  RunsBrowser* runsBrowser() const { return runs_; }
  ModelBench* modelBench() const { return bench_; }
  TankPage* tankPage() const { return tank_; }
  QTabWidget* tabs() const { return tabs_; }

 protected:
  void closeEvent(QCloseEvent* event) override;

 private:
  void restoreLayout();

  ShotWorker& worker_;
  QTabWidget* tabs_ = nullptr;
  ShotScreen* shot_ = nullptr;
  RunsBrowser* runs_ = nullptr;
  ModelBench* bench_ = nullptr;
  TankPage* tank_ = nullptr;
  LogPanel* log_ = nullptr;
};

}  // namespace ats::gui
