#pragma once

#include <optional>

#include <QWidget>

#include "model/tank_test.h"

class QLabel;
class QLineEdit;
class QPushButton;

namespace ats::gui {

class Plot;

/// Tank test and calibration (issue 7 §4): load a tank-pressure CSV, enter the tank volume (and
/// optionally the inflator's mass loss and the ATS reservoir volume), and see the inflator's
/// energy, mass flow and temperature over time and the energy-equivalent reservoir pressure
/// (paper Eqs 1–7, model/tank_test.h). Object names for tests: `csvPath`, `browse`,
/// `tankVolume` (L), `massLoss` (g, optional), `reservoirVolume` (L), `analyse`, `message`,
/// labels `energy`, `mass`, `temperature`, `equivalentPressure`, plots `risePlot`,
/// `energyPlot`, `massFlowPlot`, `temperaturePlot`.
class TankPage : public QWidget {
  Q_OBJECT
 public:
  explicit TankPage(QWidget* parent = nullptr);
  /// Loads and analyses `path` with the values in the form (what `analyse` does).
  void analyseFile(const QString& path);

 private:
  void browse();
  void clearResult();
  void showError(const QString& text);
  /// The result's values and curves, in the display units.
  void showResult(const model::TankTestResult& result);

  QLineEdit* csvPath_ = nullptr;
  QPushButton* browse_ = nullptr;
  QLineEdit* tankVolume_ = nullptr;
  QLineEdit* massLoss_ = nullptr;
  QLineEdit* reservoirVolume_ = nullptr;
  QPushButton* analyse_ = nullptr;
  QLabel* message_ = nullptr;
  QLabel* peakRise_ = nullptr;
  QLabel* energy_ = nullptr;
  QLabel* mass_ = nullptr;
  QLabel* temperature_ = nullptr;
  QLabel* equivalentPressure_ = nullptr;
  Plot* risePlot_ = nullptr;
  Plot* energyPlot_ = nullptr;
  Plot* massFlowPlot_ = nullptr;
  Plot* temperaturePlot_ = nullptr;
  std::optional<model::TankTestResult> shown_;  ///< the last analysis, none after an error
};

}  // namespace ats::gui
