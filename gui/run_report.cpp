// The run's printable report (run_report.h): the content of rig::reportContent
// (rig/report_content.h) laid out on pages with QPainter. Lengths are in points (1/72 in) and
// converted to the device's units once, in pt(), so the same layout prints on a 1200 dpi PDF and
// a 600 dpi printer.
#include "gui/run_report.h"

#include <algorithm>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include <QBuffer>
#include <QByteArray>
#include <QColor>
#include <QFont>
#include <QFontMetricsF>
#include <QPagedPaintDevice>
#include <QPainter>
#include <QPainterPath>
#include <QPdfWriter>
#include <QTextLayout>
#include <QTextOption>

#include "db/atomic_output.h"
#include "model/error.h"
#include "rig/report_content.h"
#include "rig/shot_setup.h"

namespace ats::gui {
namespace {

const QColor kRed(0xc0, 0x39, 0x2b);

/// Bold: a cell of an anomaly row, a warning or a failure.
bool isBold(const rig::ReportRow& row, const rig::ReportCell& cell) {
  return row.anomaly || cell.tone == rig::ReportTone::Warn || cell.tone == rig::ReportTone::Fail;
}

/// A series' pen: solid for the measurement, dashed for the model.
QPen penOf(const rig::ReportSeries& s, double width) {
  QPen pen(QColor(QString::fromStdString(s.colour)), width);
  if (s.dashed)
    pen.setDashPattern({6, 3});
  return pen;
}

/// Text laid out in a given width, wrapping at word boundaries (inside a word only when the word
/// is longer than a line), in the paint device's font metrics.
class WrappedText {
 public:
  WrappedText(const std::string& text, const QFont& font, double width, QPaintDevice* device,
              Qt::Alignment alignment = Qt::AlignLeft)
      : layout_(std::make_unique<QTextLayout>(QString::fromStdString(text), font, device)) {
    QTextOption option(alignment);
    option.setWrapMode(QTextOption::WrapAtWordBoundaryOrAnywhere);
    layout_->setTextOption(option);
    layout_->beginLayout();
    for (QTextLine line = layout_->createLine(); line.isValid(); line = layout_->createLine()) {
      line.setLineWidth(std::max(1.0, width));
      line.setPosition(QPointF(0, height_));
      height_ += line.height();
    }
    layout_->endLayout();
  }
  double height() const { return height_; }
  void draw(QPainter& painter, QPointF at) const { layout_->draw(&painter, at); }

 private:
  std::unique_ptr<QTextLayout> layout_;
  double height_ = 0;
};

/// Lays the report's blocks out on the pages of a device, top to bottom, starting a new page
/// when the next piece does not fit below the last one.
class PageLayout {
 public:
  PageLayout(QPagedPaintDevice& device, QPainter& painter, std::string footer)
      : device_(device),
        painter_(painter),
        dpi_(device.logicalDpiY()),
        width_(device.width()),
        footer_(std::move(footer)) {
    bottom_ = device.height() - pt(kFooterPt);
    drawFooter();
  }

  int pages() const { return pages_; }
  double pt(double points) const { return points * dpi_ / 72.0; }

  QFont font(double points, bool bold = false) const {
    QFont f("DejaVu Sans");
    f.setStyleHint(QFont::SansSerif);
    f.setPointSizeF(points);
    f.setBold(bold);
    // A letter spacing that is not 0 turns the font's ligatures off (QTextEngine), so that "fi"
    // stays two letters in the PDF's text: a reader searching "config" or "firing" finds it.
    f.setLetterSpacing(QFont::AbsoluteSpacing, 0.05);
    return f;
  }

  void title(const std::string& text, const std::vector<std::string>& meta) {
    placeText(text, font(16, true), Qt::black, pt(2));
    for (const auto& line : meta)
      placeText(line, font(9), QColor(0x33, 0x33, 0x33), 0);
  }

