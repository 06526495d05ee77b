#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <vector>

#include <QObject>
#include <QString>
#include <QTimer>

#include "daq/backend.h"
#include "daq/rig_file.h"
#include "db/run_record.h"
#include "rig/checklist.h"
#include "rig/shot_controller.h"
#include "rig/shot_products.h"
#include "rig/shot_setup.h"

namespace ats::gui {

/// What the live plots show of the acquisition since the last frame: time from the first scan
/// of the shot, P1 and P2 gauge (Pa), acceleration (m/s²), decimated to a few hundred points.
struct LiveFrame {
  std::vector<double> timeS, p1Pa, p2Pa, accelerationMS2;
  std::uint64_t scansRead = 0;
  std::uint64_t scansExpected = 0;
};

/// The end of a shot, as the result view needs it.
struct ShotResult {
  std::optional<db::RunRecord> record;
  rig::ShotProducts products;
  rig::ShotOutcome outcome = rig::ShotOutcome::None;
  QString reportPath, message, hint;
};

/// rig::ShotController on its own thread (ARCHITECTURE.md §3): the GUI thread calls the slots
/// through queued connections and gets the states, the checklist, live frames at most 25 times
/// a second and the result as signals. Abort does not wait for the worker's queue: requestAbort
/// is called from the GUI thread directly and carried out by the worker's next poll (≤ 10 ms).
class ShotWorker : public QObject {
  Q_OBJECT
 public:
  /// `backend` outlives the worker. Create it, then move it to its thread and call start().
  ShotWorker(daq::Backend& backend, daq::RigFile rig, rig::ControllerOptions options);
  ~ShotWorker() override;

  /// Thread-safe: the state as the banner shows it.
  rig::ShotState state() const { return state_.load(); }
  /// Thread-safe (Abort button, Esc, closing the window): carried out by the worker's next
  /// poll, without waiting for commands queued before it.
  void requestAbort() { abortRequested_.store(true); }
  const daq::RigFile& rig() const { return rig_; }

 public slots:
  void start();  ///< on the worker thread: creates the controller and the poll timer
  void setSetup(const ats::rig::ShotSetup& setup);
  void check();
  void acknowledgeWarnings(const QString& by);
  void arm();
  void disarm();
  void fire();
  void reset();
  void stop();  ///< aborts what runs and stops polling (before the thread quits)

 signals:
  void stateChanged(ats::rig::ShotState state);
  void commandRefused(const QString& reason);
  void checklistChanged(const ats::rig::Checklist& checklist);
  void liveFrame(const ats::gui::LiveFrame& frame);
  void shotEnded(const ats::gui::ShotResult& result);

 private:
  void poll();
  void abortIfRequested();
  void publishState(rig::ShotState next);
  void publishLiveView();
  void report(const rig::CommandResult& result);

  daq::Backend& backend_;
  daq::RigFile rig_;
  rig::ControllerOptions options_;
  std::unique_ptr<rig::ShotController> controller_;
  QTimer* timer_ = nullptr;
  std::atomic<rig::ShotState> state_{rig::ShotState::Idle};
  std::atomic<bool> abortRequested_{false};
  bool endPublished_ = false;
  std::vector<std::uint32_t> scratch_;
  std::uint64_t liveScans_ = 0;
  qint64 lastFrameMs_ = 0;
};

/// Registers the types the worker's signals carry (once, before connecting).
void registerShotTypes();

}  // namespace ats::gui

Q_DECLARE_METATYPE(ats::rig::ShotState)
Q_DECLARE_METATYPE(ats::rig::ShotSetup)
Q_DECLARE_METATYPE(ats::rig::Checklist)
Q_DECLARE_METATYPE(ats::gui::LiveFrame)
Q_DECLARE_METATYPE(ats::gui::ShotResult)
