#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "daq/rig_file.h"
#include "model/parameters.h"

/// The shot setup: what a technician enters for one shot (CLI.md's `*.setup.json`, the GUI's
/// form). SI inside; the file's keys carry the unit (`_Pa` gauge, `_m`, `_kg`, `_m2`).
///
/// ```json
/// {
///   "operator": "J. Doe",
///   "rig": "sim.rig.json",                      // relative to the setup file; --rig overrides
///   "bag": {"id": "Bag A #1042", "case": "bag_a_ats.case.json", "leak_area_m2": 0.0},
///   "target": {"name": "small plate", "mass_kg": 28.6, "standoff_m": 0.0},
///   "reservoir": {"pressure_gauge_Pa": 310264, "orifice_diameter_m": 0.0889},
///   "diaphragm": "0.5 mm aluminium", "vents": "sealed",
///   "notes": "", "tags": ["standoff series"]
/// }
/// ```
namespace ats::rig {

struct ShotSetup {
  std::string operatorName;             ///< `operator`
  std::string bagId;                    ///< `bag.id`: which bag is fired (type, lot, number)
  std::string bagCasePath;              ///< `bag.case`: the bag's parameter set, a *.case.json
  std::optional<double> leakAreaM2;     ///< `bag.leak_area_m2`: vents + leakage; unset: the case's
  std::string targetName;               ///< `target.name`
  double targetMassKg = 0;              ///< `target.mass_kg`
  double standoffM = 0;                 ///< `target.standoff_m`
  double reservoirPressureGaugePa = 0;  ///< `reservoir.pressure_gauge_Pa`: the fill setpoint
  double orificeDiameterM = 0;          ///< `reservoir.orifice_diameter_m`
  std::string diaphragm;                ///< `diaphragm`: material and thickness
  std::string vents;                    ///< `vents`: as fitted, in words
  std::string notes;
  std::vector<std::string> tags;
  std::string rigFilePath;    ///< `rig`; empty: the caller's default
  std::string baseDirectory;  ///< where relative paths in the file are resolved
};

/// One thing wrong with a setup, on its field (the setup file's dotted key, e.g.
/// `reservoir.pressure_gauge_Pa`), in words that say what is allowed.
struct FieldProblem {
  std::string field;
  std::string message;
};

/// Reads a setup file. Throws ats::InputError naming the key for an unknown key, a wrong type
/// or a number outside its physical range; text fields may be empty here (validateSetup says
/// which are missing).
ShotSetup loadSetupFile(const std::string& path);
ShotSetup parseSetup(const nlohmann::json& document, const std::string& sourceName,
                     const std::string& baseDirectory);

/// Everything wrong with `setup` for this rig, field by field (empty: the setup is complete and
/// allowed): required text missing, numbers outside their physical range, the setpoint above
/// the rig's maximum (refused, never clamped), a bag case that cannot be loaded. For the GUI's
/// validation as typed, the checklist's "setup complete" item and `ats shot`.
std::vector<FieldProblem> validateSetup(const ShotSetup& setup, const daq::RigLimits& limits);

/// The model case of the shot: the bag's case with the setup's target mass, standoff, reservoir
/// setpoint, orifice and (if given) leak area. Throws ats::InputError naming the setup field.
model::Case caseForSetup(const ShotSetup& setup);

/// Who fires when the setup names nobody: the login name ($USER, else the password entry).
std::string loginName();

/// The setup as stored with the run (RunHeader::setup): the file's keys, paths resolved. The
/// runs browser filters on `bag.id`, `target.name`, `target.standoff_m`,
/// `reservoir.pressure_gauge_Pa`, `reservoir.orifice_diameter_m`.
nlohmann::json setupJson(const ShotSetup& setup);

/// Display texts in the lab's units with SI beside them (ARCHITECTURE.md §4), for the messages
/// and values of the setup checks and the checklist; conversions from model/units.h.
/// `value` with `decimals` digits after the point ("-0" printed as "0", not finite as "—").
std::string fixedText(double value, int decimals);
/// A pressure: "45.0 psig (310.3 kPa)" (`gauge` false: "1.20 psi (8.27 kPa)", for offsets and
/// noise, which are differences).
std::string pressureText(double pa, int psiDecimals = 1, bool gauge = true);
/// An acceleration: "0.50 g (4.90 m/s²)".
std::string accelerationText(double mPerS2, int gDecimals = 2);
/// A length: "3.50 in (88.9 mm)".
std::string lengthText(double m, int inchDecimals = 2);

}  // namespace ats::rig
