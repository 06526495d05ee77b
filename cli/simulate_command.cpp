// `ats simulate CASE [--set KEY=VALUE]... [--out FILE.csv] [--json]` (CLI.md).
#include <cmath>
#include <fstream>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "cli/command.h"
#include "cli/output_file.h"
#include "cli/table.h"
#include "model/case_file.h"
#include "model/error.h"
#include "model/simulation.h"
#include "model/units.h"

namespace ats::cli {
namespace {

using nlohmann::json;
namespace m = ats::model;

struct SimulateOptions {
  std::string casePath;
  std::vector<std::string> overrides;
  std::string csvPath;
  bool json = false;
};

json energyJson(const m::EnergyBudget& e) {
  return {{"released", e.released},
          {"bag_internal", e.bagInternal},
          {"bag_expansion", e.bagExpansion},
          {"vent", e.vent},
          {"target_kinetic", e.targetKinetic},
          {"spine_kinetic", e.spineKinetic},
          {"thorax_damping", e.thoraxDamping},
          {"closure_relative_error", e.closureRelativeError}};
}

json summaryJson(const m::Case& c, const m::Summary& s) {
  return {{"source", c.source == m::Source::Reservoir ? "reservoir" : "inflator"},
          {"t_end_s", c.sim.endTimeS},
          {"peak_target_velocity_m_s", s.peakTargetVelocityMS},
          {"time_of_peak_target_velocity_s", s.timeOfPeakTargetVelocityS},
          {"peak_bag_pressure_gauge_Pa", s.peakBagPressureGaugePa},
          {"time_of_peak_bag_pressure_s", s.timeOfPeakBagPressureS},
          {"energy_J", energyJson(s.finalEnergy)},
          {"max_closure_relative_error", s.maxClosureRelativeError},
          {"steps", s.stats.steps},
          {"rejected_steps", s.stats.rejectedSteps},
          {"rhs_evaluations", s.stats.rhsEvaluations},
          {"wall_time_s", s.wallTimeS}};
}

void writeCsv(const std::string& path, const m::Case& c, const std::vector<m::Sample>& series) {
  std::ofstream out = openOutputFile(path);
  const bool reservoir = c.source == m::Source::Reservoir;
  out << "t_s,p_reservoir_Pa,p_bag_Pa,volume_bag_m3,area_bag_m2,area_contact_m2,x_target_m,"
         "v_target_m_s,a_target_m_s2,T_bag_K,mdot_in_kg_s,mdot_leak_kg_s,F_impingement_N,"
         "E_released_J,E_bag_internal_J,E_bag_expansion_J,E_vent_J,E_target_kinetic_J\n";
  for (const m::Sample& s : series) {
    out << s.tS << ',';
    if (reservoir) {
      out << s.reservoirPressurePa;  // no reservoir with an inflator: the cell stays empty
    }
    out << ',' << s.bagPressurePa << ',' << s.bagVolumeM3 << ',' << s.bagAreaM2 << ','
        << s.contactAreaM2 << ',' << s.targetPositionM << ',' << s.targetVelocityMS << ','
        << s.targetAccelerationMS2 << ',' << s.bagTemperatureK << ',' << s.massFlowInKgS << ','
        << s.massFlowLeakKgS << ',' << s.impingementForceN << ',' << s.energy.released << ','
        << s.energy.bagInternal << ',' << s.energy.bagExpansion << ',' << s.energy.vent << ','
        << s.energy.targetKinetic << '\n';
  }
  finishOutputFile(out, path);
}

std::string percentOf(double part, double whole) {
  return whole > 0 ? significant(100.0 * part / whole, 3) + " %" : "-";
}

void printTable(const SimulateOptions& options, const m::Case& c, const m::Summary& s) {
  namespace u = ats::units;
  std::cout << "ATS deployment model: " << options.casePath << " ("
            << (c.source == m::Source::Reservoir ? "reservoir" : "inflator") << " source"
            << (c.bag.name.empty() ? "" : ", " + c.bag.name) << ")\n";
  Table peaks;
  peaks.row({"peak target velocity", significant(s.peakTargetVelocityMS, 4) + " m/s",
             significant(u::mPerSToFtPerS(s.peakTargetVelocityMS), 4) + " ft/s",
             "at " + significant(s.timeOfPeakTargetVelocityS * 1e3, 4) + " ms"});
  peaks.row({"peak bag pressure", significant(s.peakBagPressureGaugePa / 1e3, 4) + " kPa(g)",
             significant(u::paToPsi(s.peakBagPressureGaugePa), 4) + " psig",
             "at " + significant(s.timeOfPeakBagPressureS * 1e3, 4) + " ms"});
  peaks.print(std::cout);
  const m::EnergyBudget& e = s.finalEnergy;
  std::cout << "energy at " << significant(c.sim.endTimeS * 1e3, 4) << " ms (J, % of released):\n";
  Table energy;
  energy.row({"released", significant(e.released, 5), percentOf(e.released, e.released)});
  energy.row({"bag internal", significant(e.bagInternal, 5), percentOf(e.bagInternal, e.released)});
  energy.row(
      {"bag expansion", significant(e.bagExpansion, 5), percentOf(e.bagExpansion, e.released)});
  energy.row({"vent", significant(e.vent, 5), percentOf(e.vent, e.released)});
  energy.row(
      {"target kinetic", significant(e.targetKinetic, 5), percentOf(e.targetKinetic, e.released)});
  if (c.target.spineMassKg > 0) {
    energy.row(
        {"spine kinetic", significant(e.spineKinetic, 5), percentOf(e.spineKinetic, e.released)});
    energy.row({"thorax damping", significant(e.thoraxDamping, 5),
                percentOf(e.thoraxDamping, e.released)});
  }
  energy.print(std::cout);
  std::cout << "energy closure error: " << significant(s.maxClosureRelativeError, 2)
            << " (largest over the output samples)\n"
            << "solver: " << s.stats.steps << " steps (" << s.stats.rejectedSteps << " rejected), "
            << s.stats.rhsEvaluations << " right-hand-side evaluations, "
            << significant(s.wallTimeS * 1e3, 3) << " ms\n";
}

void runSimulate(const SimulateOptions& options) {
  const m::Case c = m::loadCase(options.casePath, options.overrides);
  const m::SimulationResult result = m::simulate(c);
  if (!options.csvPath.empty()) {
    writeCsv(options.csvPath, c, result.series);
  }
  if (options.json) {
    std::cout << summaryJson(c, result.summary).dump(2) << "\n";
  } else {
    printTable(options, c, result.summary);
    if (!options.csvPath.empty()) {
      std::cout << "time series (" << result.series.size() << " samples): " << options.csvPath
                << "\n";
    }
  }
}

}  // namespace

Command addSimulateCommand(CLI::App& app) {
  auto options = std::make_shared<SimulateOptions>();
  std::string keys;
  for (const auto& line : m::caseKeyHelp()) {
    keys += "  " + line + "\n";
  }
  CLI::App* sub = app.add_subcommand("simulate", "Run the lumped deployment model for one case");
  sub->footer("Case keys (SI, the unit in the name; pressures absolute unless 'gauge'):\n" + keys);
  sub->add_option("CASE", options->casePath, "Case file (*.case.json)")->required();
  sub->add_option("--set", options->overrides, "Override a case key: KEY=VALUE (repeatable)");
  sub->add_option("--out", options->csvPath, "Write the time series to this CSV file");
  sub->add_flag("--json", options->json, "Print the summary as one JSON object");
  return {sub, [options] { runSimulate(*options); }};
}

}  // namespace ats::cli
