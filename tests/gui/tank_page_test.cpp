#include "gui/tank_page.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <QLabel>
#include <QLineEdit>
#include <QPushButton>

#include "gui/display_units.h"
#include "gui/plot.h"
#include "model/gas.h"
#include "model/tank_test.h"
#include "model/units.h"
#include "tests/db/sample_run.h"
#include "tests/gui/gui_fixture.h"
#include "tests/support/cases.h"

namespace ats::gui {
namespace {

namespace fs = std::filesystem;

class TankPageTest : public ::testing::Test {
 protected:
  QLabel* label(const char* name) { return page_.findChild<QLabel*>(name); }
  QLineEdit* edit(const char* name) { return page_.findChild<QLineEdit*>(name); }
  Plot* plot(const char* name) { return page_.findChild<Plot*>(name); }
  std::size_t points(const char* name) {
    const Plot* p = plot(name);
    if (p == nullptr || p->curveNames().isEmpty()) {
      return 0;
    }
    return p->curvePoints(p->curveNames().front()).size();
  }
  void expectNoResult() {
    for (const char* name : {"energy", "mass", "temperature", "equivalentPressure"}) {
      EXPECT_TRUE(label(name)->text().isEmpty()) << name;
    }
    for (const char* name : {"risePlot", "energyPlot", "massFlowPlot", "temperaturePlot"}) {
      EXPECT_EQ(points(name), 0u) << name;
    }
  }
  void analyseBagA() {
    page_.analyseFile(QString::fromStdString(test::configPath("tank/bag_a_synthetic.tank.csv")));
  }

