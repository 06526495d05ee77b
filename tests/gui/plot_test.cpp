#include "gui/plot.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <QImage>

#include "tests/db/sample_run.h"
#include "tests/gui/gui_fixture.h"

namespace ats::gui {
namespace {

std::string head(const std::filesystem::path& path, std::size_t bytes) {
  std::ifstream in(path, std::ios::binary);
  std::string text(bytes, '\0');
  in.read(text.data(), static_cast<std::streamsize>(bytes));
  text.resize(static_cast<std::size_t>(in.gcount()));
  return text;
}

class PlotTest : public ::testing::Test {
 protected:
  PlotTest() { test::guiApplication(); }
  db::test::ScratchDir dir_;
};

TEST_F(PlotTest, CurvesAreKeptByNameAndReplacedByName) {
  Plot plot("velocity", "time (ms)", "velocity (ft/s)");
  plot.setCurve("run 1", {0, 1, 2}, {0, 10, 20}, measuredPen(0));
  plot.setCurve("model", {0, 1}, {0, 11}, modelPen(0));
  EXPECT_EQ(plot.curveNames(), QStringList({"run 1", "model"}));
  plot.setCurve("run 1", {0, 5}, {3, 4}, measuredPen(0));
  ASSERT_EQ(plot.curveNames().size(), 2);
  const auto points = plot.curvePoints("run 1");
  ASSERT_EQ(points.size(), 2u);
  EXPECT_EQ(points[1], QPointF(5, 4));
  plot.removeCurve("model");
  EXPECT_EQ(plot.curveNames(), QStringList({"run 1"}));
  plot.clearCurves();
  EXPECT_TRUE(plot.curveNames().isEmpty());
}

TEST_F(PlotTest, TheReadoutCarriesTheAxesUnits) {
  const Plot plot("P2", "time (ms)", "pressure (psig)");
  EXPECT_EQ(plot.readout(QPointF(12.5, 41.25)), "12.5 ms, 41.25 psig");
}

TEST_F(PlotTest, ARetitledAxisKeepsItsFontAndTheReadoutFollowsItsUnit) {
  Plot plot("P2", "time (ms)", "pressure (psig)");
  const QFont compact = plot.axisTitle(QwtPlot::yLeft).font();
  plot.setAxisLabel(QwtPlot::yLeft, "pressure (kPag)");
  EXPECT_EQ(plot.axisTitle(QwtPlot::yLeft).text(), "pressure (kPag)");
  EXPECT_EQ(plot.axisTitle(QwtPlot::yLeft).font(), compact);
  EXPECT_EQ(plot.readout(QPointF(12.5, 284.4)), "12.5 ms, 284.4 kPag");
}

TEST_F(PlotTest, ExportsPngSvgAndPdf) {
  Plot plot("velocity", "time (ms)", "velocity (ft/s)");
  plot.resize(640, 400);
  plot.setCurve("run 1", {0, 1, 2, 3}, {0, 5, 15, 22}, measuredPen(0));
  const std::filesystem::path folder = std::filesystem::path(dir_.path()).parent_path();
  QString error;
  const auto png = folder / "v.png";
  ASSERT_TRUE(plot.exportTo(QString::fromStdString(png.string()), &error)) << error.toStdString();
  const QImage image(QString::fromStdString(png.string()));
  EXPECT_FALSE(image.isNull());
  EXPECT_GT(image.width(), 100);
  const auto svg = folder / "v.svg";
  ASSERT_TRUE(plot.exportTo(QString::fromStdString(svg.string()), &error)) << error.toStdString();
  EXPECT_NE(head(svg, 400).find("<svg"), std::string::npos);
  const auto pdf = folder / "v.pdf";
  ASSERT_TRUE(plot.exportTo(QString::fromStdString(pdf.string()), &error)) << error.toStdString();
  EXPECT_EQ(head(pdf, 4), "%PDF");
}

TEST_F(PlotTest, AnUnknownFormatOrAMissingFolderIsRefusedWithTheReason) {
  Plot plot("velocity", "time (ms)", "velocity (ft/s)");
  QString error;
  EXPECT_FALSE(plot.exportTo("plot.bmp", &error));
  EXPECT_TRUE(error.contains(".png")) << error.toStdString();
  EXPECT_FALSE(plot.exportTo("/nonexistent-folder/plot.png", &error));
  EXPECT_TRUE(error.contains("/nonexistent-folder")) << error.toStdString();
}

}  // namespace
}  // namespace ats::gui
