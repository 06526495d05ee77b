#pragma once

#include <string>

#include <QMainWindow>

#include "daq/rig_file.h"
#include "gui/shot_worker.h"
#include "rig/shot_setup.h"

class QTabWidget;

namespace ats::gui {

class LogPanel;
class RunsBrowser;
class ShotScreen;

/// The application window: the technician's shot screen and the engineer's runs browser as
/// tabs (Ctrl+1, Ctrl+2), the log panel as a dock, window layout and last tab remembered
/// (QSettings). Closing it aborts a shot that runs.
class MainWindow : public QMainWindow {
  Q_OBJECT
 public:
  MainWindow(ShotWorker& worker, const daq::RigFile& rig, const rig::ShotSetup& setup,
             const std::string& databasePath, QWidget* parent = nullptr);

  ShotScreen* shotScreen() const { return shot_; }
  RunsBrowser* runsBrowser() const { return runs_; }
  QTabWidget* tabs() const { return tabs_; }

 protected:
  void closeEvent(QCloseEvent* event) override;

 private:
  void restoreLayout();

  ShotWorker& worker_;
  QTabWidget* tabs_ = nullptr;
  ShotScreen* shot_ = nullptr;
  RunsBrowser* runs_ = nullptr;
  LogPanel* log_ = nullptr;
};

}  // namespace ats::gui
