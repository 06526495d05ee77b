// `ats-gui`: the Qt application of ATS Control and its composition root (ARCHITECTURE.md §3): it
// reads the rig and setup files, chooses the hardware once, puts the shot controller on its own
// thread, and shows the main window.

#include <cstdlib>
#include <filesystem>
#include <optional>

#include <QApplication>
#include <QCommandLineParser>
#include <QElapsedTimer>
#include <QMessageBox>
#include <QThread>
#include <QTimer>

#include "cli/backend_factory.h"
#include "db/database.h"
#include "gui/main_window.h"
#include "gui/screenshot_tour.h"
#include "gui/shot_worker.h"
#include "model/error.h"
#include "model/log.h"
#include "rig/shot_setup.h"

int main(int argc, char** argv) {
  QElapsedTimer sinceStart;
  sinceStart.start();
  QApplication app(argc, argv);
  QApplication::setApplicationName("ATS Control");
  QApplication::setOrganizationName("ats-control");
  QApplication::setApplicationVersion(ATS_VERSION);

  QCommandLineParser parser;
  parser.setApplicationDescription("ATS Control: air bag test rig control, data and model");
  parser.addHelpOption();
  parser.addVersionOption();
  const QCommandLineOption rigOption("rig", "Rig file (default: the simulated rig).", "RIG",
                                     ATS_DEFAULT_RIG_FILE);
  const QCommandLineOption setupOption("setup", "Setup file the shot screen starts with.", "SETUP",
                                       ATS_DEFAULT_SETUP_FILE);
  const QCommandLineOption dbOption(
      "db",
      "Database (default: $ATS_DB, else the one chosen in Settings, else $XDG_DATA_HOME/ats).",
      "FILE");
  const QCommandLineOption paceOption("pace", "Simulated rig only: realtime (default) or fast.",
                                      "PACE");
  const QCommandLineOption screenshotsOption(
      "screenshots", "Fire a standoff series, save each screen as PNG into DIR, and quit.", "DIR");
  parser.addOptions({rigOption, setupOption, dbOption, paceOption, screenshotsOption});
  parser.process(app);

  try {
    ats::gui::registerShotTypes();
    ats::daq::RigFile rig = ats::daq::loadRigFile(parser.value(rigOption).toStdString());
    if (parser.isSet(paceOption)) {
      if (rig.backend != ats::daq::BackendKind::Sim)
        throw ats::InputError("--pace", "only the simulated rig has a pace",
                              "leave --pace out for real hardware");
      rig.sim["pace"] = parser.value(paceOption).toStdString();
    }
    ats::rig::ShotSetup setup = ats::gui::MainWindow::initialSetup(
        parser.isSet(setupOption), parser.value(setupOption).toStdString());
    if (setup.operatorName.empty())
      setup.operatorName = ats::rig::loginName();
    const std::string dbPath = ats::gui::MainWindow::databasePath(
        parser.isSet(dbOption) ? std::optional(parser.value(dbOption).toStdString())
                               : std::nullopt);
    ats::cli::Hardware hardware = ats::cli::makeHardware(rig);
    ats::rig::ControllerOptions options;
    options.databasePath = dbPath;
    options.reportDirectory = (std::filesystem::path(dbPath).parent_path() / "reports").string();
    options.prepareRig = hardware.prepareRig;

    QThread thread;
    thread.setObjectName("shot");
    auto* worker = new ats::gui::ShotWorker(*hardware.backend, rig, options);
    worker->moveToThread(&thread);
    QObject::connect(&thread, &QThread::started, worker, &ats::gui::ShotWorker::start);
    thread.start();

    ats::gui::MainWindow window(*worker, rig, setup, dbPath);
    window.show();
    QTimer::singleShot(0, &window, [&sinceStart] {
      ats::log::get("gui")->info("window ready {} ms after start", sinceStart.elapsed());
    });
    ats::gui::ScreenshotTour tour(window, parser.value(screenshotsOption), ATS_TANK_CURVE_FILE);
    if (parser.isSet(screenshotsOption))
      tour.start();
    const int code = QApplication::exec();

    QMetaObject::invokeMethod(worker, &ats::gui::ShotWorker::stop, Qt::BlockingQueuedConnection);
    thread.quit();
    thread.wait();
    delete worker;
    return code;
  } catch (const ats::Error& e) {
    QMessageBox::critical(
        nullptr, "ATS Control",
        QString::fromStdString(e.what()) + "\n\nWhat to do: " + QString::fromStdString(e.hint()));
    return 2;
  }
}