  void place(const rig::ReportHeading& h) {
    if (h.startsPage && y_ > 0)
      newPage();
    const WrappedText text(h.text, font(12, true), width_, &device_);
    // Keep a heading with the start of what follows it.
    ensureRoom(pt(12) + text.height() + pt(60));
    y_ += pt(12);
    painter_.setPen(Qt::black);
    text.draw(painter_, {0, y_});
    y_ += text.height() + pt(1.5);
    painter_.setPen(QPen(QColor(0x99, 0x99, 0x99), pt(0.6)));
    painter_.drawLine(QPointF(0, y_), QPointF(width_, y_));
    y_ += pt(4);
  }

  void place(const rig::ReportParagraph& p) {
    placeText(p.text, font(p.footnote ? 7.5 : 9), p.footnote ? QColor(0x55, 0x55, 0x55) : Qt::black,
              pt(4));
  }

  void place(const rig::ReportProblems& p) {
    const double pad = pt(4);
    std::vector<WrappedText> lines;
    lines.emplace_back(p.title, font(9, true), width_ - 2 * pad, &device_);
    for (const auto& item : p.items)
      lines.emplace_back("• " + item, font(9), width_ - 2 * pad, &device_);
    double h = 2 * pad;
    for (const auto& l : lines)
      h += l.height();
    placeWhole(h, pad, font(9), [&](double top) {
      painter_.setPen(QPen(kRed, pt(1.5)));
      painter_.setBrush(QColor(0xfd, 0xec, 0xea));
      painter_.drawRect(QRectF(0, top, width_, h));
      painter_.setBrush(Qt::NoBrush);
      painter_.setPen(Qt::black);
      double y = top + pad;
      for (const auto& l : lines) {
        l.draw(painter_, {pad, y});
        y += l.height();
      }
    });
    y_ += pt(4);
  }

  void place(const rig::ReportTable& t);
  void place(const rig::ReportFigure& figure);

 private:
  static constexpr double kFooterPt = 14;  ///< reserved at the foot of every page
  static constexpr double kCellPadPt = 2.5;

  void newPage() {
    device_.newPage();
    ++pages_;
    y_ = 0;
    drawFooter();
  }
  /// Starts a new page unless `height` fits below the cursor (or the page is still empty).
  void ensureRoom(double height) {
    if (y_ > 0 && y_ + height > bottom_)
      newPage();
  }
  void drawFooter() {
    const WrappedText text(footer_ + " · page " + std::to_string(pages_), font(7), width_, &device_,
                           Qt::AlignRight);
    painter_.setPen(QColor(0x55, 0x55, 0x55));
    text.draw(painter_, {0, device_.height() - text.height()});
  }
  void placeText(const std::string& s, const QFont& f, const QColor& colour, double spaceAfter) {
    const WrappedText text(s, f, width_, &device_);
    painter_.setPen(colour);
    placeWhole(text.height(), 0, f, [&](double top) { text.draw(painter_, {0, top}); });
    y_ += spaceAfter;
  }
  /// What is `height` tall at the cursor: on the next page if it does not fit here but fits a
  /// page; taller than a page, page after page (placeSliced).
  void placeWhole(double height, double firstLine, const QFont& f,
                  const std::function<void(double)>& draw) {
    if (height <= bottom_)
      ensureRoom(height);
    placeSliced(height, firstLine, lineHeight(f), draw, [] {});
  }
  double lineHeight(const QFont& f) const { return QFontMetricsF(f, &device_).height(); }
  /// Draws what is `height` tall from the cursor on, in slices page after page: each slice
  /// clipped to the room left and the drawing shifted up by what the pages before showed, cut
  /// between text lines (`lineHeight` apart, the first `firstLine` below the top), so that
  /// nothing is lost. `draw(top)` paints it all with its top at `top`; `again` repeats what a
  /// new page starts with (a table's headings).
  void placeSliced(double height, double firstLine, double lineHeight,
                   const std::function<void(double)>& draw, const std::function<void()>& again) {
    double shown = 0;
    while (true) {
      const double room = bottom_ - y_;
      double cut = shown + room;
      if (cut < height) {
        const double lines = std::floor((cut - firstLine) / lineHeight);
        if (firstLine + lines * lineHeight > shown)
          cut = firstLine + lines * lineHeight;
      }
      const double slice = std::min(cut, height) - shown;
      const double top = y_;
      painter_.save();
      painter_.setClipRect(QRectF(0, top, width_, slice));
      draw(top - shown);
      painter_.restore();
      y_ = top + slice;
      shown += slice;
      if (shown >= height)
        return;
      newPage();
      again();
    }
  }

