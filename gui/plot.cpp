#include "gui/plot.h"

#include <qwt_legend.h>
#include <qwt_picker_machine.h>
#include <qwt_plot_canvas.h>
#include <qwt_plot_curve.h>
#include <qwt_plot_grid.h>
#include <qwt_plot_panner.h>
#include <qwt_plot_picker.h>
#include <qwt_plot_renderer.h>
#include <qwt_plot_zoomer.h>
#include <qwt_text.h>
#include <QFileInfo>
#include <QImageWriter>

namespace ats::gui {
namespace {

/// The unit in an axis label "time (ms)" → "ms".
QString unitOf(const QString& label) {
  const int open = label.lastIndexOf('(');
  const int close = label.lastIndexOf(')');
  return open >= 0 && close > open ? label.mid(open + 1, close - open - 1) : QString();
}

/// The zoomer's tracker shows the plot's readout.
class ReadoutZoomer : public QwtPlotZoomer {
 public:
  ReadoutZoomer(Plot* plot) : QwtPlotZoomer(plot->canvas()), plot_(plot) {
    setTrackerMode(QwtPicker::AlwaysOn);
  }

 protected:
  QwtText trackerTextF(const QPointF& point) const override {
    QwtText text(plot_->readout(point));
    text.setBackgroundBrush(QColor(255, 255, 255, 200));
    return text;
  }

 private:
  Plot* plot_;
};

const QColor kMeasured[] = {QColor(0x1f, 0x77, 0xb4), QColor(0xd6, 0x27, 0x28),
                            QColor(0x2c, 0xa0, 0x2c), QColor(0x94, 0x67, 0xbd),
                            QColor(0x8c, 0x56, 0x4b), QColor(0xe3, 0x77, 0xc2)};

}  // namespace

QPen measuredPen(int index) {
  return QPen(kMeasured[index % 6], 1.5);
}

QPen modelPen(int index) {
  QPen pen(kMeasured[index % 6].darker(140), 2.0, Qt::DashLine);
  return pen;
}

Plot::Plot(const QString& title, const QString& xLabel, const QString& yLabel, QWidget* parent)
    : QwtPlot(parent) {
  // Compact text, so three plots fit side by side on a laptop screen.
  QwtText titleText(title);
  QFont titleFont = font();
  titleFont.setPointSizeF(titleFont.pointSizeF() * 0.95);
  titleFont.setBold(true);
  titleText.setFont(titleFont);
  setTitle(titleText);
  QFont small = font();
  small.setPointSizeF(small.pointSizeF() * 0.8);
  for (const auto& [axis, label] :
       {std::pair{int{QwtPlot::xBottom}, xLabel}, std::pair{int{QwtPlot::yLeft}, yLabel}}) {
    QwtText axisText(label);
    axisText.setFont(small);
    setAxisTitle(axis, axisText);
    setAxisFont(axis, small);
  }
  setAxisMaxMajor(QwtPlot::xBottom, 5);
  setAxisMaxMajor(QwtPlot::yLeft, 6);
  setCanvasBackground(Qt::white);
  auto* legend = new QwtLegend();
  legend->setMaxColumns(4);
  legend->setFont(small);
  insertLegend(legend, QwtPlot::BottomLegend);
  auto* grid = new QwtPlotGrid();
  grid->setMajorPen(QColor(220, 220, 220), 0, Qt::DotLine);
  grid->attach(this);
  zoomer_ = new ReadoutZoomer(this);
  panner_ = new QwtPlotPanner(canvas());
  panner_->setMouseButton(Qt::MiddleButton);
  setMinimumSize(240, 160);
}

QwtPlotCurve* Plot::find(const QString& name) const {
  for (QwtPlotCurve* c : curves_) {
    if (c->title().text() == name)
      return c;
  }
  return nullptr;
}

void Plot::setCurve(const QString& name, const std::vector<double>& x, const std::vector<double>& y,
                    const QPen& pen) {
  QwtPlotCurve* curve = find(name);
  if (curve == nullptr) {
    curve = new QwtPlotCurve(name);
    curve->setRenderHint(QwtPlotItem::RenderAntialiased);
    curve->attach(this);
    curves_.push_back(curve);
  }
  curve->setPen(pen);
  const int n = static_cast<int>(std::min(x.size(), y.size()));
  curve->setSamples(x.data(), y.data(), n);
  setAxisAutoScale(QwtPlot::xBottom);
  setAxisAutoScale(QwtPlot::yLeft);
  replot();
  zoomer_->setZoomBase(false);
}

void Plot::removeCurve(const QString& name) {
  if (QwtPlotCurve* curve = find(name)) {
    curves_.removeOne(curve);
    curve->detach();
    delete curve;
    replot();
  }
}

void Plot::clearCurves() {
  for (QwtPlotCurve* c : curves_) {
    c->detach();
    delete c;
  }
  curves_.clear();
  replot();
}

QStringList Plot::curveNames() const {
  QStringList names;
  for (const QwtPlotCurve* c : curves_)
    names << c->title().text();
  return names;
}

std::vector<QPointF> Plot::curvePoints(const QString& name) const {
  std::vector<QPointF> points;
  if (const QwtPlotCurve* curve = find(name)) {
    for (size_t i = 0; i < curve->dataSize(); ++i)
      points.push_back(curve->sample(i));
  }
  return points;
}

void Plot::setAxisLabel(int axis, const QString& label) {
  QwtText title = axisTitle(axis);
  title.setText(label);
  setAxisTitle(axis, title);
}

QString Plot::readout(const QPointF& point) const {
  return QString("%1 %2, %3 %4")
      .arg(point.x(), 0, 'g', 4)
      .arg(unitOf(axisTitle(QwtPlot::xBottom).text()))
      .arg(point.y(), 0, 'g', 4)
      .arg(unitOf(axisTitle(QwtPlot::yLeft).text()));
}

bool Plot::exportTo(const QString& path, QString* error) {
  const QString suffix = QFileInfo(path).suffix().toLower();
  if (suffix != "png" && suffix != "svg" && suffix != "pdf") {
    if (error)
      *error = "cannot export to \"" + path + "\": use a .png, .svg or .pdf file name";
    return false;
  }
  const QFileInfo folder(QFileInfo(path).absolutePath());
  if (!folder.isDir() || !folder.isWritable()) {
    if (error)
      *error = "cannot write \"" + path + "\": the folder does not exist or is not writable";
    return false;
  }
  QwtPlotRenderer renderer;
  renderer.setDiscardFlag(QwtPlotRenderer::DiscardBackground, false);
  renderer.renderDocument(this, path, suffix, QSizeF(200, 120), 150);
  if (!QFileInfo::exists(path)) {
    if (error)
      *error = "writing \"" + path + "\" failed";
    return false;
  }
  return true;
}

}  // namespace ats::gui
