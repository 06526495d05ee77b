#pragma once

#include <optional>

#include <QWidget>
#include <nlohmann/json.hpp>

#include "daq/rig_file.h"
#include "gui/shot_worker.h"
#include "rig/shot_setup.h"

class QLabel;
class QLineEdit;
class QPushButton;
class QTableWidget;

namespace ats::gui {

class Plot;
class ResultView;
class SetupForm;

/// The technician's screen (issue 7 §1): the setup form in lab units with SI beside, validated
/// as typed (each field shows its own message); the model's predicted peak velocity and P2 for
/// the setup; the checklist with each item's value and state; a large state banner; Check, Arm,
/// Fire and Abort (Esc), where Fire is enabled only while armed and Abort in every state; live
/// P1, P2 and acceleration while acquiring; then the result: P1/P2 and velocity with the model,
/// acceleration, the metrics, the ISO 18571 ratings, events and counters (non-zero anomalies
/// highlighted).
///
/// Widgets carry object names for tests and screenshots: fields `operator`, `bagId`, `bagCase`,
/// `targetName`, `targetMass`, `standoff`, `pressure`, `orifice`, `diaphragm`, `vents`,
/// `notes`, each with a message label `<field>Error`; buttons `check`, `acknowledge`, `arm`,
/// `fire`, `abort`, `reset`; `banner`; `predictedVelocity`, `predictedP2`; tables `checklist`,
/// `metrics`, `events`, `counters`; label `score`; plots `pressurePlot`, `accelerationPlot`,
/// `velocityPlot`.
class ShotScreen : public QWidget {
  Q_OBJECT
 public:
  /// `worker` lives on its own thread; the screen talks to it through queued calls only.
  ShotScreen(ShotWorker& worker, const daq::RigFile& rig, const rig::ShotSetup& initial,
             QWidget* parent = nullptr);

  /// The setup the form describes (lab units converted to SI).
  rig::ShotSetup setupFromForm() const;

 signals:
  /// A run was stored (the runs browser refreshes).
  void runStored(qint64 runId);

 private:
  void buildButtons(QWidget* parent);
  /// Sends a command to the worker's thread; the buttons wait for its answer.
  template <typename F>
  void send(F&& command);
  void check();
  void acknowledge();
  void arm();
  void fire();
  void abort();
  void onStateChanged(rig::ShotState state);
  void onChecklist(const rig::Checklist& checklist);
  void onRefused(const QString& reason);
  void onShotEnded(const ShotResult& result);
  void showChecklist();
  void updateControls();
  void updateBanner();
  /// The form still describes the setup the checklist was run for.
  bool setupIsChecked() const;

  ShotWorker& worker_;
  daq::RigFile rig_;
  SetupForm* form_ = nullptr;
  ResultView* result_ = nullptr;
  QLabel* banner_ = nullptr;
  QLabel* commandMessage_ = nullptr;
  QLabel* checklistHint_ = nullptr;
  QTableWidget* checklist_ = nullptr;
  QPushButton* check_ = nullptr;
  QPushButton* acknowledge_ = nullptr;
  QPushButton* arm_ = nullptr;
  QPushButton* disarm_ = nullptr;
  QPushButton* fire_ = nullptr;
  QPushButton* abort_ = nullptr;
  QPushButton* reset_ = nullptr;

  rig::ShotState state_ = rig::ShotState::Idle;
  bool pending_ = false;  ///< a command was sent and the worker has not answered yet
  std::optional<rig::Checklist> checklistData_;
  nlohmann::json checkedSetup_;  ///< setupJson of the setup the last check was sent with
  std::optional<ShotResult> lastResult_;
};

}  // namespace ats::gui
