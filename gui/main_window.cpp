#include "gui/main_window.h"

#include <QCloseEvent>
#include <QDockWidget>
#include <QKeySequence>
#include <QSettings>
#include <QShortcut>
#include <QTabWidget>

#include "db/database.h"
#include "gui/display_units.h"
#include "gui/log_panel.h"
#include "gui/model_bench.h"
#include "gui/runs_browser.h"
#include "gui/settings_page.h"
#include "gui/shot_screen.h"
#include "gui/tank_page.h"
#include "model/log.h"

namespace ats::gui {

MainWindow::MainWindow(ShotWorker& worker, const daq::RigFile& rig, const rig::ShotSetup& setup,
                       const std::string& databasePath, QWidget* parent)
    : QMainWindow(parent), worker_(worker) {
  askUnsavedSettings = [this](const QString& question) {
    return QMessageBox::question(this, "Unsaved rig file", question,
                                 QMessageBox::Save | QMessageBox::Discard | QMessageBox::Cancel,
                                 QMessageBox::Save);
  };
  setWindowTitle("ATS Control — " + QString::fromStdString(rig.name));
  // Before the screens are made, so that they start in the units (no conversion at start).
  DisplayUnits::instance().setSystem(systemFromKey(QSettings().value("display/units").toString()));
  tabs_ = new QTabWidget(this);
  tabs_->setObjectName("tabs");
  shot_ = new ShotScreen(worker, rig, setup, tabs_);
  runs_ = new RunsBrowser(databasePath, tabs_);
  bench_ = new ModelBench(setup.bagCasePath, tabs_);
  tank_ = new TankPage(tabs_);
  settings_ = new SettingsPage(QString::fromStdString(rig.path),
                               QString::fromStdString(databasePath), tabs_);
  tabs_->addTab(shot_, "&Shot");
  tabs_->addTab(runs_, "&Runs");
  tabs_->addTab(bench_, "&Model");
  tabs_->addTab(tank_, "&Tank test");
  tabs_->addTab(settings_, "Se&ttings");
  setCentralWidget(tabs_);
  connect(shot_, &ShotScreen::runStored, runs_, &RunsBrowser::refresh);
  bench_->setFitRuns(databasePath, {});
  connect(runs_, &RunsBrowser::fitRequested, this,
          [this, databasePath](const std::vector<std::int64_t>& runs) {
            bench_->setFitRuns(databasePath, runs);
            tabs_->setCurrentWidget(bench_);
          });
  rememberSettings();

  log_ = new LogPanel(this);
  auto* dock = new QDockWidget("Log", this);
  dock->setObjectName("logDock");
  dock->setWidget(log_);
  addDockWidget(Qt::BottomDockWidgetArea, dock);
  resizeDocks({dock}, {110}, Qt::Vertical);  // the screens keep the height

  for (int i = 0; i < tabs_->count(); ++i) {
    auto* shortcut = new QShortcut(QKeySequence(Qt::CTRL + Qt::Key_1 + i), this);
    connect(shortcut, &QShortcut::activated, this, [this, i] { tabs_->setCurrentIndex(i); });
  }
  auto* quit = new QShortcut(QKeySequence::Quit, this);
  connect(quit, &QShortcut::activated, this, &QWidget::close);
  restoreLayout();
}

rig::ShotSetup MainWindow::initialSetup(bool given, const std::string& path) {
  const QString remembered = QSettings().value("shot/lastSetup").toString();
  if (!given && !remembered.isEmpty()) {
    try {
      return rig::parseSetup(nlohmann::json::parse(remembered.toStdString()),
                             "the last session's setup", "");
    } catch (const std::exception& e) {
      log::get("gui")->warn("the last session's setup was not used: {}", e.what());
    }
  }
  return rig::loadSetupFile(path);
}

std::string MainWindow::databasePath(const std::optional<std::string>& given) {
  if (given)
    return *given;
  if (qEnvironmentVariableIsEmpty("ATS_DB")) {
    const QString chosen = QSettings().value("database/path").toString();
    if (!chosen.isEmpty())
      return chosen.toStdString();
  }
  return db::Database::defaultPath();
}

/// The display units and the database chosen in the settings are kept for the next session.
void MainWindow::rememberSettings() {
  DisplayUnits& units = DisplayUnits::instance();
  connect(&units, &DisplayUnits::changed, this, [] {
    QSettings().setValue("display/units", systemKey(DisplayUnits::instance().system()));
  });
  connect(settings_, &SettingsPage::databaseChosen, this, [](const QString& path) {
    QSettings().setValue("database/path", path);
    if (!qEnvironmentVariableIsEmpty("ATS_DB")) {
      log::get("gui")->warn(
          "database {} chosen, but $ATS_DB ({}) overrides it: unset ATS_DB "
          "to use the choice from the next start",
          path.toStdString(), qEnvironmentVariable("ATS_DB").toStdString());
      return;
    }
    log::get("gui")->info("database {} chosen: used from the next start", path.toStdString());
  });
}

void MainWindow::restoreLayout() {
  QSettings settings;
  if (!restoreGeometry(settings.value("window/geometry").toByteArray()))
    resize(1280, 800);  // fits a 1366 × 768 laptop screen with the task bar
  restoreState(settings.value("window/state").toByteArray());
  tabs_->setCurrentIndex(settings.value("window/tab", 0).toInt());
}

void MainWindow::closeEvent(QCloseEvent* event) {
  if (settings_->hasUnsavedChanges()) {
    const QMessageBox::StandardButton answer = askUnsavedSettings(
        "The rig file " + settings_->rigPath() + " has unsaved changes. Save them?");
    if (answer == QMessageBox::Cancel || (answer == QMessageBox::Save && !settings_->saveRig())) {
      tabs_->setCurrentWidget(settings_);
      event->ignore();
      return;
    }
  }
  worker_.requestAbort();
  QSettings settings;
  settings.setValue("window/geometry", saveGeometry());
  settings.setValue("window/state", saveState());
  settings.setValue("window/tab", tabs_->currentIndex());
  // The setup as last entered, for the next session (gui/main.cpp reads it back).
  settings.setValue("shot/lastSetup",
                    QString::fromStdString(rig::setupJson(shot_->setupFromForm()).dump()));
  event->accept();
}

}  // namespace ats::gui
