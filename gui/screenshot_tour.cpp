#include "gui/screenshot_tour.h"

#include <QAbstractItemView>
#include <QApplication>
#include <QDir>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QTabWidget>
#include <QTableWidget>
#include <QTimer>

#include "gui/main_window.h"
#include "gui/model_bench.h"
#include "gui/runs_browser.h"
#include "gui/settings_page.h"
#include "gui/shot_screen.h"
#include "gui/tank_page.h"

namespace ats::gui {
namespace {

constexpr int kStepMs = 50;
constexpr int kMaxWaits = 1200;  // 60 s for any one step
/// The standoff series the tour fires, in inches (issue 7: "a standoff series overlaid").
constexpr double kStandoffsIn[] = {0.0, 2.0, 4.0};

}  // namespace

ScreenshotTour::ScreenshotTour(MainWindow& window, QString directory, QString tankCurve,
                               QObject* parent)
    : QObject(parent),
      window_(window),
      directory_(std::move(directory)),
      tankCurve_(std::move(tankCurve)) {}

void ScreenshotTour::start() {
  QDir().mkpath(directory_);
  QTimer::singleShot(kStepMs, this, &ScreenshotTour::step);
}

bool ScreenshotTour::clickIn(QWidget* screen, const char* button) {
  auto* target = screen->findChild<QPushButton*>(button);
  if (target == nullptr) {
    fail(QString("no button \"%1\" on %2").arg(button, screen->metaObject()->className()));
    return false;
  }
  target->click();
  return true;
}

bool ScreenshotTour::save(const QString& name) {
  const QString path = QDir(directory_).filePath(name);
  if (!window_.grab().save(path)) {
    fail("cannot write " + path);
    return false;
  }
  return true;
}

void ScreenshotTour::fail(const QString& why) {
  qCritical("screenshot tour: %s", qPrintable(why));
  QApplication::exit(1);
}

void ScreenshotTour::step() {
  const int previous = stage_;
  ShotScreen* shot = window_.shotScreen();
  const auto button = [&](const char* name) { return shot->findChild<QPushButton*>(name); };
  const auto banner = [&] {
    const auto* label = shot->findChild<QLabel*>("banner");
    return label ? label->text() : QString();
  };
  const auto waitFor = [&](const QString& word) {
    if (banner().contains(word, Qt::CaseInsensitive))
      return true;
    if (++waited_ > kMaxWaits)
      fail("the shot screen never showed " + word + " (it shows: " + banner() + ")");
    return false;
  };
  switch (stage_) {
    case 0:  // the setup, then check
      window_.tabs()->setCurrentWidget(shot);
      if (auto* standoff = shot->findChild<QLineEdit*>("standoff"))
        standoff->setText(QString::number(kStandoffsIn[shots_]));
      if (shots_ == 0 && !save("shot-setup.png"))
        return;
      button("check")->click();
      stage_ = 1;
      break;
    case 1:  // the checklist
      if (!waitFor("Ready"))
        break;
      if (shots_ == 0 && !save("shot-checklist.png"))
        return;
      button("arm")->click();
      stage_ = 2;
      break;
    case 2:
      if (!waitFor("ARMED"))
        break;
      if (shots_ == 0 && !save("shot-armed.png"))
        return;
      button("fire")->click();
      stage_ = 3;
      break;
    case 3:  // the result
      if (!waitFor("Done"))
        break;
      if (shots_ == 0 && !save("shot-result.png"))
        return;
      ++shots_;
      stage_ = shots_ < static_cast<int>(std::size(kStandoffsIn)) ? 0 : 4;
      break;
    case 4: {  // the runs browser with the series overlaid
      RunsBrowser* runs = window_.runsBrowser();
      window_.tabs()->setCurrentWidget(runs);
      runs->refresh();
      if (auto* table = runs->findChild<QAbstractItemView*>("runsTable")) {
        table->selectAll();
        if (auto* overlay = runs->findChild<QPushButton*>("overlay"))
          overlay->click();
      }
      stage_ = 5;
      break;
    }
    case 5:  // the series fitted in the model bench
      if (!save("runs-overlay.png"))
        return;
      if (!clickIn(window_.runsBrowser(), "fit") || !clickIn(window_.modelBench(), "fit"))
        return;
      stage_ = 6;
      break;
    case 6: {
      const auto* fitted = window_.modelBench()->findChild<QTableWidget*>("fitTable");
      if (fitted == nullptr || fitted->rowCount() == 0) {
        if (++waited_ > kMaxWaits)
          fail("the model bench never showed the fit");
        break;
      }
      if (!save("model-fit.png"))
        return;
      if (auto* pages = window_.modelBench()->findChild<QTabWidget*>("benchPages"))
        pages->setCurrentIndex(0);
      if (!clickIn(window_.modelBench(), "run"))
        return;
      stage_ = 7;
      break;
    }
    case 7:
      if (!save("model-bench.png"))
        return;
      window_.tabs()->setCurrentWidget(window_.tankPage());
      window_.tankPage()->analyseFile(tankCurve_);
      stage_ = 8;
      break;
    case 8:
      if (!save("tank-test.png"))
        return;
      window_.tabs()->setCurrentWidget(window_.settingsPage());
      stage_ = 9;
      break;
    case 9:
      if (!save("settings.png"))
        return;
      QApplication::exit(0);
      return;
    default:
      return;
  }
  if (stage_ != previous)
    waited_ = 0;
  QTimer::singleShot(kStepMs, this, &ScreenshotTour::step);
}

}  // namespace ats::gui
