#include "gui/shot_worker.h"

#include <algorithm>
#include <array>
#include <limits>

#include <QDateTime>

namespace ats::gui {
namespace {

/// Polls the controller this often: the misfire window and an abort need ≤ 20 ms.
constexpr int kPollIntervalMs = 10;
/// Live frames at most this often (ARCHITECTURE.md §5.8: ≤ 25 repaints a second).
constexpr int kFrameIntervalMs = 40;
/// Buckets a frame's scans are reduced to (two points each: minimum and maximum).
constexpr std::size_t kFrameBuckets = 20;

}  // namespace

void registerShotTypes() {
  qRegisterMetaType<rig::ShotState>();
  qRegisterMetaType<rig::ShotSetup>();
  qRegisterMetaType<rig::Checklist>();
  qRegisterMetaType<LiveFrame>();
  qRegisterMetaType<ShotResult>();
}

ShotWorker::ShotWorker(daq::Backend& backend, daq::RigFile rig, rig::ControllerOptions options)
    : backend_(backend), rig_(std::move(rig)), options_(std::move(options)) {}

ShotWorker::~ShotWorker() = default;

void ShotWorker::start() {
  rig::ControllerOptions options = options_;
  options.onStateChanged = [this](rig::ShotState s) { publishState(s); };
  controller_ = std::make_unique<rig::ShotController>(backend_, rig_, options);
  timer_ = new QTimer(this);
  connect(timer_, &QTimer::timeout, this, &ShotWorker::poll);
  timer_->start(kPollIntervalMs);
}

/// Every transition, in order, as it happens (inside the controller's call, on this thread);
/// leaving Checking publishes the checklist it produced.
void ShotWorker::publishState(rig::ShotState next) {
  const rig::ShotState previous = state_.exchange(next);
  emit stateChanged(next);
  if (previous == rig::ShotState::Checking)
    emit checklistChanged(controller_->checklist());
  if (next == rig::ShotState::Checking || next == rig::ShotState::Idle)
    endPublished_ = false;
}

/// An abort asked for before this command came is carried out first (a Check queued right
/// behind an Abort must not be the one aborted).
void ShotWorker::abortIfRequested() {
  if (abortRequested_.exchange(false))
    controller_->abort("operator abort");
}

void ShotWorker::report(const rig::CommandResult& result) {
  if (!result.accepted)
    emit commandRefused(QString::fromStdString(result.reason));
  poll();
}

void ShotWorker::setSetup(const rig::ShotSetup& setup) {
  abortIfRequested();
  report(controller_->setSetup(setup));
}
void ShotWorker::check() {
  abortIfRequested();
  liveScans_ = 0;
  report(controller_->check());
}
void ShotWorker::acknowledgeWarnings(const QString& by) {
  abortIfRequested();
  report(controller_->acknowledgeWarnings(by.toStdString()));
  emit checklistChanged(controller_->checklist());
}
void ShotWorker::arm() {
  abortIfRequested();
  report(controller_->arm());
}
void ShotWorker::disarm() {
  abortIfRequested();
  report(controller_->disarm());
}
void ShotWorker::fire() {
  abortIfRequested();
  liveScans_ = 0;
  report(controller_->fire());
}
void ShotWorker::reset() {
  abortIfRequested();
  report(controller_->reset());
}

void ShotWorker::stop() {
  if (!controller_)
    return;
  if (timer_)
    timer_->stop();
  if (!controller_->terminal() && controller_->state() != rig::ShotState::Idle)
    controller_->abort("the application was closed");
  controller_.reset();
}

void ShotWorker::poll() {
  if (!controller_)
    return;
  abortIfRequested();
  controller_->poll();
  publishLiveView();
  if (controller_->terminal() && !endPublished_) {
    endPublished_ = true;
    ShotResult result;
    result.record = controller_->record();
    result.products = controller_->products();
    result.outcome = controller_->outcome();
    result.reportPath = QString::fromStdString(controller_->reportPath());
    result.message = QString::fromStdString(controller_->message());
    result.hint = QString::fromStdString(controller_->hint());
    emit shotEnded(result);
  }
}

/// Drains the live-view ring (this thread is its one consumer) and sends a decimated frame at
/// most every 40 ms. Only the shot's acquisition is shown, not the checklist's baseline.
void ShotWorker::publishLiveView() {
  const rig::ShotState s = controller_->state();
  daq::Acquisition* acquisition = controller_->acquisition();
  if (acquisition == nullptr || (s != rig::ShotState::Firing && s != rig::ShotState::Acquiring &&
                                 s != rig::ShotState::Misfire))
    return;
  // Frames on a 40 ms grid: 25 a second on average although polls come every 10 ms.
  const qint64 nowMs = QDateTime::currentMSecsSinceEpoch();
  if (nowMs - lastFrameMs_ < kFrameIntervalMs)
    return;
  lastFrameMs_ =
      nowMs - lastFrameMs_ < 2 * kFrameIntervalMs ? lastFrameMs_ + kFrameIntervalMs : nowMs;
  daq::ScanRing& ring = acquisition->liveView();
  const std::size_t channels = ring.channels();
  const std::size_t available = ring.size();
  scratch_.resize(std::max<std::size_t>(available, 1) * channels);
  const std::size_t scans = ring.pop(scratch_.data(), available);
  const auto& scaling = acquisition->scaling();
  const double rate = acquisition->setup().grantedRateHz();
  const auto p1 = rig_.indexOf(daq::ChannelRole::ReservoirPressure);
  const auto p2 = rig_.indexOf(daq::ChannelRole::BagPressure);
  const auto acc = rig_.indexOf(daq::ChannelRole::TargetAcceleration);
  // Each bucket of scans becomes its minimum (at its first scan) and its maximum (at its last)
  // per channel, so a frame stays small (the plots redraw the whole shot at every frame) and no
  // peak is lost.
  LiveFrame frame;
  const std::size_t bucket = std::max<std::size_t>(1, (scans + kFrameBuckets - 1) / kFrameBuckets);
  const auto value = [&](std::optional<std::size_t> channel, const std::uint32_t* scan) {
    return channel ? scaling[*channel].engineering(scan[*channel]) : 0.0;
  };
  for (std::size_t first = 0; first < scans; first += bucket) {
    const std::size_t last = std::min(scans, first + bucket);
    std::array<double, 3> low{}, high{};
    low.fill(std::numeric_limits<double>::infinity());
    high.fill(-std::numeric_limits<double>::infinity());
    for (std::size_t k = first; k < last; ++k) {
      const std::uint32_t* scan = scratch_.data() + k * channels;
      const std::array<double, 3> v = {value(p1, scan), value(p2, scan), value(acc, scan)};
      for (std::size_t c = 0; c < 3; ++c) {
        low[c] = std::min(low[c], v[c]);
        high[c] = std::max(high[c], v[c]);
      }
    }
    const double t0 = static_cast<double>(liveScans_ + first) / rate;
    const double t1 = static_cast<double>(liveScans_ + last - 1) / rate;
    for (const auto& [t, values] : {std::pair{t0, low}, std::pair{t1, high}}) {
      if (last - first == 1 && t == t1)
        break;  // a bucket of one scan is one point
      frame.timeS.push_back(t);
      frame.p1Pa.push_back(values[0]);
      frame.p2Pa.push_back(values[1]);
      frame.accelerationMS2.push_back(values[2]);
    }
  }
  liveScans_ += scans;
  frame.scansRead = acquisition->scansRead();
  frame.scansExpected = controller_->shotScansExpected();
  emit liveFrame(frame);
}

}  // namespace ats::gui
