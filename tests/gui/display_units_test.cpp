#include "gui/display_units.h"

#include <gtest/gtest.h>

#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QSignalSpy>

#include "gui/plot.h"
#include "gui/result_view.h"
#include "gui/setup_form.h"
#include "model/case_file.h"
#include "model/units.h"
#include "rig/shot_products.h"
#include "rig/shot_setup.h"
#include "tests/db/sample_run.h"
#include "tests/gui/gui_fixture.h"
#include "tests/support/cases.h"
#include "tests/support/pdf_text.h"
#include "tests/support/simulated_run.h"

namespace ats::gui {
namespace {

/// Switches the application's display units for one test and back to the lab's after it, so
/// that no other test sees SI.
class UnitsSwitch {
 public:
  UnitsSwitch() { test::guiApplication(); }
  ~UnitsSwitch() { DisplayUnits::instance().setSystem(UnitSystem::Lab); }
  void to(UnitSystem system) { DisplayUnits::instance().setSystem(system); }
};

TEST(DisplayUnits, LabUnitsAreTheExactDefinitionsOfPsiInchFootAndG) {
  EXPECT_DOUBLE_EQ(fromSi(UnitSystem::Lab, Quantity::GaugePressure, 6894.757293168361), 1.0);
  EXPECT_DOUBLE_EQ(fromSi(UnitSystem::Lab, Quantity::Length, 0.0254), 1.0);
  EXPECT_DOUBLE_EQ(fromSi(UnitSystem::Lab, Quantity::Velocity, 0.3048), 1.0);
  EXPECT_DOUBLE_EQ(fromSi(UnitSystem::Lab, Quantity::Acceleration, 9.80665), 1.0);
  EXPECT_DOUBLE_EQ(fromSi(UnitSystem::Lab, Quantity::Area, 0.0254 * 0.0254), 1.0);
}

TEST(DisplayUnits, SiShowsKilopascalMillimetreAndMetresPerSecond) {
  EXPECT_DOUBLE_EQ(fromSi(UnitSystem::SI, Quantity::GaugePressure, 344738.0), 344.738);
  EXPECT_DOUBLE_EQ(fromSi(UnitSystem::SI, Quantity::Length, 0.1016), 101.6);
  EXPECT_DOUBLE_EQ(fromSi(UnitSystem::SI, Quantity::Area, 2e-6), 2.0);
  EXPECT_DOUBLE_EQ(fromSi(UnitSystem::SI, Quantity::Velocity, 7.0), 7.0);
  EXPECT_DOUBLE_EQ(fromSi(UnitSystem::SI, Quantity::Acceleration, 9.0), 9.0);
}

TEST(DisplayUnits, ToSiUndoesFromSiForEveryQuantity) {
  for (const UnitSystem system : {UnitSystem::Lab, UnitSystem::SI}) {
    for (const Quantity q : {Quantity::GaugePressure, Quantity::Pressure, Quantity::Velocity,
                             Quantity::Acceleration, Quantity::Length, Quantity::Area}) {
      EXPECT_DOUBLE_EQ(toSi(system, q, fromSi(system, q, 123.456)), 123.456);
    }
  }
}

TEST(DisplayUnits, TextGivesTheOtherSystemBesideWithoutExponents) {
  EXPECT_EQ(valueText(UnitSystem::Lab, Quantity::Length, 0.1016, 2), "4.00 in (102 mm)");
  EXPECT_EQ(valueText(UnitSystem::SI, Quantity::Length, 0.1016, 1), "101.6 mm (4.00 in)");
  // 150 psig is 1034 kPa: three digits, no "1.03e+03".
  EXPECT_EQ(valueText(UnitSystem::Lab, Quantity::GaugePressure, 150 * units::kPascalPerPsi, 1),
            "150.0 psig (1034 kPag)");
  EXPECT_EQ(otherSystemText(UnitSystem::Lab, Quantity::Length, 0.1016), "101.6 mm");
  EXPECT_EQ(otherSystemText(UnitSystem::SI, Quantity::Velocity, 7.0), "22.97 ft/s");
}

TEST(DisplayUnits, TheChoiceIsStoredByKeyAndAnUnknownKeyIsTheLabs) {
  EXPECT_EQ(systemFromKey(systemKey(UnitSystem::SI)), UnitSystem::SI);
  EXPECT_EQ(systemFromKey(systemKey(UnitSystem::Lab)), UnitSystem::Lab);
  EXPECT_EQ(systemFromKey("imperial?"), UnitSystem::Lab);
}

TEST(DisplayUnits, ChangedIsSignalledOnlyForARealChange) {
  UnitsSwitch units;
  QSignalSpy changed(&DisplayUnits::instance(), &DisplayUnits::changed);
  units.to(UnitSystem::Lab);
  EXPECT_EQ(changed.count(), 0);
  units.to(UnitSystem::SI);
  EXPECT_EQ(changed.count(), 1);
}

class SetupFormUnits : public ::testing::Test {
 protected:
  SetupFormUnits()
      : rig_(daq::loadRigFile(test::configPath("sim.rig.json"))),
        setup_(rig::loadSetupFile(test::configPath("bag_a_ats.setup.json"))) {
    setup_.operatorName = "ci";  // the shipped setup leaves it to the login name
  }

