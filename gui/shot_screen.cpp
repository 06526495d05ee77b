#include "gui/shot_screen.h"

#include <QGroupBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QKeySequence>
#include <QLabel>
#include <QPushButton>
#include <QScrollArea>
#include <QShortcut>
#include <QSplitter>
#include <QTableWidget>
#include <QVBoxLayout>

#include "gui/result_view.h"
#include "gui/setup_form.h"
#include "model/log.h"

namespace ats::gui {
namespace {

using rig::ShotState;

struct BannerStyle {
  const char* background;
  const char* foreground;
};

BannerStyle bannerStyle(ShotState state, rig::ShotOutcome outcome) {
  switch (state) {
    case ShotState::Idle:
      return {"#e0e0e0", "#212121"};
    case ShotState::Checking:
      return {"#bbdefb", "#0d47a1"};
    case ShotState::Ready:
      return {"#fff59d", "#3e2723"};
    case ShotState::Armed:
    case ShotState::Firing:
      return {"#c62828", "#ffffff"};
    case ShotState::Acquiring:
    case ShotState::Finalizing:
      return {"#1565c0", "#ffffff"};
    case ShotState::Done:
      return {"#2e7d32", "#ffffff"};
    case ShotState::Misfire:
    case ShotState::Fault:
      return {"#ef6c00", "#ffffff"};
    case ShotState::Safe:
      if (outcome == rig::ShotOutcome::Misfire || outcome == rig::ShotOutcome::Fault)
        return {"#ef6c00", "#ffffff"};
      return {"#616161", "#ffffff"};
  }
  return {"#e0e0e0", "#212121"};
}

QColor checkColour(rig::CheckState state) {
  switch (state) {
    case rig::CheckState::Pass:
      return QColor(0xc8, 0xe6, 0xc9);
    case rig::CheckState::Warn:
      return QColor(0xff, 0xf5, 0x9d);
    case rig::CheckState::Fail:
      return QColor(0xef, 0x9a, 0x9a);
  }
  return QColor();
}

bool editableIn(ShotState s) {
  return s == ShotState::Idle || s == ShotState::Ready || s == ShotState::Done ||
         s == ShotState::Safe;
}

QString qs(const std::string& s) {
  return QString::fromStdString(s);
}

}  // namespace

ShotScreen::ShotScreen(ShotWorker& worker, const daq::RigFile& rig, const rig::ShotSetup& initial,
                       QWidget* parent)
    : QWidget(parent), worker_(worker), rig_(rig), state_(worker.state()) {
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(6, 6, 6, 6);
  layout->setSpacing(4);

  banner_ = new QLabel(this);
  banner_->setObjectName("banner");
  banner_->setTextFormat(Qt::RichText);
  banner_->setAlignment(Qt::AlignCenter);
  banner_->setWordWrap(true);
  banner_->setMinimumHeight(64);
  layout->addWidget(banner_);

  auto* buttons = new QWidget(this);
  buildButtons(buttons);
  layout->addWidget(buttons);

  commandMessage_ = new QLabel(this);
  commandMessage_->setObjectName("commandMessage");
  commandMessage_->setWordWrap(true);
  commandMessage_->setStyleSheet("color: #c62828;");
  commandMessage_->hide();
  layout->addWidget(commandMessage_);

  // Left: setup, prediction, checklist (scrolls on a small screen); right: plots and result.
  auto* split = new QSplitter(Qt::Horizontal, this);
  split->setObjectName("shotSplitter");
  split->setChildrenCollapsible(false);
  layout->addWidget(split, 1);

  auto* scroll = new QScrollArea(split);
  scroll->setObjectName("setupScroll");
  scroll->setWidgetResizable(true);
  scroll->setHorizontalScrollBarPolicy(Qt::ScrollBarAsNeeded);
  auto* left = new QWidget(scroll);
  auto* leftLayout = new QVBoxLayout(left);
  leftLayout->setContentsMargins(2, 2, 2, 2);
  form_ = new SetupForm(rig, initial, left);
  leftLayout->addWidget(form_);

  auto* checkBox = new QGroupBox("2. Pre-arm checklist", left);
  auto* checkLayout = new QVBoxLayout(checkBox);
  checklist_ = new QTableWidget(0, 4, checkBox);
  checklist_->setObjectName("checklist");
  checklist_->setHorizontalHeaderLabels({"check", "state", "value", "message"});
  checklist_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  checklist_->verticalHeader()->setVisible(false);
  checklist_->horizontalHeader()->setStretchLastSection(true);
  checklist_->setWordWrap(true);
  checklist_->setMinimumHeight(220);
  checkLayout->addWidget(checklist_);
  checklistHint_ = new QLabel(checkBox);
  checklistHint_->setObjectName("checklistHint");
  checklistHint_->setWordWrap(true);
  checkLayout->addWidget(checklistHint_);
  acknowledge_ = new QPushButton("Acknowledge warnings", checkBox);
  acknowledge_->setObjectName("acknowledge");
  acknowledge_->setToolTip(
      "Records that the operator has read the checklist's warnings (kept with the run); "
      "arming needs it.");
  checkLayout->addWidget(acknowledge_, 0, Qt::AlignLeft);
  leftLayout->addWidget(checkBox);
  leftLayout->addStretch(1);
  scroll->setWidget(left);
  scroll->setMinimumWidth(360);

  result_ = new ResultView(split);
  split->addWidget(scroll);
  split->addWidget(result_);
  split->setStretchFactor(0, 0);
  split->setStretchFactor(1, 1);
  split->setSizes({490, 870});

  connect(form_, &SetupForm::changed, this, [this] {
    showChecklist();
    updateControls();
    updateBanner();
  });
  connect(check_, &QPushButton::clicked, this, &ShotScreen::check);
  connect(acknowledge_, &QPushButton::clicked, this, &ShotScreen::acknowledge);
  connect(arm_, &QPushButton::clicked, this, &ShotScreen::arm);
  connect(disarm_, &QPushButton::clicked, this, [this] {
    log::get("gui")->info("operator: disarm");
    send([](ShotWorker& w) { w.disarm(); });
  });
  connect(fire_, &QPushButton::clicked, this, &ShotScreen::fire);
  connect(abort_, &QPushButton::clicked, this, &ShotScreen::abort);
  connect(reset_, &QPushButton::clicked, this, [this] {
    log::get("gui")->info("operator: reset");
    send([](ShotWorker& w) { w.reset(); });
  });
  // Esc aborts in every state, wherever the focus is in the window.
  auto* escape = new QShortcut(QKeySequence(Qt::Key_Escape), this);
  escape->setObjectName("abortShortcut");
  escape->setContext(Qt::WindowShortcut);
  connect(escape, &QShortcut::activated, this, &ShotScreen::abort);

  connect(&worker_, &ShotWorker::stateChanged, this, &ShotScreen::onStateChanged,
          Qt::QueuedConnection);
  connect(&worker_, &ShotWorker::checklistChanged, this, &ShotScreen::onChecklist,
          Qt::QueuedConnection);
  connect(&worker_, &ShotWorker::commandRefused, this, &ShotScreen::onRefused,
          Qt::QueuedConnection);
  connect(&worker_, &ShotWorker::liveFrame, result_, &ResultView::addLiveFrame,
          Qt::QueuedConnection);
  connect(&worker_, &ShotWorker::shotEnded, this, &ShotScreen::onShotEnded, Qt::QueuedConnection);

  showChecklist();
  updateControls();
  updateBanner();
}

void ShotScreen::buildButtons(QWidget* parent) {
  auto* row = new QHBoxLayout(parent);
  row->setContentsMargins(0, 0, 0, 0);
  const auto make = [&](const char* name, const QString& text, const QString& tip) {
    auto* button = new QPushButton(text, parent);
    button->setObjectName(name);
    button->setToolTip(tip);
    button->setMinimumHeight(34);
    row->addWidget(button);
    return button;
  };
  check_ = make("check", "1 · Check",
                "Sends the setup and runs the pre-arm checklist (a short baseline acquisition). "
                "Enabled when the setup has no problems.");
  arm_ = make("arm", "2 · Arm",
              "Arms the rig: the next step, Fire, then fires the shot. Needs a checklist without "
              "failures and its warnings acknowledged.");
  disarm_ = make("disarm", "Disarm", "Steps back from Armed to Ready without firing.");
  fire_ = make("fire", "3 · FIRE", "Fires the shot. Enabled only while the rig is armed.");
  abort_ = make("abort", "Abort (Esc)",
                "Stops whatever runs, drives the fire line low and keeps what was acquired. "
                "Works in every state; Esc does the same.");
  reset_ = make("reset", "Reset", "Clears a finished or aborted shot for the next one.");
  QFont big = fire_->font();
  big.setBold(true);
  big.setPointSizeF(big.pointSizeF() * 1.3);
  fire_->setFont(big);
  abort_->setFont(big);
  fire_->setMinimumWidth(140);
  parent->setStyleSheet(
      "QPushButton#fire:enabled { background: #c62828; color: white; }"
      "QPushButton#abort { background: #424242; color: white; }"
      "QPushButton#arm:enabled { background: #ffb300; }");
}

template <typename F>
void ShotScreen::send(F&& command) {
  pending_ = true;
  commandMessage_->hide();
  ShotWorker* worker = &worker_;
  QMetaObject::invokeMethod(
      worker, [worker, command = std::forward<F>(command)] { command(*worker); },
      Qt::QueuedConnection);
  updateControls();
}

rig::ShotSetup ShotScreen::setupFromForm() const {
  return form_->setup();
}

bool ShotScreen::setupIsChecked() const {
  return !checkedSetup_.is_null() && rig::setupJson(form_->setup()) == checkedSetup_;
}

void ShotScreen::check() {
  if (!form_->valid() || !editableIn(state_))
    return;
  const rig::ShotSetup setup = form_->setup();
  log::get("gui")->info("operator: check ({}, {})", setup.bagId,
                        rig::pressureText(setup.reservoirPressureGaugePa));
  const bool finished = state_ == ShotState::Done || state_ == ShotState::Safe;
  checkedSetup_ = rig::setupJson(setup);
  checklistData_.reset();
  showChecklist();
  send([setup, finished](ShotWorker& w) {
    if (finished)
      w.reset();
    w.setSetup(setup);
    w.check();
  });
}

void ShotScreen::acknowledge() {
  const QString by = form_->operatorName();
  if (by.isEmpty())
    return;
  log::get("gui")->info("operator: acknowledge warnings ({})", by.toStdString());
  send([by](ShotWorker& w) { w.acknowledgeWarnings(by); });
}

void ShotScreen::arm() {
  if (state_ != ShotState::Ready || !setupIsChecked())
    return;
  log::get("gui")->info("operator: arm");
  send([](ShotWorker& w) { w.arm(); });
}

void ShotScreen::fire() {
  // The button is enabled only in Armed; the worker's own state is asked again, and the
  // controller refuses a fire in any other state as the last word.
  if (state_ != ShotState::Armed || worker_.state() != ShotState::Armed)
    return;
  log::get("gui")->info("operator: fire");
  send([](ShotWorker& w) { w.fire(); });
}

void ShotScreen::abort() {
  const ShotState s = worker_.state();
  log::get("gui")->info("operator: abort (in {})", rig::toString(s));
  // Nothing runs in Done or Safe (the controller drove the line low on the way in), unless a
  // command is on its way: then the abort goes out too. An abort request left pending there
  // would be carried out after a Check that follows it at once, and turn that into Safe.
  if ((s == ShotState::Done || s == ShotState::Safe) && !pending_) {
    commandMessage_->setText("Nothing to abort: the shot has ended and the fire line is low.");
  } else {
    worker_.requestAbort();
    commandMessage_->setText("Abort requested: stopping and making the fire line safe…");
  }
  commandMessage_->show();
}

void ShotScreen::onStateChanged(ShotState state) {
  const ShotState previous = state_;
  state_ = state;
  pending_ = false;
  if (state == ShotState::Checking) {
    checklistData_.reset();
    lastResult_.reset();
    result_->clear();
    showChecklist();
  }
  const auto acquiring = [](ShotState x) {
    return x == ShotState::Firing || x == ShotState::Acquiring;
  };
  if (acquiring(state) && !acquiring(previous)) {
    lastResult_.reset();
    result_->startLive();
  }
  if (state == ShotState::Idle && previous == ShotState::Ready && !setupIsChecked())
    checklistData_.reset();  // the controller dropped the checklist with the old setup
  if (previous == ShotState::Armed && state == ShotState::Ready) {
    commandMessage_->setText("Disarmed (or the arming timed out after " +
                             QString::number(rig_.limits.armTimeoutS) +
                             " s): press Arm again to fire.");
    commandMessage_->show();
  }
  if (state == ShotState::Armed || state == ShotState::Checking)
    commandMessage_->hide();
  showChecklist();
  updateControls();
  updateBanner();
}

void ShotScreen::onChecklist(const rig::Checklist& checklist) {
  pending_ = false;
  checklistData_ = checklist;
  showChecklist();
  updateControls();
  updateBanner();
}

void ShotScreen::onRefused(const QString& reason) {
  pending_ = false;
  commandMessage_->setText("Refused: " + reason);
  commandMessage_->show();
  updateControls();
}

void ShotScreen::onShotEnded(const ShotResult& result) {
  lastResult_ = result;
  result_->showResult(result);
  updateBanner();
  if (result.record && result.record->id > 0)
    emit runStored(result.record->id);
}

void ShotScreen::showChecklist() {
  if (!checklistData_) {
    checklist_->setRowCount(0);
    checklistHint_->setText(state_ == ShotState::Checking
                                ? "Running the checklist…"
                                : "Press Check to run the pre-arm checklist.");
    return;
  }
  const rig::Checklist& list = *checklistData_;
  if (checklist_->rowCount() != static_cast<int>(list.items.size()))
    checklist_->setRowCount(static_cast<int>(list.items.size()));
  int warnings = 0, failures = 0;
  QStringList notes;  // what the failing and warning items say, where it is read at once
  for (std::size_t i = 0; i < list.items.size(); ++i) {
    const rig::CheckItem& item = list.items[i];
    QString message = qs(item.message);
    if (!item.acknowledgedBy.empty())
      message += QString(" (acknowledged by %1, %2)")
                     .arg(qs(item.acknowledgedBy), qs(item.acknowledgedUtc));
    const QStringList cells = {qs(item.title), rig::toString(item.state), qs(item.value), message};
    for (int c = 0; c < cells.size(); ++c) {
      auto* cell = new QTableWidgetItem(cells[c]);
      cell->setToolTip(cells[c]);
      cell->setData(Qt::UserRole, qs(item.id));
      if (c == 1)
        cell->setBackground(checkColour(item.state));
      checklist_->setItem(static_cast<int>(i), c, cell);
    }
    if (item.state != rig::CheckState::Pass)
      notes << QString("• %1 (%2): %3")
                   .arg(qs(item.title), rig::toString(item.state), qs(item.message));
    warnings += item.state == rig::CheckState::Warn ? 1 : 0;
    failures += item.state == rig::CheckState::Fail ? 1 : 0;
  }
  checklist_->resizeColumnsToContents();
  checklist_->horizontalHeader()->setStretchLastSection(true);
  checklist_->resizeRowsToContents();
  QString hint;
  if (failures > 0)
    hint = QString("%1 check(s) failed: do what the message says, then press Check again.")
               .arg(failures);
  else if (!setupIsChecked())
    hint = "The setup was changed after this check: press Check again.";
  else if (list.needsAcknowledgement())
    hint = QString("%1 warning(s): read them, then press Acknowledge warnings.").arg(warnings);
  else
    hint = warnings > 0 ? "Warnings acknowledged. Arm when the bay is clear."
                        : "All checks passed. Arm when the bay is clear.";
  if (!notes.isEmpty())
    hint += "\n" + notes.join("\n");
  checklistHint_->setText(hint);
  checklistHint_->setStyleSheet(failures > 0 ? "color: #c62828; font-weight: bold;" : "");
}

void ShotScreen::updateControls() {
  const ShotState s = state_;
  const bool free = !pending_;
  const bool haveList = checklistData_.has_value();
  form_->setEditable(editableIn(s));
  check_->setEnabled(free && editableIn(s) && form_->valid());
  check_->setText(s == ShotState::Ready ? "1 · Check again" : "1 · Check");
  acknowledge_->setEnabled(free && s == ShotState::Ready && haveList &&
                           checklistData_->needsAcknowledgement() &&
                           !form_->operatorName().isEmpty());
  arm_->setEnabled(free && s == ShotState::Ready && haveList && !checklistData_->blocksArming() &&
                   !checklistData_->needsAcknowledgement() && setupIsChecked());
  disarm_->setEnabled(free && s == ShotState::Armed);
  fire_->setEnabled(free && s == ShotState::Armed);
  abort_->setEnabled(true);
  reset_->setEnabled(free && (s == ShotState::Done || s == ShotState::Safe));
}

void ShotScreen::updateBanner() {
  const ShotState s = state_;
  const rig::ShotOutcome outcome = lastResult_ ? lastResult_->outcome : rig::ShotOutcome::None;
  QString detail;
  switch (s) {
    case ShotState::Idle:
      if (!form_->valid())
        detail = "Correct the setup (the messages in red), then press Check.";
      else if (checklistData_ && checklistData_->blocksArming())
        detail = "The checklist failed: do what it says, then press Check again.";
      else
        detail = "Enter the setup, then press Check to run the pre-arm checklist.";
      break;
    case ShotState::Checking:
      detail = "Running the pre-arm checklist (baseline acquisition)…";
      break;
    case ShotState::Ready:
      if (!checklistData_)
        detail = "The checklist has not reached this screen: press Check again.";
      else if (!setupIsChecked())
        detail = "The setup changed since the check: press Check again.";
      else if (checklistData_ && checklistData_->needsAcknowledgement())
        detail = "Read the checklist's warnings and acknowledge them, then press Arm.";
      else
        detail = "Checklist passed. When the bay is clear, press Arm.";
      break;
    case ShotState::Armed:
      detail = QString(
                   "Press FIRE to fire the shot, Disarm to step back, Abort (Esc) to stop. "
                   "Arming lapses after %1 s without a fire.")
                   .arg(rig_.limits.armTimeoutS);
      break;
    case ShotState::Firing:
      detail = "Firing: keep clear of the rig. Abort (Esc) stops the shot.";
      break;
    case ShotState::Acquiring:
      detail = "Acquiring the shot…";
      break;
    case ShotState::Finalizing:
      detail = "Storing and analysing the shot…";
      break;
    case ShotState::Done:
      detail = lastResult_ && lastResult_->record
                   ? QString("Run %1 stored. Press Check for the next shot.")
                         .arg(lastResult_->record->id)
                   : QString("Shot complete. Press Check for the next shot.");
      break;
    case ShotState::Misfire:
    case ShotState::Fault:
    case ShotState::Safe:
      if (outcome == rig::ShotOutcome::Misfire || outcome == rig::ShotOutcome::Fault) {
        QString message = lastResult_->message, hint = lastResult_->hint;
        if (message.isEmpty() && lastResult_->record) {
          // The controller's reason is in the run's events ("acquisition", "fault").
          for (const db::EventRecord& e : lastResult_->record->events) {
            if (e.kind == "acquisition" || e.kind == "fault")
              message = qs(e.message);
          }
        }
        if (message.isEmpty())
          message = "the shot did not complete";
        if (hint.isEmpty())
          hint = "what was acquired is stored: see Events and Counters below";
        detail = QString("%1: %2 — %3").arg(rig::toString(outcome), message, hint);
      } else if (s == ShotState::Safe) {
        detail = "Aborted: the fire line is low. Press Check for the next shot, or Reset.";
      }
      break;
  }
  const BannerStyle style = bannerStyle(s, outcome);
  banner_->setProperty("state", QString(rig::toString(s)));
  banner_->setStyleSheet(QString("QLabel#banner { background: %1; color: %2; border-radius: 4px; "
                                 "padding: 4px; }")
                             .arg(style.background, style.foreground));
  banner_->setText(QString("<div style='font-size: 26pt; font-weight: bold;'>%1</div>"
                           "<div style='font-size: 11pt;'>%2</div>")
                       .arg(QString(rig::toString(s)).toHtmlEscaped(), detail.toHtmlEscaped()));
  banner_->setToolTip(detail);
}

}  // namespace ats::gui