  // The application first: members are made in declaration order, and the page needs it.
  QApplication& app_ = test::guiApplication();
  TankPage page_;
  db::test::ScratchDir dir_;
};

TEST_F(TankPageTest, HasTheContractWidgetsAndDefaults) {
  EXPECT_NE(page_.findChild<QPushButton*>("browse"), nullptr);
  EXPECT_NE(page_.findChild<QPushButton*>("analyse"), nullptr);
  EXPECT_EQ(edit("tankVolume")->text(), "60");
  EXPECT_EQ(edit("reservoirVolume")->text(), "36.2");
  EXPECT_TRUE(edit("massLoss")->text().isEmpty());
  ASSERT_NE(label("message"), nullptr);
  expectNoResult();
}

TEST_F(TankPageTest, BagACurveGivesTheLibrarysEquivalentPressure) {
  analyseBagA();
  EXPECT_TRUE(label("message")->text().isEmpty()) << label("message")->text().toStdString();

  // The same inputs straight through the library, as `ats tank ... --tank-volume-m3 0.06`.
  model::TankTestInput input;
  input.tankVolumeM3 = 0.060;
  input.reservoirVolumeM3 = 0.0362;
  input.inflatorTemperatureK = 750.0;
  const model::TankTestResult r =
      model::analyzeTankTest(model::readTankCsv(test::configPath("tank/bag_a_synthetic.tank.csv")),
                             model::Gas(model::kPaperAir), input);
  const double psig = units::paToPsi(r.equivalentReservoirPressureGaugePa);
  EXPECT_NEAR(psig, 49.7, 0.1);  // config/README.md

  const QString shown = label("equivalentPressure")->text();
  // In psig, and in kPa (gauge) beside with three significant digits (it is 100–1000 kPa).
  EXPECT_EQ(shown, QString("%1 psig (%2 kPag)")
                       .arg(psig, 0, 'f', 1)
                       .arg(r.equivalentReservoirPressureGaugePa / 1e3, 0, 'f', 0));
  EXPECT_NEAR(shown.section(' ', 0, 0).toDouble(), 49.7, 0.1);
  EXPECT_TRUE(label("energy")->text().endsWith("kJ"));
  EXPECT_TRUE(label("mass")->text().contains(" g"));
  EXPECT_TRUE(label("temperature")->text().startsWith("750 K"));

  for (const char* name : {"risePlot", "energyPlot", "massFlowPlot", "temperaturePlot"}) {
    EXPECT_EQ(points(name), r.curve.size()) << name;
    EXPECT_GT(points(name), 1u) << name;
  }
  // The rise plot is in psi against ms: the synthetic curve rises 30 psi.
  const auto rise = plot("risePlot")->curvePoints("tank rise");
  ASSERT_FALSE(rise.empty());
  EXPECT_NEAR(rise.back().y(), units::paToPsi(r.curve.back().riseGaugePa), 1e-9);
  EXPECT_NEAR(rise.back().x(), r.curve.back().tS * 1e3, 1e-9);
}

TEST_F(TankPageTest, MassLossGivesTheTemperatureByEq5) {
  edit("massLoss")->setText("2.0");
  analyseBagA();
  EXPECT_TRUE(label("message")->text().isEmpty()) << label("message")->text().toStdString();
  EXPECT_TRUE(label("mass")->text().startsWith("2.00 g (measured)"))
      << label("mass")->text().toStdString();
  EXPECT_TRUE(label("temperature")->text().contains("Eq 5"));
}

TEST_F(TankPageTest, MissingFileIsNamedAndClearsTheLastResult) {
  analyseBagA();
  ASSERT_FALSE(label("equivalentPressure")->text().isEmpty());
  const QString missing = QString::fromStdString(dir_.path("no_such.tank.csv"));
  page_.analyseFile(missing);
  EXPECT_TRUE(label("message")->text().contains(missing)) << label("message")->text().toStdString();
  expectNoResult();
}

TEST_F(TankPageTest, MalformedCsvIsNamedAndClearsTheLastResult) {
  const std::string path = dir_.path("bad.tank.csv");
  {
    std::ofstream out(path);
    out << "t_ms,tank_pressure_rise_psig\n0.0,0.0\n1.0,abc\n2.0,3.0\n";
  }
  analyseBagA();
  ASSERT_FALSE(label("equivalentPressure")->text().isEmpty());
  page_.analyseFile(QString::fromStdString(path));
  const QString message = label("message")->text();
  EXPECT_TRUE(message.contains(QString::fromStdString(path))) << message.toStdString();
  EXPECT_TRUE(message.contains("abc")) << message.toStdString();
  expectNoResult();
}

TEST_F(TankPageTest, NonNumericTankVolumeIsRefused) {
  analyseBagA();
  ASSERT_FALSE(label("equivalentPressure")->text().isEmpty());
  edit("tankVolume")->setText("sixty");
  analyseBagA();
  const QString message = label("message")->text();
  EXPECT_TRUE(message.contains("tank volume")) << message.toStdString();
  EXPECT_TRUE(message.contains("sixty")) << message.toStdString();
  expectNoResult();
}

TEST_F(TankPageTest, NonPositiveTankVolumeGetsTheLibrarysMessage) {
  edit("tankVolume")->setText("-5");
  analyseBagA();
  EXPECT_FALSE(label("message")->text().isEmpty());
  expectNoResult();
}

TEST_F(TankPageTest, AnalyseButtonUsesThePathInTheForm) {
  edit("csvPath")->setText(
      QString::fromStdString(test::configPath("tank/bag_a_synthetic.tank.csv")));
  page_.findChild<QPushButton*>("analyse")->click();
  EXPECT_NEAR(label("equivalentPressure")->text().section(' ', 0, 0).toDouble(), 49.7, 0.1);
}

TEST_F(TankPageTest, AUnitSwitchRedrawsTheResultShownWithoutReadingAgain) {
  struct BackToLab {
    ~BackToLab() { DisplayUnits::instance().setSystem(UnitSystem::Lab); }
  } backToLab;
  const std::string csv = dir_.path("tank.csv");
  fs::copy_file(test::configPath("tank/bag_a_synthetic.tank.csv"), csv);
  page_.analyseFile(QString::fromStdString(csv));
  const std::vector<QPointF> lab = plot("risePlot")->curvePoints("tank rise");
  ASSERT_FALSE(lab.empty());
  // The file goes and the form changes; the result shown is still that of the analysis.
  fs::remove(csv);
  edit("tankVolume")->setText("99");
  DisplayUnits::instance().setSystem(UnitSystem::SI);
  EXPECT_TRUE(label("message")->text().isEmpty()) << label("message")->text().toStdString();
  const std::vector<QPointF> si = plot("risePlot")->curvePoints("tank rise");
  ASSERT_EQ(si.size(), lab.size());
  for (std::size_t i = 0; i < si.size(); i += 50)
    EXPECT_NEAR(si[i].y(), lab[i].y() * units::kPascalPerPsi / 1000, 1e-9);
  EXPECT_TRUE(label("equivalentPressure")->text().contains("kPag"));
}

}  // namespace
}  // namespace ats::gui
