#include "gui/result_view.h"

#include <algorithm>
#include <cmath>

#include <QEvent>
#include <QFileDialog>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QMessageBox>
#include <QPushButton>
#include <QSplitter>
#include <QStyle>
#include <QTabWidget>
#include <QTableWidget>
#include <QTimer>
#include <QToolButton>
#include <QUrl>
#include <QVBoxLayout>

#include "gui/display_units.h"
#include "gui/plot.h"
#include "gui/run_report.h"
#include "rig/report_content.h"
#include "rig/shot_products.h"

namespace ats::gui {
namespace {

/// Live repaints at most this often (ARCHITECTURE.md §5.8: ≤ 25 a second).
constexpr int kRepaintIntervalMs = 40;
/// Result curves longer than this are drawn decimated (min and max per bucket: no peak lost).
constexpr std::size_t kMaxCurvePoints = 6000;

const QColor kAnomalyBackground(0xc6, 0x28, 0x28);

/// Keeps a small "Export…" button in the top right corner of its plot.
class CornerPlacer : public QObject {
 public:
  CornerPlacer(QWidget* plot, QWidget* button) : QObject(plot), button_(button) {
    plot->installEventFilter(this);
  }

 protected:
  bool eventFilter(QObject* watched, QEvent* event) override {
    if (event->type() == QEvent::Resize || event->type() == QEvent::Show) {
      auto* plot = static_cast<QWidget*>(watched);
      button_->adjustSize();
      button_->move(plot->width() - button_->width() - 2, 2);
      button_->raise();
    }
    return false;
  }

