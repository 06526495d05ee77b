// `ats calibrate-x0 CASE [--set KEY=VALUE]... [--peak-velocity-m-s V] [--json]`: finds the bag's
// x_0 (MODEL.md §5) with which the case reaches a given peak target velocity.
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "cli/command.h"
#include "cli/table.h"
#include "model/calibration.h"
#include "model/case_file.h"
#include "model/units.h"

namespace ats::cli {
namespace {

namespace m = ats::model;

struct CalibrateOptions {
  std::string casePath;
  std::vector<std::string> overrides;
  double peakVelocityMS = m::kCalibratedPeakVelocityMS;
  double loM = 0.005;
  double hiM = 0.3;
  bool json = false;
};

void runCalibrate(const CalibrateOptions& o) {
  const m::Case c = m::loadCase(o.casePath, o.overrides);
  const m::X0Calibration r = m::calibrateX0(c, o.peakVelocityMS, o.loM, o.hiM);
  if (o.json) {
    std::cout << nlohmann::json{{"x0_m", r.x0M},
                                {"peak_target_velocity_m_s", r.peakVelocityMS},
                                {"target_peak_velocity_m_s", o.peakVelocityMS},
                                {"simulations", r.simulations}}
                     .dump(2)
              << "\n";
    return;
  }
  std::cout << "x0_m = " << significant(r.x0M, 6) << " m (" << significant(r.x0M * 100, 4)
            << " cm): peak target velocity " << significant(r.peakVelocityMS, 5) << " m/s ("
            << significant(units::mPerSToFtPerS(r.peakVelocityMS), 4) << " ft/s) for the target "
            << significant(o.peakVelocityMS, 5) << " m/s; Brent root search, " << r.simulations
            << " deployments\n";
}

}  // namespace

Command addCalibrateCommand(CLI::App& app) {
  auto o = std::make_shared<CalibrateOptions>();
  CLI::App* sub = app.add_subcommand(
      "calibrate-x0", "Find the bag's x0 with which a case reaches a peak target velocity");
  sub->add_option("CASE", o->casePath, "Case file (*.case.json)")->required();
  sub->add_option("--set", o->overrides, "Override a case key: KEY=VALUE (repeatable)");
  sub->add_option("--peak-velocity-m-s", o->peakVelocityMS,
                  "Peak target velocity to reach (default: the paper's model value, 23.1 ft/s)")
      ->capture_default_str();
  sub->add_option("--lo-m", o->loM, "Lower end of the x0 search interval")->capture_default_str();
  sub->add_option("--hi-m", o->hiM, "Upper end of the x0 search interval")->capture_default_str();
  sub->add_flag("--json", o->json, "Print the result as one JSON object");
  return {sub, [o] { runCalibrate(*o); }};
}

}  // namespace ats::cli
