// `ats tank TANK.csv --tank-volume-m3 V [--mass-loss-kg M] [--reservoir-volume-m3 VR] [--json]`
// (CLI.md): the inflator tank-test analysis of paper Eqs 1–7.
#include <fstream>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "cli/command.h"
#include "cli/output_file.h"
#include "cli/table.h"
#include "model/error.h"
#include "model/tank_test.h"
#include "model/units.h"

namespace ats::cli {
namespace {

namespace m = ats::model;

struct TankOptions {
  std::string csvPath;
  m::TankTestInput input;
  double massLossKg = 0;
  std::string outPath;
  bool json = false;
};

void writeCurve(const std::string& path, const m::TankTestResult& r) {
  std::ofstream out = openOutputFile(path);
  out << "t_s,tank_rise_gauge_Pa,inflator_energy_J,inflator_mass_flow_kg_s,tank_temperature_K\n";
  for (const auto& p : r.curve) {
    out << p.tS << ',' << p.riseGaugePa << ',' << p.energyJ << ',' << p.massFlowKgS << ','
        << p.tankTemperatureK << '\n';
  }
  finishOutputFile(out, path);
}

nlohmann::json resultJson(const m::TankTestResult& r) {
  return {
      {"peak_tank_rise_gauge_Pa", r.peakRiseGaugePa},
      {"inflator_energy_J", r.inflatorEnergyJ},
      {"inflator_mass_kg", r.inflatorMassKg},
      {"inflator_temperature_K", r.inflatorTemperatureK},
      {"inflator_temperature_from", r.temperatureFromMassLoss ? "mass_loss" : "given"},
      {"peak_tank_temperature_K", r.peakTankTemperatureK},
      {"equivalent_reservoir_pressure_gauge_Pa", r.equivalentReservoirPressureGaugePa},
      {"equivalent_reservoir_pressure_psig", units::paToPsi(r.equivalentReservoirPressureGaugePa)}};
}

void printTable(const TankOptions& o, const m::TankTestResult& r) {
  namespace u = ats::units;
  std::cout << "Tank test: " << o.csvPath
            << " (V_T = " << significant(o.input.tankVolumeM3 * 1e3, 4) << " L)\n";
  Table t;
  t.row({"peak tank pressure rise", significant(r.peakRiseGaugePa / 1e3, 4) + " kPa",
         significant(u::paToPsi(r.peakRiseGaugePa), 4) + " psi", "Eq 2"});
  t.row({"inflator energy E_i", significant(r.inflatorEnergyJ / 1e3, 4) + " kJ", "", "Eq 2"});
  t.row({"inflator gas mass M_i", significant(r.inflatorMassKg * 1e3, 4) + " g", "",
         r.temperatureFromMassLoss ? "measured" : "Eq 4"});
  t.row({"inflator gas temperature T_i", significant(r.inflatorTemperatureK, 4) + " K", "",
         r.temperatureFromMassLoss ? "Eq 5" : "given"});
  t.row({"tank temperature at the peak", significant(r.peakTankTemperatureK, 4) + " K",
         significant(r.peakTankTemperatureK - 273.15, 4) + " °C", "Eq 1a"});
  t.row({"energy-equivalent reservoir",
         significant(r.equivalentReservoirPressureGaugePa / 1e3, 4) + " kPa(g)",
         significant(u::paToPsi(r.equivalentReservoirPressureGaugePa), 4) + " psig",
         "Eq 7, V_R = " + significant(o.input.reservoirVolumeM3 * 1e3, 4) + " L"});
  t.print(std::cout);
}

void runTank(TankOptions& o) {
  const m::TankCurve curve = m::readTankCsv(o.csvPath);
  const m::TankTestResult r = m::analyzeTankTest(curve, m::Gas(m::kPaperAir), o.input);
  if (!o.outPath.empty()) {
    writeCurve(o.outPath, r);
  }
  if (o.json) {
    std::cout << resultJson(r).dump(2) << "\n";
  } else {
    printTable(o, r);
  }
}

}  // namespace

Command addTankCommand(CLI::App& app) {
  auto o = std::make_shared<TankOptions>();
  o->input.reservoirVolumeM3 = 0.0362;    // the ATS reservoir of Table 3
  o->input.inflatorTemperatureK = 750.0;  // MODEL.md §3
  CLI::App* sub = app.add_subcommand(
      "tank",
      "Inflator tank-test analysis (paper Eqs 1-7): energy, mass, temperature, mass flow "
      "and the energy-equivalent ATS reservoir pressure");
  sub->footer(
      "TANK.csv: a header row naming a time column (t_s or t_ms) and a pressure column "
      "with its unit as suffix (_Pa, _kPa, _psi, _psig, _bar); '#' lines are comments. "
      "The rise is taken from the first sample. Air as in the paper's Table 1.");
  sub->add_option("TANK.csv", o->csvPath, "Tank pressure CSV")->required();
  sub->add_option("--tank-volume-m3", o->input.tankVolumeM3, "Tank volume V_T (SAE: 0.06)")
      ->required();
  auto* massLoss = sub->add_option("--mass-loss-kg", o->massLossKg,
                                   "Measured inflator mass loss: gives T_i by Eq 5");
  sub->add_option("--inflator-temperature-K", o->input.inflatorTemperatureK,
                  "Inflator gas temperature T_i when no mass loss is given")
      ->capture_default_str()
      ->excludes(massLoss);
  sub->add_option("--reservoir-volume-m3", o->input.reservoirVolumeM3,
                  "ATS reservoir volume V_R for Eq 7")
      ->capture_default_str();
  sub->add_option("--out", o->outPath, "Write the curves (energy, mass flow, temperature) as CSV");
  sub->add_flag("--json", o->json, "Print the result as one JSON object");
  return {sub, [o, massLoss] {
            if (massLoss->count() > 0) {
              o->input.massLossKg = o->massLossKg;
            }
            runTank(*o);
          }};
}

}  // namespace ats::cli