  std::vector<double> columnWidths(const rig::ReportTable& t, const QFont& body,
                                   const QFont& bold) const;
  struct LaidOutRow {
    std::vector<WrappedText> texts;
    double height = 0;
    bool heading = false;
  };
  LaidOutRow layoutRow(const rig::ReportRow& row, const std::vector<double>& widths,
                       bool heading) const;
  void drawRow(const LaidOutRow& laid, const rig::ReportRow& row,
               const std::vector<double>& widths);
  void figureAxes(const rig::ReportFigure& figure, const rig::FigureFrame& f);
  void figureCurves(const rig::ReportFigure& figure, const rig::FigureFrame& f,
                    const std::vector<std::vector<std::size_t>>& drawn);
  void figureLegend(const rig::ReportFigure& figure, const rig::FigureFrame& f,
                    const std::vector<std::vector<std::size_t>>& drawn);

  QPagedPaintDevice& device_;
  QPainter& painter_;
  double dpi_;
  double width_;
  double bottom_ = 0;
  double y_ = 0;
  int pages_ = 1;
  std::string footer_;
};

/// Each column as wide as its widest line, the spare width shared equally. When they do not fit,
/// the width is shared max-min fairly: every column narrower than its share keeps its width, and
/// the widest columns (messages, values) share what is left equally and wrap.
std::vector<double> PageLayout::columnWidths(const rig::ReportTable& t, const QFont& body,
                                             const QFont& bold) const {
  const QFontMetricsF bodyMetrics(body, &device_), boldMetrics(bold, &device_);
  const std::size_t n =
      t.header.empty() ? (t.rows.empty() ? 1 : t.rows.front().cells.size()) : t.header.size();
  std::vector<double> natural(n, 0);
  const auto widen = [&](std::size_t i, const QFontMetricsF& metrics, const std::string& text) {
    natural[i] = std::max(natural[i], metrics.horizontalAdvance(QString::fromStdString(text)) +
                                          2 * pt(kCellPadPt) + pt(1));
  };
  for (std::size_t i = 0; i < t.header.size(); ++i)
    widen(i, boldMetrics, t.header[i]);
  for (const auto& r : t.rows)
    for (std::size_t i = 0; i < std::min(n, r.cells.size()); ++i)
      widen(i, isBold(r, r.cells[i]) ? boldMetrics : bodyMetrics, r.cells[i].text);
  double total = 0;
  for (const double w : natural)
    total += w;
  std::vector<double> widths = natural;
  if (total <= width_) {
    for (double& w : widths)
      w += (width_ - total) / static_cast<double>(n);
    return widths;
  }
  std::vector<bool> fixed(n, false);
  double remaining = width_;
  std::size_t open = n;
  for (bool changed = true; changed && open > 0;) {
    changed = false;
    const double share = remaining / static_cast<double>(open);
    for (std::size_t i = 0; i < n; ++i) {
      if (!fixed[i] && natural[i] <= share) {
        fixed[i] = changed = true;
        remaining -= natural[i];
        --open;
      }
    }
  }
  for (std::size_t i = 0; i < n; ++i)
    if (!fixed[i])
      widths[i] = remaining / static_cast<double>(open);
  return widths;
}

/// A row's cells laid out in their columns, and the row's height: the tallest cell.
PageLayout::LaidOutRow PageLayout::layoutRow(const rig::ReportRow& row,
                                             const std::vector<double>& widths,
                                             bool heading) const {
  const double pad = pt(kCellPadPt);
  LaidOutRow laid{{}, 0, heading};
  for (std::size_t i = 0; i < widths.size(); ++i) {
    const rig::ReportCell cell = i < row.cells.size() ? row.cells[i] : rig::ReportCell{};
    laid.texts.emplace_back(cell.text, font(8, heading || isBold(row, cell)), widths[i] - 2 * pad,
                            &device_, cell.numeric ? Qt::AlignRight : Qt::AlignLeft);
    laid.height = std::max(laid.height, laid.texts.back().height());
  }
  laid.height += 2 * pad;
  return laid;
}

void PageLayout::drawRow(const LaidOutRow& laid, const rig::ReportRow& row,
                         const std::vector<double>& widths) {
  using rig::ReportTone;
  const double pad = pt(kCellPadPt);
  double x = 0;
  for (std::size_t i = 0; i < widths.size(); ++i) {
    const ReportTone tone = i < row.cells.size() ? row.cells[i].tone : ReportTone::Plain;
    const QRectF box(x, y_, widths[i], laid.height);
    const QColor fill = laid.heading               ? QColor(0xee, 0xee, 0xee)
                        : row.anomaly              ? QColor(0xf8, 0xd7, 0xda)
                        : tone == ReportTone::Warn ? QColor(0xff, 0xf3, 0xcd)
                        : tone == ReportTone::Fail ? QColor(0xf8, 0xd7, 0xda)
                                                   : QColor(Qt::white);
    painter_.fillRect(box, fill);
    painter_.setPen(QPen(QColor(0xbb, 0xbb, 0xbb), pt(0.5)));
    painter_.drawRect(box);
    painter_.setPen(row.anomaly                ? kRed
                    : tone == ReportTone::Pass ? QColor(0x1b, 0x5e, 0x20)
                                               : QColor(0x11, 0x11, 0x11));
    laid.texts[i].draw(painter_, {x + pad, y_ + pad});
    x += widths[i];
  }
  y_ += laid.height;
}

/// Row by row; a row that does not fit moves to a new page as a whole, under the headings
/// again.
void PageLayout::place(const rig::ReportTable& t) {
  const std::vector<double> widths = columnWidths(t, font(8), font(8, true));
  rig::ReportRow headings;
  for (const auto& h : t.header)
    headings.cells.push_back({h});
  const LaidOutRow headingRow = layoutRow(headings, widths, true);
  if (!t.header.empty()) {
    ensureRoom(headingRow.height + pt(24));
    drawRow(headingRow, headings, widths);
  }
  const double fullPage = bottom_ - (t.header.empty() ? 0 : headingRow.height);
  for (const auto& r : t.rows) {
    const LaidOutRow laid = layoutRow(r, widths, false);
    if (laid.height > fullPage) {  // e.g. a very long note: in slices, under the headings
      const int before = pages_;
      ensureRoom(pt(24));
      if (pages_ != before && !t.header.empty())
        drawRow(headingRow, headings, widths);
      placeSliced(
          laid.height, pt(kCellPadPt), lineHeight(font(8)),
          [&](double top) {
            y_ = top;
            drawRow(laid, r, widths);
          },
          [&] {
            if (!t.header.empty())
              drawRow(headingRow, headings, widths);
          });
      continue;
    }
    const int before = pages_;
    ensureRoom(laid.height);
    if (pages_ != before && !t.header.empty())
      drawRow(headingRow, headings, widths);
    drawRow(laid, r, widths);
  }
  y_ += pt(6);
}

void PageLayout::figureAxes(const rig::ReportFigure& figure, const rig::FigureFrame& f) {
  const QRectF a(f.left, f.top, f.width, f.height);
  painter_.setPen(QPen(QColor(0xe3, 0xe3, 0xe3), pt(0.5)));
  for (const double t : f.x.ticks)
    painter_.drawLine(QPointF(f.sx(t), a.top()), QPointF(f.sx(t), a.bottom()));
  for (const double t : f.y.ticks)
    painter_.drawLine(QPointF(a.left(), f.sy(t)), QPointF(a.right(), f.sy(t)));
  if (f.y.lo < 0 && f.y.hi > 0) {
    painter_.setPen(QPen(QColor(0x88, 0x88, 0x88), pt(0.6)));
    painter_.drawLine(QPointF(a.left(), f.sy(0)), QPointF(a.right(), f.sy(0)));
  }
  if (f.x.lo < 0 && f.x.hi > 0) {  // T0
    painter_.setPen(QPen(QColor(0x88, 0x88, 0x88), pt(0.6), Qt::DotLine));
    painter_.drawLine(QPointF(f.sx(0), a.top()), QPointF(f.sx(0), a.bottom()));
  }
  painter_.setPen(QPen(QColor(0x33, 0x33, 0x33), pt(0.7)));
  painter_.setBrush(Qt::NoBrush);
  painter_.drawRect(a);

  painter_.setFont(font(7));
  painter_.setPen(QColor(0x22, 0x22, 0x22));
  const double tick = pt(3);
  for (const double t : f.x.ticks) {
    painter_.drawLine(QPointF(f.sx(t), a.bottom()), QPointF(f.sx(t), a.bottom() + tick));
    painter_.drawText(QRectF(f.sx(t) - pt(25), a.bottom() + tick, pt(50), pt(10)),
                      Qt::AlignHCenter | Qt::AlignTop,
                      QString::fromStdString(rig::fixedText(t, f.x.decimals)));
  }
  for (const double t : f.y.ticks) {
    painter_.drawLine(QPointF(a.left() - tick, f.sy(t)), QPointF(a.left(), f.sy(t)));
    painter_.drawText(QRectF(a.left() - pt(45), f.sy(t) - pt(5), pt(45) - tick - pt(1), pt(10)),
                      Qt::AlignRight | Qt::AlignVCenter,
                      QString::fromStdString(rig::fixedText(t, f.y.decimals)));
  }
  painter_.setFont(font(8));
  painter_.drawText(QRectF(a.left(), a.bottom() + pt(13), a.width(), pt(11)), Qt::AlignHCenter,
                    QString::fromStdString(figure.xLabel));
  painter_.save();
  painter_.translate(a.left() - pt(40), a.center().y());
  painter_.rotate(-90);
  painter_.drawText(QRectF(-a.height() / 2, -pt(11), a.height(), pt(11)), Qt::AlignHCenter,
                    QString::fromStdString(figure.yLabel));
  painter_.restore();
}

/// The curves, one path a series (plotDecimation draws finite points only), clipped to the
/// plotting area.
void PageLayout::figureCurves(const rig::ReportFigure& figure, const rig::FigureFrame& f,
                              const std::vector<std::vector<std::size_t>>& drawn) {
  painter_.save();
  painter_.setClipRect(QRectF(f.left, f.top, f.width, f.height));
  painter_.setBrush(Qt::NoBrush);
  for (std::size_t k = 0; k < figure.series.size(); ++k) {
    const rig::ReportSeries& s = figure.series[k];
    painter_.setPen(penOf(s, pt(1.0)));
    QPainterPath path;
    for (const std::size_t i : drawn[k]) {
      const QPointF p(f.sx(s.x[i]), f.sy(s.y[i]));
      path.elementCount() == 0 ? path.moveTo(p) : path.lineTo(p);
    }
    painter_.drawPath(path);
  }
  painter_.restore();
}

/// The legend inside the plot, in the corner that hides the fewest drawn points.
void PageLayout::figureLegend(const rig::ReportFigure& figure, const rig::FigureFrame& f,
                              const std::vector<std::vector<std::size_t>>& drawn) {
  const double w = pt(110), rowH = pt(10);
  const double h = rowH * static_cast<double>(figure.series.size()) + pt(4);
  const auto [left, top] = rig::legendCorner(figure, drawn, f, w, h, pt(4));
  const QRectF best(left, top, w, h);
  painter_.setPen(QPen(QColor(0xbb, 0xbb, 0xbb), pt(0.5)));
  painter_.setBrush(QColor(255, 255, 255, 217));
  painter_.drawRect(best);
  painter_.setFont(font(7));
  for (std::size_t k = 0; k < figure.series.size(); ++k) {
    const rig::ReportSeries& s = figure.series[k];
    const double y = best.top() + pt(2) + rowH * (static_cast<double>(k) + 0.5);
    painter_.setPen(penOf(s, pt(1.3)));
    painter_.drawLine(QPointF(best.left() + pt(4), y), QPointF(best.left() + pt(22), y));
    painter_.setPen(QColor(0x22, 0x22, 0x22));
    painter_.drawText(QRectF(best.left() + pt(26), y - rowH / 2, w - pt(28), rowH),
                      Qt::AlignLeft | Qt::AlignVCenter, QString::fromStdString(s.name));
  }
  painter_.setBrush(Qt::NoBrush);
}

void PageLayout::place(const rig::ReportFigure& figure) {
  // The plot: 48 pt of y labels on the left, 30 pt of x labels below, its title as a caption.
  const double height = pt(215), captionH = pt(14);
  ensureRoom(height + captionH);
  const auto drawn = rig::drawnPoints(figure);
  const rig::FigureFrame f = rig::figureFrame(figure, drawn, pt(50), y_ + pt(6),
                                              width_ - pt(50) - pt(8), height - pt(6) - pt(30));
  figureAxes(figure, f);
  figureCurves(figure, f, drawn);
  figureLegend(figure, f, drawn);
  y_ += height;
  const WrappedText caption(figure.title, font(8), width_, &device_, Qt::AlignHCenter);
  painter_.setPen(QColor(0x33, 0x33, 0x33));
  caption.draw(painter_, {0, y_});
  y_ += caption.height() + pt(10);
}

}  // namespace

std::string runReportTitle(const db::RunRecord& run) {
  return rig::reportTitle(run);
}

int paintRunReport(QPagedPaintDevice& device, const db::RunRecord& run,
                   const rig::ShotProducts& products) {
  QPainter painter;
  if (!painter.begin(&device)) {
    throw Error("cannot paint the report of run " + std::to_string(run.id) +
                    ": the output device could not be opened",
                "check that the printer or file is available and try again");
  }
  painter.setRenderHint(QPainter::Antialiasing);
  const rig::ReportDocument doc = rig::reportContent(run, products);
  PageLayout layout(device, painter, doc.title);
  layout.title(doc.title, doc.subtitle);
  for (const rig::ReportBlock& block : doc.blocks)
    std::visit([&](const auto& b) { layout.place(b); }, block);
  painter.end();
  return layout.pages();
}

void writeRunReportPdf(const db::RunRecord& run, const rig::ShotProducts& products,
                       const std::string& path) {
  // Opened first, so that a destination that cannot be written fails before the rendering.
  db::AtomicFile file(path);
  QByteArray bytes;
  {
    QBuffer buffer(&bytes);
    buffer.open(QIODevice::WriteOnly);
    QPdfWriter writer(&buffer);
    writer.setPageSize(QPageSize(QPageSize::A4));
    writer.setPageMargins(QMarginsF(12, 12, 12, 12), QPageLayout::Millimeter);
    writer.setTitle(QString::fromStdString(runReportTitle(run)));
    writer.setCreator(QStringLiteral("ATS Control " ATS_PROJECT_VERSION));
    paintRunReport(writer, run, products);
  }
  file.stream().write(bytes.constData(), bytes.size());
  file.commit();
}

}  // namespace ats::gui
