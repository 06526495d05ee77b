#pragma once

#include <QObject>
#include <QString>

class QWidget;

namespace ats::gui {

class MainWindow;

/// Walks the window through its screens and saves each as a PNG (scripts/screenshots, for the
/// README): the shot screen with its setup, the checklist, the result of a shot; the runs
/// browser with the runs overlaid; the model fitted to them and the bench after a run; the tank
/// test of the shipped curve; the settings. Drives the widgets by their object names, as a user
/// would, then quits the application with 0 (or 1, saying which step did not happen).
class ScreenshotTour : public QObject {
  Q_OBJECT
 public:
  /// `tankCurve`: the tank-test CSV the tank page shows (the shipped synthetic curve).
  ScreenshotTour(MainWindow& window, QString directory, QString tankCurve,
                 QObject* parent = nullptr);
  /// Starts the tour from the event loop.
  void start();

 private:
  void step();
  bool save(const QString& name);
  /// Clicks `button` (an object name) on `screen`; a missing one fails the tour.
  bool clickIn(QWidget* screen, const char* button);
  void fail(const QString& why);

  MainWindow& window_;
  QString directory_;
  QString tankCurve_;
  int stage_ = 0;
  int waited_ = 0;
  int shots_ = 0;
};

}  // namespace ats::gui
