#pragma once

#include <atomic>
#include <string>
#include <vector>

#include <QFuture>
#include <QWidget>

class QComboBox;
class QLabel;
class QLineEdit;
class QPlainTextEdit;
class QProgressBar;
class QPushButton;
class QSpinBox;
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
/// and Cancel, the peak velocity and peak P2 plotted against it. Object names: `casePath`,
/// `load`, `caseText` (QPlainTextEdit), `run`, `message`, `sweepKey`, `sweepFrom`, `sweepTo`,
/// `sweepPoints`, `sweep`, `cancel`, `progress` (QProgressBar), plots `curvesPlot`,
/// `energyPlot`, `sweepPlot`, table `summary`.
class ModelBench : public QWidget {
  Q_OBJECT
 public:
  /// Starts with the case at `casePath` (e.g. config/bag_a_ats.case.json).
  explicit ModelBench(const std::string& casePath, QWidget* parent = nullptr);
  ~ModelBench() override;

 private slots:
  void loadCase();
  void runCase();
  void startSweep();
  void cancelSweep();
  void validateText();

 private:
  void showMessage(const QString& text, bool error);
  void onSweepPoint(int index, double value, double peakVelocityMS);
  void onSweepDone(const QString& error);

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
  QTableWidget* summary_ = nullptr;

  std::string baseDirectory_;  ///< the loaded case file's directory, for relative paths
  bool textValid_ = false;
  bool sweeping_ = false;
  int sweepTotal_ = 0;
  int sweepDone_ = 0;
  std::vector<double> sweepX_, sweepVelocityFtS_;
  std::atomic<bool> cancelRequested_{false};
  QFuture<void> worker_;
};

}  // namespace ats::gui
