#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <QString>
#include <QWidget>

#include "gui/shot_worker.h"

class QLabel;
class QPushButton;
class QTabWidget;
class QTableWidget;
class QTimer;

namespace ats::gui {

class Plot;

/// The shot screen's plots and result (issue 7 §1): live P1, P2 and acceleration while the
/// shot acquires (appended frame by frame, the whole shot kept, repainted at most 25 times a
/// second), then the result: P1/P2 with the model, acceleration, velocity with the model (time
/// from T0 in ms; values in the display units, DisplayUnits), the metrics, the ISO 18571 ratings,
/// the events and the counters, non-zero anomaly counters highlighted and named above the tables.
///
/// Object names: plots `pressurePlot`, `accelerationPlot`, `velocityPlot` (each with an
/// `<plot>Export` button); tables `metrics`, `events`, `counters`; labels `score`,
/// `resultStatus`, `anomalies`, `problems`; the tab widget `resultTabs`; the button `reportPdf`
/// (the printable report of the run shown, gui/run_report.h).
class ResultView : public QWidget {
  Q_OBJECT
 public:
  explicit ResultView(QWidget* parent = nullptr);

  /// Asks where to save the PDF report, from a suggested file name; empty cancels. Default:
  /// QFileDialog. Replaceable (tests).
  std::function<QString(const QString& suggested)> askReportPath;

  /// Empties plots and tables (a new check or shot begins).
  void clear();
  /// A new shot acquires: clears, then shows the live frames that follow.
  void startLive();
  void addLiveFrame(const LiveFrame& frame);
  /// Shows the end of a shot. Without a record (nothing acquired) only the status changes.
  void showResult(const ShotResult& result);
  /// The status line above the result (e.g. "aborted: nothing acquired").
  void setStatus(const QString& text);

  Plot* pressurePlot() const { return pressure_; }
  Plot* accelerationPlot() const { return acceleration_; }
  Plot* velocityPlot() const { return velocity_; }

 private:
  void replotLive();
  void saveReportPdf();
  void titleValueAxes();
  /// The display units changed: the live curves or the result shown again in the new ones.
  void redrawInNewUnits();
  void showCurves(const ShotResult& result);
  void showMetrics(const rig::ShotProducts& products);
  void showScore(const rig::ShotProducts& products);
  void showEvents(const db::RunRecord& record);
  void showCounters(const db::RunRecord& record);

  Plot* pressure_ = nullptr;
  Plot* acceleration_ = nullptr;
  Plot* velocity_ = nullptr;
  QLabel* status_ = nullptr;
  QPushButton* reportPdf_ = nullptr;
  QLabel* score_ = nullptr;
  QLabel* anomalies_ = nullptr;
  QLabel* problems_ = nullptr;
  QTabWidget* tabs_ = nullptr;
  QTableWidget* metrics_ = nullptr;
  QTableWidget* events_ = nullptr;
  QTableWidget* counters_ = nullptr;
  /// Repaint coalescing (ARCHITECTURE.md §5.8): frames append here and start this timer.
  QTimer* liveTimer_ = nullptr;
  std::vector<double> liveTimeMs_, liveP1Pa_, liveP2Pa_, liveAccelerationMS2_;  // SI
  std::optional<ShotResult> shownResult_;  ///< kept to redraw when the display units change
  bool live_ = false;
};

/// Fills `table` (counter, value) with `counters`, highlighting the non-zero anomalies
/// (rig::isAnomalyCounter, as the report does); returns
/// their names.
QStringList fillCountersTable(QTableWidget& table,
                              const std::map<std::string, std::int64_t>& counters);

/// "21.9 ft/s (6.68 m/s)" in the display units.
QString velocityText(double mPerS);
/// "12.3 ms".
QString millisecondsText(double s);

}  // namespace ats::gui
