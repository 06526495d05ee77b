#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <QFuture>
#include <QString>
#include <QWidget>

#include "model/simulation.h"

class QCheckBox;
class QComboBox;
class QLabel;
class QLineEdit;
class QPlainTextEdit;
class QProgressBar;
class QPushButton;
class QSpinBox;
class QTabWidget;
class QTableWidget;
class QwtPlot;
class QwtPlotBarChart;

namespace ats::gui {

class Plot;

/// The model bench (issue 7 §3): a case file loaded and edited (its JSON, validated by
/// model::parseCase with the key named in any error), run, its curves (P_R, P_bag, target
/// velocity) and energy partition (released, bag internal, bag expansion, vent, target
/// kinetic) shown; one parameter swept (any numeric case key, e.g. target.standoff_m 0–0.254 m
/// or inflator.temperature_K 500–1500 K) over N points on a worker thread with a progress bar
/// and Cancel, the peak velocity and the peak bag pressure P2 plotted against it; and model
/// parameters fitted to stored runs (analysis::fitShots) from the case in the editor, with the
/// ratings before and after, the measured and model velocities overlaid, and the fitted values
/// written back into the case on request (only into the case text the fit started from).
///
/// Object names: `casePath`, `load`, `caseText` (QPlainTextEdit), `run`, `message`, `sweepKey`,
/// `sweepFrom`, `sweepTo`, `sweepPoints`, `sweep`, `cancel`, `progress` (QProgressBar), plots
/// `curvesPlot`, `energyPlot`, `sweepPlot` (peak velocity), `sweepPressurePlot` (peak P2), table
/// `summary`; the fit: `fitDatabase`, `fitRuns` (QLineEdit, "3, 4, 5"), `fitParam_<name>`
/// (QCheckBox, name as fitParametersFrom accepts: xi, theta, a0, cd, leak, x0), `fit`,
/// `fitCancel`, `fitApply`, `fitProgress` (QPlainTextEdit, one line per iteration),
/// `fitMessage`, `fitTable`, `fitPlot`; the tab widget `benchPages` (run and sweep, fit).
///
/// Numbers are shown in DisplayUnits (pressures gauge) and redrawn when they change; swept
/// values and fitted parameters stay in SI with the case key's unit, as the case file has them.
class ModelBench : public QWidget {
  Q_OBJECT
 public:
  /// Starts with the case at `casePath` (e.g. config/bag_a_ats.case.json).
  explicit ModelBench(const std::string& casePath, QWidget* parent = nullptr);
  ~ModelBench() override;

  /// The runs the next fit uses: `runs` (ids) of the database at `databasePath`, shown in
  /// `fitDatabase` and `fitRuns` (where the user may still edit them). For the runs browser's
  /// selection.
  void setFitRuns(const std::string& databasePath, const std::vector<std::int64_t>& runs);

 private slots:
  void loadCase();
  void runCase();
  void startSweep();
  void cancelSweep();
  void validateText();
  void startFit();
  void cancelFit();
  void applyFit();
  void redraw();

 private:
  struct FitOutcome;  ///< a finished fit and its curves (model_bench.cpp)

  QWidget* makeFitPage();
  void showMessage(const QString& text, bool error);
  void showFitMessage(const QString& text, bool error);
  void showRun();
  void showSweep();
  void showFit();
  void onSweepPoint(double value, double peakVelocityMS, double peakBagPressureGaugePa);
  void onSweepDone(const QString& error);
  void onFitDone(const std::shared_ptr<const FitOutcome>& outcome, const QString& error,
                 bool cancelled);
  void updateButtons();

  QLineEdit* casePath_ = nullptr;
  QPushButton* load_ = nullptr;
  QPlainTextEdit* caseText_ = nullptr;
  QPushButton* run_ = nullptr;
  QLabel* message_ = nullptr;
  QComboBox* sweepKey_ = nullptr;
  QLineEdit* sweepFrom_ = nullptr;
  QLineEdit* sweepTo_ = nullptr;
  QSpinBox* sweepPoints_ = nullptr;
  QPushButton* sweep_ = nullptr;
  QPushButton* cancel_ = nullptr;
  QProgressBar* progress_ = nullptr;
  Plot* curvesPlot_ = nullptr;
  QwtPlot* energyPlot_ = nullptr;
  QwtPlotBarChart* energyBars_ = nullptr;
  Plot* sweepPlot_ = nullptr;
  Plot* sweepPressurePlot_ = nullptr;
  QTableWidget* summary_ = nullptr;

  QLineEdit* fitDatabase_ = nullptr;
  QLineEdit* fitRuns_ = nullptr;
  QTabWidget* pages_ = nullptr;  ///< "Run and sweep", "Fit to runs"
  QWidget* fitPage_ = nullptr;
  std::map<std::string, QCheckBox*> fitParams_;  ///< by short name
  QPushButton* fit_ = nullptr;
  QPushButton* fitCancel_ = nullptr;
  QPushButton* fitApply_ = nullptr;
  QPlainTextEdit* fitProgress_ = nullptr;
  QLabel* fitMessage_ = nullptr;
  QTableWidget* fitTable_ = nullptr;
  Plot* fitPlot_ = nullptr;

  std::string baseDirectory_;  ///< the loaded case file's directory, for relative paths
  bool textValid_ = false;

  /// The last run, SI, redrawn in the display units.
  struct RunShown {
    model::Case deployment;
    model::SimulationResult result;
  };
  std::optional<RunShown> lastRun_;

  bool sweeping_ = false;
  int sweepTotal_ = 0;
  std::string sweepKeyName_;
  std::vector<double> sweepX_, sweepVelocityMS_, sweepBagPressurePa_;  ///< SI
  std::atomic<bool> cancelRequested_{false};
  QFuture<void> worker_;

  bool fitting_ = false;
  /// The last finished fit (kept when one is cancelled; dropped when a case is loaded). Apply
  /// writes it only into the case text it started from.
  std::shared_ptr<const FitOutcome> fitOutcome_;
  QString fitAppliedText_;  ///< the case text Apply wrote with fitOutcome_, "" before Apply
  std::atomic<bool> fitCancelRequested_{false};
  QFuture<void> fitWorker_;
};

}  // namespace ats::gui