  daq::RigFile rig_;
  rig::ShotSetup setup_;
  UnitsSwitch units_;
};

TEST_F(SetupFormUnits, SwitchingToSiRewritesTheTypedValuesAndKeepsTheSetup) {
  SetupForm form(rig_, setup_);
  ASSERT_TRUE(form.valid());
  const rig::ShotSetup before = form.setup();
  auto* standoff = form.findChild<QLineEdit*>("standoff");
  auto* pressure = form.findChild<QLineEdit*>("pressure");
  ASSERT_TRUE(standoff && pressure);
  EXPECT_DOUBLE_EQ(standoff->text().toDouble(), setup_.standoffM / units::kMetrePerInch);

  units_.to(UnitSystem::SI);
  EXPECT_NEAR(standoff->text().toDouble(), setup_.standoffM * 1000, 1e-3);
  EXPECT_NEAR(pressure->text().toDouble(), setup_.reservoirPressureGaugePa / 1000, 1e-3);
  // Shown with six significant digits (310.264 kPa for 45 psig), kept exact.
  const rig::ShotSetup after = form.setup();
  EXPECT_EQ(after.standoffM, before.standoffM);
  EXPECT_EQ(after.reservoirPressureGaugePa, before.reservoirPressureGaugePa);
  EXPECT_EQ(after.orificeDiameterM, before.orificeDiameterM);
  EXPECT_TRUE(form.valid()) << (form.problems().empty() ? std::string()
                                                        : form.problems().front().message);

  // What is typed now is millimetres: 50 mm is 50 mm, and the other system shows inches.
  standoff->setText("50");
  EXPECT_NEAR(form.setup().standoffM, 0.050, 1e-12);
  EXPECT_EQ(form.findChild<QLabel*>("standoffSi")->text(), "= 1.969 in");
}

TEST_F(SetupFormUnits, ASetupAtTheRigLimitStaysAtItAcrossUnitSwitches) {
  const double limitPa = rig_.limits.maxReservoirPressureGaugePa;  // 100 psig
  setup_.reservoirPressureGaugePa = limitPa;
  SetupForm form(rig_, setup_);
  ASSERT_TRUE(form.valid());
  for (const UnitSystem system : {UnitSystem::SI, UnitSystem::Lab, UnitSystem::SI}) {
    units_.to(system);
    EXPECT_EQ(form.setup().reservoirPressureGaugePa, limitPa);
    EXPECT_TRUE(form.valid()) << (form.problems().empty() ? std::string()
                                                          : form.problems().front().message);
  }
  // The limit shown is one the rig accepts: 689.4757 kPag is shown as ≤ 689.4, not 689.5.
  auto* pressure = form.findChild<QLineEdit*>("pressure");
  ASSERT_NE(pressure, nullptr);
  EXPECT_TRUE(pressure->toolTip().contains("689.4 kPag")) << pressure->toolTip().toStdString();
  // Typed anew, the text is read as typed.
  pressure->setText("689.4");
  EXPECT_NEAR(form.setup().reservoirPressureGaugePa, 689400, 1e-6);
  EXPECT_TRUE(form.valid());
}

TEST_F(SetupFormUnits, ARefusedValueStaysRefusedInTheOtherUnits) {
  SetupForm form(rig_, setup_);
  auto* pressure = form.findChild<QLineEdit*>("pressure");
  pressure->setText("150");  // psig: above the rig's 100 psig
  ASSERT_FALSE(form.valid());
  units_.to(UnitSystem::SI);
  EXPECT_NEAR(pressure->text().toDouble(), 150 * units::kPascalPerPsi / 1000, 1e-2);
  EXPECT_FALSE(form.valid());
  EXPECT_FALSE(form.findChild<QLabel*>("pressureError")->text().isEmpty());
}

TEST(ResultViewUnits, TheResultIsRedrawnInTheNewUnits) {
  UnitsSwitch units;
  const db::RunRecord run = test::simulatedRun(3);
  ShotResult result;
  result.record = run;
  result.products =
      rig::computeProducts(run, model::loadCase(test::configPath("bag_a_ats.case.json")));
  ASSERT_TRUE(result.products.analysis && result.products.prediction);
  ResultView view;
  view.showResult(result);
  const auto labVelocity = view.velocityPlot()->curvePoints("velocity");
  const auto labP2 = view.pressurePlot()->curvePoints("P2 model");
  const auto labAcceleration = view.accelerationPlot()->curvePoints("acceleration");
  ASSERT_FALSE(labVelocity.empty());

  units.to(UnitSystem::SI);
  const auto siVelocity = view.velocityPlot()->curvePoints("velocity");
  const auto siP2 = view.pressurePlot()->curvePoints("P2 model");
  const auto siAcceleration = view.accelerationPlot()->curvePoints("acceleration");
  ASSERT_EQ(siVelocity.size(), labVelocity.size());
  ASSERT_EQ(siP2.size(), labP2.size());
  for (std::size_t i = 0; i < siVelocity.size(); i += 97) {
    EXPECT_DOUBLE_EQ(siVelocity[i].x(), labVelocity[i].x());
    EXPECT_NEAR(siVelocity[i].y(), labVelocity[i].y() * units::kMetrePerFoot, 1e-9);
  }
  for (std::size_t i = 0; i < siP2.size(); i += 97)
    EXPECT_NEAR(siP2[i].y(), labP2[i].y() * units::kPascalPerPsi / 1000, 1e-9);
  for (std::size_t i = 0; i < siAcceleration.size(); i += 97)
    EXPECT_NEAR(siAcceleration[i].y(), labAcceleration[i].y() * units::kStandardGravity, 1e-9);
  EXPECT_EQ(view.velocityPlot()->axisTitle(QwtPlot::yLeft).text(), "velocity (m/s)");
}

TEST(ResultViewReport, TheShownRunsReportIsSavedAsPdf) {
  test::guiApplication();
  const db::RunRecord run = test::simulatedRun(4);
  ShotResult result;
  result.record = run;
  result.products =
      rig::computeProducts(run, model::loadCase(test::configPath("bag_a_ats.case.json")));
  ResultView view;
  auto* save = view.findChild<QPushButton*>("reportPdf");
  ASSERT_NE(save, nullptr);
  EXPECT_FALSE(save->isEnabled());  // nothing shown yet
  view.showResult(result);
  ASSERT_TRUE(save->isEnabled());
  const db::test::ScratchDir dir;
  const std::string pdf = dir.path("shot.pdf");
  view.askReportPath = [&](const QString&) { return QString::fromStdString(pdf); };
  save->click();
  const std::string text = test::pdfText(pdf);
  EXPECT_NE(text.find("ATS shot report"), std::string::npos) << text.substr(0, 200);
  // The measured peak the report states is the one shown in the metrics.
  EXPECT_NE(text.find(QString::number(units::mPerSToFtPerS(
                                          result.products.analysis->metrics.peakTargetVelocityMS),
                                      'f', 2)
                          .toStdString()),
            std::string::npos);
}

}  // namespace
}  // namespace ats::gui