 private:
  QWidget* button_;
};

/// A result plot; its value axis is titled in the display units (ResultView::titleValueAxes).
Plot* makePlot(const QString& name, const QString& title, QWidget* parent) {
  auto* plot = new Plot(title, "time from T0 (ms)", "", parent);
  plot->setObjectName(name);
  auto* button = new QToolButton(plot);
  button->setObjectName(name + "Export");
  button->setText("Export…");
  button->setIcon(plot->style()->standardIcon(QStyle::SP_DialogSaveButton));
  button->setToolButtonStyle(Qt::ToolButtonIconOnly);
  button->setAutoRaise(true);
  button->setToolTip("Save this plot as PNG, SVG or PDF");
  new CornerPlacer(plot, button);
  QObject::connect(button, &QToolButton::clicked, plot, [plot, title] {
    const QString path = QFileDialog::getSaveFileName(
        plot, "Export " + title, title.toLower().replace(' ', '_') + ".png",
        "PNG image (*.png);;SVG drawing (*.svg);;PDF document (*.pdf)");
    if (path.isEmpty())
      return;
    QString error;
    if (!plot->exportTo(path, &error))
      QMessageBox::warning(plot, "Export " + title, error);
  });
  return plot;
}

QTableWidget* makeTable(const QString& name, const QStringList& headers, QWidget* parent) {
  auto* table = new QTableWidget(0, headers.size(), parent);
  table->setObjectName(name);
  table->setHorizontalHeaderLabels(headers);
  table->setEditTriggers(QAbstractItemView::NoEditTriggers);
  table->setSelectionBehavior(QAbstractItemView::SelectRows);
  table->verticalHeader()->setVisible(false);
  table->horizontalHeader()->setStretchLastSection(true);
  table->setWordWrap(true);
  return table;
}

void addRow(QTableWidget& table, const QStringList& cells) {
  const int row = table.rowCount();
  table.insertRow(row);
  for (int c = 0; c < cells.size() && c < table.columnCount(); ++c) {
    auto* item = new QTableWidgetItem(cells[c]);
    item->setToolTip(cells[c]);
    table.setItem(row, c, item);
  }
}

QString qs(const std::string& s) {
  return QString::fromStdString(s);
}

const DisplayUnits& shown() {
  return DisplayUnits::instance();
}

QString pressure(double pa) {
  return shown().text(Quantity::GaugePressure, pa, 2);
}

std::vector<double> inMs(const std::vector<double>& seconds) {
  std::vector<double> out(seconds.size());
  std::transform(seconds.begin(), seconds.end(), out.begin(), [](double s) { return s * 1000; });
  return out;
}

/// Sets the curve, decimated (rig::plotDecimation) when it is long.
void setCurve(Plot& plot, const QString& name, const std::vector<double>& x,
              const std::vector<double>& y, const QPen& pen) {
  const std::size_t n = std::min(x.size(), y.size());
  if (n <= kMaxCurvePoints) {
    plot.setCurve(name, x, y, pen);
    return;
  }
  std::vector<double> xs, ys;
  for (const std::size_t i : rig::plotDecimation(y, 0, n, kMaxCurvePoints)) {
    xs.push_back(x[i]);
    ys.push_back(y[i]);
  }
  plot.setCurve(name, xs, ys, pen);
}

/// The index of the largest value (0 for an empty vector).
std::size_t argmax(const std::vector<double>& v) {
  return v.empty() ? 0 : static_cast<std::size_t>(std::max_element(v.begin(), v.end()) - v.begin());
}

/// The largest value at or after T0 (time ≥ 0), with its time.
std::pair<double, double> peakFromT0(const std::vector<double>& timeS,
                                     const std::vector<double>& values) {
  double best = -INFINITY, at = 0;
  for (std::size_t i = 0; i < timeS.size() && i < values.size(); ++i) {
    if (timeS[i] >= 0 && values[i] > best) {
      best = values[i];
      at = timeS[i];
    }
  }
  return {best, at};
}

}  // namespace

QString velocityText(double mPerS) {
  return shown().text(Quantity::Velocity, mPerS, 1);
}

QString millisecondsText(double s) {
  return QString("%1 ms").arg(s * 1000, 0, 'f', 1);
}

QStringList fillCountersTable(QTableWidget& table,
                              const std::map<std::string, std::int64_t>& counters) {
  table.setRowCount(0);
  QStringList anomalies;
  for (const auto& [name, value] : counters) {
    addRow(table, {qs(name), QString::number(value)});
    if (rig::isAnomalyCounter(name) && value != 0) {
      anomalies << QString("%1 = %2").arg(qs(name)).arg(value);
      for (int c = 0; c < table.columnCount(); ++c) {
        QTableWidgetItem* item = table.item(table.rowCount() - 1, c);
        item->setBackground(kAnomalyBackground);
        item->setForeground(Qt::white);
        QFont font = item->font();
        font.setBold(true);
        item->setFont(font);
      }
    }
  }
  table.resizeColumnToContents(0);
  return anomalies;
}

ResultView::ResultView(QWidget* parent) : QWidget(parent) {
  askReportPath = [this](const QString& suggested) {
    return QFileDialog::getSaveFileName(this, "Save the PDF report", suggested,
                                        "PDF document (*.pdf)");
  };
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  auto* split = new QSplitter(Qt::Vertical, this);
  split->setObjectName("resultSplitter");
  layout->addWidget(split);

  auto* plots = new QSplitter(Qt::Horizontal, split);
  plots->setObjectName("plotSplitter");
  pressure_ = makePlot("pressurePlot", "Pressures P1, P2", plots);
  acceleration_ = makePlot("accelerationPlot", "Target acceleration", plots);
  velocity_ = makePlot("velocityPlot", "Target velocity", plots);
  titleValueAxes();
  split->addWidget(plots);

  auto* bottom = new QWidget(split);
  auto* bottomLayout = new QVBoxLayout(bottom);
  bottomLayout->setContentsMargins(0, 0, 0, 0);
  bottomLayout->setSpacing(2);
  status_ = new QLabel(bottom);
  status_->setObjectName("resultStatus");
  status_->setOpenExternalLinks(true);
  status_->setWordWrap(true);
  score_ = new QLabel("ISO 18571 rating: —", bottom);
  score_->setObjectName("score");
  score_->setWordWrap(true);
  score_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  anomalies_ = new QLabel(bottom);
  anomalies_->setObjectName("anomalies");
  anomalies_->setWordWrap(true);
  anomalies_->setStyleSheet("color: white; background: #c62828; font-weight: bold; padding: 3px;");
  anomalies_->hide();
  problems_ = new QLabel(bottom);
  problems_->setObjectName("problems");
  problems_->setWordWrap(true);
  problems_->setStyleSheet("color: #e65100;");
  problems_->hide();
  tabs_ = new QTabWidget(bottom);
  tabs_->setObjectName("resultTabs");
  metrics_ = makeTable("metrics", {"quantity", "measured", "model"}, tabs_);
  metrics_->horizontalHeader()->setSectionResizeMode(1, QHeaderView::Stretch);
  metrics_->horizontalHeader()->setSectionResizeMode(2, QHeaderView::Stretch);
  events_ = makeTable("events", {"time (UTC)", "scan", "kind", "message"}, tabs_);
  counters_ = makeTable("counters", {"counter", "value"}, tabs_);
  tabs_->addTab(metrics_, "Metrics");
  tabs_->addTab(events_, "Events");
  tabs_->addTab(counters_, "Counters");
  reportPdf_ = new QPushButton("Save PDF report…", bottom);
  reportPdf_->setObjectName("reportPdf");
  reportPdf_->setToolTip(
      "The printable report of this run: plots, setup, checklist, metrics "
      "(the same as `ats report RUN --format pdf`)");
  reportPdf_->setEnabled(false);
  connect(reportPdf_, &QPushButton::clicked, this, &ResultView::saveReportPdf);
  auto* statusRow = new QHBoxLayout;
  statusRow->addWidget(status_, 1);
  statusRow->addWidget(reportPdf_, 0, Qt::AlignTop);
  bottomLayout->addLayout(statusRow);
  for (QWidget* w : std::initializer_list<QWidget*>{score_, anomalies_, problems_, tabs_})
    bottomLayout->addWidget(w);
  split->addWidget(bottom);
  bottom->setMinimumHeight(170);  // the result tables keep a few rows on a small screen
  split->setStretchFactor(0, 3);
  split->setStretchFactor(1, 2);
  split->setSizes({360, 260});

  liveTimer_ = new QTimer(this);
  liveTimer_->setSingleShot(true);
  liveTimer_->setInterval(kRepaintIntervalMs);
  connect(liveTimer_, &QTimer::timeout, this, &ResultView::replotLive);
  connect(&DisplayUnits::instance(), &DisplayUnits::changed, this, &ResultView::redrawInNewUnits);
}

void ResultView::saveReportPdf() {
  if (!shownResult_ || !shownResult_->record)
    return;
  const db::RunRecord& record = *shownResult_->record;
  const QString path = askReportPath(QString("run-%1-report.pdf").arg(record.id));
  if (path.isEmpty())
    return;
  try {
    writeRunReportPdf(record, shownResult_->products, path.toStdString());
    status_->setText(
        QString("<b>Run %1</b> — PDF report saved to %2").arg(record.id).arg(path.toHtmlEscaped()));
  } catch (const std::exception& e) {
    QMessageBox::warning(this, "PDF report", QString::fromStdString(e.what()));
  }
}

void ResultView::titleValueAxes() {
  pressure_->setAxisLabel(QwtPlot::yLeft, shown().titled("pressure", Quantity::GaugePressure));
  acceleration_->setAxisLabel(QwtPlot::yLeft,
                              shown().titled("acceleration", Quantity::Acceleration));
  velocity_->setAxisLabel(QwtPlot::yLeft, shown().titled("velocity", Quantity::Velocity));
}

void ResultView::redrawInNewUnits() {
  titleValueAxes();
  if (live_)
    replotLive();
  else if (shownResult_)
    showResult(ShotResult(*shownResult_));
}

void ResultView::clear() {
  live_ = false;
  liveTimer_->stop();
  shownResult_.reset();
  reportPdf_->setEnabled(false);
  liveTimeMs_.clear();
  liveP1Pa_.clear();
  liveP2Pa_.clear();
  liveAccelerationMS2_.clear();
  for (Plot* plot : {pressure_, acceleration_, velocity_}) {
    plot->clearCurves();
    plot->setAxisLabel(QwtPlot::xBottom, "time from T0 (ms)");
  }
  metrics_->setRowCount(0);
  events_->setRowCount(0);
  counters_->setRowCount(0);
  tabs_->setTabText(2, "Counters");
  status_->clear();
  score_->setText("ISO 18571 rating: —");
  anomalies_->hide();
  problems_->hide();
}

void ResultView::setStatus(const QString& text) {
  status_->setText(text);
}

void ResultView::startLive() {
  clear();
  live_ = true;
  for (Plot* plot : {pressure_, acceleration_})
    plot->setAxisLabel(QwtPlot::xBottom, "time from the start of the acquisition (ms)");
  status_->setText("Acquiring… (live)");
}

void ResultView::addLiveFrame(const LiveFrame& frame) {
  if (!live_)
    return;
  for (std::size_t i = 0; i < frame.timeS.size(); ++i) {
    liveTimeMs_.push_back(frame.timeS[i] * 1000);
    liveP1Pa_.push_back(frame.p1Pa[i]);
    liveP2Pa_.push_back(frame.p2Pa[i]);
    liveAccelerationMS2_.push_back(frame.accelerationMS2[i]);
  }
  if (frame.scansExpected > 0)
    status_->setText(
        QString("Acquiring… %1 of %2 scans").arg(frame.scansRead).arg(frame.scansExpected));
  if (!liveTimer_->isActive())
    liveTimer_->start();
}

void ResultView::replotLive() {
  if (!live_)
    return;
  pressure_->setCurve("P1", liveTimeMs_, shown().fromSi(Quantity::GaugePressure, liveP1Pa_),
                      measuredPen(0));
  pressure_->setCurve("P2", liveTimeMs_, shown().fromSi(Quantity::GaugePressure, liveP2Pa_),
                      measuredPen(1));
  acceleration_->setCurve("acceleration", liveTimeMs_,
                          shown().fromSi(Quantity::Acceleration, liveAccelerationMS2_),
                          measuredPen(2));
}

void ResultView::showResult(const ShotResult& result) {
  live_ = false;
  liveTimer_->stop();
  if (!result.record) {
    status_->setText(QString("Ended %1: nothing was acquired.").arg(rig::toString(result.outcome)));
    return;
  }
  shownResult_ = result;
  reportPdf_->setEnabled(true);
  const db::RunRecord& record = *result.record;
  QString status = QString("<b>Run %1</b> — %2").arg(record.id).arg(db::toString(record.status));
  if (!result.reportPath.isEmpty())
    status += QString(" — report: <a href=\"%1\">%2</a>")
                  .arg(QUrl::fromLocalFile(result.reportPath).toString(),
                       result.reportPath.toHtmlEscaped());
  if (!result.products.analysis)
    status += " — not analysed: the plots show the raw channels";
  status_->setText(status);
  showCurves(result);
  showMetrics(result.products);
  showScore(result.products);
  showEvents(record);
  showCounters(record);
  QStringList problems;
  for (const std::string& p : result.products.problems)
    problems << qs(p);
  problems_->setText(problems.join("\n"));
  problems_->setVisible(!problems.isEmpty());
}

void ResultView::showCurves(const ShotResult& result) {
  for (Plot* plot : {pressure_, acceleration_, velocity_}) {
    plot->clearCurves();
    plot->setAxisLabel(QwtPlot::xBottom, "time from T0 (ms)");
  }
  const rig::ShotProducts& products = result.products;
  if (products.analysis) {
    const analysis::ShotAnalysis& a = *products.analysis;
    const std::vector<double> t = inMs(a.timeS);
    setCurve(*pressure_, "P1", t, shown().fromSi(Quantity::GaugePressure, a.p1Pa), measuredPen(0));
    setCurve(*pressure_, "P2", t, shown().fromSi(Quantity::GaugePressure, a.p2Pa), measuredPen(1));
    setCurve(*acceleration_, "acceleration", t,
             shown().fromSi(Quantity::Acceleration, a.accelerationMS2), measuredPen(2));
    setCurve(*velocity_, "velocity", t, shown().fromSi(Quantity::Velocity, a.velocityMS),
             measuredPen(0));
    if (products.prediction) {
      const analysis::Prediction& p = *products.prediction;
      const std::vector<double> tm = inMs(p.timeS);
      setCurve(*pressure_, "P1 model", tm,
               shown().fromSi(Quantity::GaugePressure, p.reservoirPressurePa), modelPen(0));
      setCurve(*pressure_, "P2 model", tm, shown().fromSi(Quantity::GaugePressure, p.bagPressurePa),
               modelPen(1));
      setCurve(*velocity_, "velocity model", tm, shown().fromSi(Quantity::Velocity, p.velocityMS),
               modelPen(0));
    }
    return;
  }
  // Not analysable (aborted early, no T0): what was acquired, from the first scan.
  const db::RunRecord& record = *result.record;
  std::vector<double> t(record.scanCount());
  for (std::size_t i = 0; i < t.size(); ++i)
    t[i] = record.timeOfScanS(i) * 1000;
  const auto channel = [&](const char* role, Quantity quantity) {
    std::vector<double> values;
    for (const db::ChannelRecord& c : record.channels) {
      if (c.role == role) {
        for (std::size_t i = 0; i < c.size(); ++i)
          values.push_back(c.engineering(i));
      }
    }
    return shown().fromSi(quantity, values);
  };
  for (Plot* plot : {pressure_, acceleration_, velocity_})
    plot->setAxisLabel(QwtPlot::xBottom, "time (ms)");
  setCurve(*pressure_, "P1", t, channel("reservoir_pressure", Quantity::GaugePressure),
           measuredPen(0));
  setCurve(*pressure_, "P2", t, channel("bag_pressure", Quantity::GaugePressure), measuredPen(1));
  setCurve(*acceleration_, "acceleration", t,
           channel("target_acceleration", Quantity::Acceleration), measuredPen(2));
}

void ResultView::showMetrics(const rig::ShotProducts& products) {
  metrics_->setRowCount(0);
  if (!products.analysis) {
    addRow(*metrics_, {"analysis", "not available", ""});
    return;
  }
  const analysis::ShotAnalysis& a = *products.analysis;
  const analysis::ShotMetrics& m = a.metrics;
  const analysis::Prediction* p = products.prediction ? &*products.prediction : nullptr;
  addRow(*metrics_, {"peak target velocity", velocityText(m.peakTargetVelocityMS),
                     p ? velocityText(p->peakTargetVelocityMS) : QString("—")});
  addRow(*metrics_,
         {"time of peak velocity (from T0)", millisecondsText(m.timeOfPeakTargetVelocityS),
          p && !p->velocityMS.empty() ? millisecondsText(p->timeS[argmax(p->velocityMS)])
                                      : QString("—")});
  const auto [p2Peak, p2At] = peakFromT0(a.timeS, a.p2Pa);
  QString modelP2 = "—";
  if (p && !p->bagPressurePa.empty()) {
    const std::size_t i = argmax(p->bagPressurePa);
    modelP2 = pressure(p->bagPressurePa[i]) + " at " + millisecondsText(p->timeS[i]);
  }
  addRow(*metrics_,
         {"peak bag pressure P2", pressure(p2Peak) + " at " + millisecondsText(p2At), modelP2});
  if (m.punchOutPeakPa && m.punchOutTimeS)
    addRow(*metrics_,
           {"P2 punch-out peak",
            pressure(*m.punchOutPeakPa) + " at " + millisecondsText(*m.punchOutTimeS), ""});
  if (m.overexpansionMinimumPa && m.overexpansionTimeS)
    addRow(*metrics_,
           {"P2 overexpansion minimum",
            pressure(*m.overexpansionMinimumPa) + " at " + millisecondsText(*m.overexpansionTimeS),
            ""});
  if (m.membranePeakPa && m.membraneTimeS)
    addRow(*metrics_,
           {"P2 membrane peak",
            pressure(*m.membranePeakPa) + " at " + millisecondsText(*m.membraneTimeS), ""});
  addRow(*metrics_, {"peak target acceleration",
                     shown().text(Quantity::Acceleration, m.peakAccelerationMS2, 1) + " at " +
                         millisecondsText(m.timeOfPeakAccelerationS),
                     ""});
  addRow(*metrics_, {"reservoir pressure P1 at T0", pressure(m.reservoirPressureAtT0Pa),
                     p ? QString("(model input)") : QString("—")});
  addRow(*metrics_, {"reservoir decay time (to 1/e)", millisecondsText(m.reservoirDecayTimeS), ""});
  if (m.mergeTimeS)
    addRow(*metrics_, {"P1 and P2 merge", millisecondsText(*m.mergeTimeS), ""});
  if (a.targetMassKg > 0)
    addRow(*metrics_, {"peak target kinetic energy",
                       QString("%1 J").arg(m.peakTargetKineticEnergyJ, 0, 'f', 1), ""});
  QString t0 = QString("scan %1 (%2)").arg(a.t0.scan).arg(analysis::toString(a.t0.source));
  if (a.fireScan && a.sampleRateHz > 0)
    t0 += QString(", %1 after the fire command")
              .arg(millisecondsText(
                  (static_cast<double>(a.t0.scan) - static_cast<double>(*a.fireScan)) /
                  a.sampleRateHz));
  addRow(*metrics_, {"T0 (diaphragm rupture)", t0, ""});
  addRow(*metrics_, {"velocity filter", QString("CFC %1").arg(a.options.cfc), ""});
  metrics_->resizeColumnToContents(0);
}

void ResultView::showScore(const rig::ShotProducts& products) {
  if (!products.prediction) {
    score_->setText("ISO 18571 rating: — (no model prediction for this shot)");
    return;
  }
  const analysis::Prediction& p = *products.prediction;
  const auto rating = [](const analysis::Iso18571Rating& r) {
    return QString("<b>%1</b> (%2)").arg(r.total, 0, 'f', 3).arg(r.grade());
  };
  score_->setText(QString("ISO 18571 rating of the model against the shot (%1 to %2 from T0): "
                          "velocity %3, bag pressure P2 %4")
                      .arg(millisecondsText(p.velocityRating.startS),
                           millisecondsText(p.velocityRating.endS), rating(p.velocityRating),
                           rating(p.bagPressureRating)));
}

void ResultView::showEvents(const db::RunRecord& record) {
  events_->setRowCount(0);
  for (const db::EventRecord& e : record.events) {
    const std::size_t t = e.utc.find('T');
    const QString time = qs(t == std::string::npos ? e.utc : e.utc.substr(t + 1));
    addRow(*events_,
           {time, e.scan >= 0 ? QString::number(e.scan) : QString(), qs(e.kind), qs(e.message)});
    events_->item(events_->rowCount() - 1, 0)->setToolTip(qs(e.utc));
  }
  events_->resizeColumnsToContents();
  events_->horizontalHeader()->setStretchLastSection(true);
}

void ResultView::showCounters(const db::RunRecord& record) {
  const QStringList anomalies = fillCountersTable(*counters_, record.counters);
  tabs_->setTabText(2, anomalies.isEmpty() ? QString("Counters")
                                           : QString("Counters (%1 anomal%2)")
                                                 .arg(anomalies.size())
                                                 .arg(anomalies.size() == 1 ? "y" : "ies"));
  tabs_->tabBar()->setTabTextColor(2, anomalies.isEmpty() ? QColor() : kAnomalyBackground);
  anomalies_->setText("Anomalies in this run: " + anomalies.join(", ") +
                      " — data may be missing or clipped; see Counters and Events.");
  anomalies_->setVisible(!anomalies.isEmpty());
}

}  // namespace ats::gui
