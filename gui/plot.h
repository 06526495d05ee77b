#pragma once

#include <vector>

#include <qwt_plot.h>
#include <QPen>
#include <QString>

class QwtPlotCurve;
class QwtPlotZoomer;
class QwtPlotPanner;
class QwtPlotPicker;

namespace ats::gui {

/// A Qwt plot as every screen uses it: curves by name with a legend, box zoom (left drag; right
/// click steps back), pan (middle drag), a cursor readout of x and y in the axes' units, and
/// export to PNG, SVG or PDF.
class Plot : public QwtPlot {
  Q_OBJECT
 public:
  Plot(const QString& title, const QString& xLabel, const QString& yLabel,
       QWidget* parent = nullptr);

  /// Adds the curve `name`, or replaces its data if it exists; rescales the axes.
  void setCurve(const QString& name, const std::vector<double>& x, const std::vector<double>& y,
                const QPen& pen);
  void removeCurve(const QString& name);
  void clearCurves();
  QStringList curveNames() const;
  /// The points of the curve `name` (empty if none), for tests and exports.
  std::vector<QPointF> curvePoints(const QString& name) const;

  /// Retitles an axis ("velocity (m/s)") in the plot's compact font; the readout takes the unit
  /// in brackets from it.
  void setAxisLabel(int axis, const QString& label);
  /// The cursor readout at a point in plot coordinates, e.g. "12.3 ms, 21.0 ft/s", in the units
  /// of the axis titles.
  QString readout(const QPointF& point) const;

  /// Writes the plot to `path` as PNG, SVG or PDF, chosen by its suffix. Returns false with the
  /// reason in `error` for an unknown suffix or a file that cannot be written.
  bool exportTo(const QString& path, QString* error = nullptr);

 private:
  QwtPlotCurve* find(const QString& name) const;

  QList<QwtPlotCurve*> curves_;
  QwtPlotZoomer* zoomer_ = nullptr;
  QwtPlotPanner* panner_ = nullptr;
};

/// The pens of measured and model curves, so every screen draws them alike.
QPen measuredPen(int index = 0);
QPen modelPen(int index = 0);

}  // namespace ats::gui
