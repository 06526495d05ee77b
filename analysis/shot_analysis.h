#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cfc_filter.h"
#include "signal.h"

/// What an engineer does with a shot: zero, find T0, filter the way the field does, integrate
/// the target's acceleration to velocity and displacement, and read the peaks and phases.
namespace ats::analysis {

/// A shot's channels in engineering units (SI, pressures gauge), one value per scan, as scaled
/// from the raw record. Empty vectors for channels the shot lacks.
struct ShotData {
  double sampleRateHz = 0;
  std::size_t pretriggerScans = 0;
  std::optional<std::size_t> fireScan;
  std::vector<double> reservoirPressurePa;  ///< P1
  std::vector<double> bagPressurePa;        ///< P2
  std::vector<double> accelerationMS2;      ///< target, + away from the bag
  double targetMassKg = 0;                  ///< from the setup, 0 if unknown
};

struct AnalysisOptions {
  int cfc = 180;  ///< acceleration class for the integration (SAE J211 practice)
  CfcVariant variant = CfcVariant::SaeJ211;
  int pressureCfc = 180;        ///< class for the pressure metrics
  double offsetWindowS = 0.05;  ///< the zero window: the last part of the pre-trigger
  T0Options t0;
};

/// Metrics of a shot, SI; times from T0. Absent when the data do not show them.
struct ShotMetrics {
  double peakTargetVelocityMS = 0;
  double timeOfPeakTargetVelocityS = 0;
  double peakAccelerationMS2 = 0;
  double timeOfPeakAccelerationS = 0;
  double peakTargetKineticEnergyJ = 0;  ///< ½ M v² at the peak velocity (0 without a mass)
  double reservoirPressureAtT0Pa = 0;   ///< P1 gauge at T0
  double reservoirDecayTimeS = 0;       ///< time for P1 to fall to 1/e of its value at T0
  std::optional<double> punchOutPeakPa, punchOutTimeS;               ///< the first P2 peak
  std::optional<double> overexpansionMinimumPa, overexpansionTimeS;  ///< P2's dip after it
  std::optional<double> membranePeakPa, membraneTimeS;  ///< the final pressurization peak
  std::optional<double> mergeTimeS;  ///< P1 and P2 within 2 % of P1(T0) of each other from here
};

/// Everything derived from one shot; raw data are never altered.
struct ShotAnalysis {
  AnalysisOptions options;
  double sampleRateHz = 0;
  std::optional<std::size_t> fireScan;  ///< as in the shot data
  double targetMassKg = 0;              ///< as in the shot data (0: unknown)
  Offset p1Offset, p2Offset, accelerationOffset;
  T0Result t0;
  std::vector<double> timeS;  ///< from T0, one per scan
  /// Filtered at pressureCfc; P2 zeroed on the offset window. P1 is not: the reservoir is
  /// charged during the pre-trigger, so its zero is the sensor record's (p1Offset is its
  /// pre-trigger level and noise figure, reported but not removed).
  std::vector<double> p1Pa, p2Pa;
  std::vector<double> accelerationMS2;  ///< zeroed and filtered at cfc
  std::vector<double> velocityMS;       ///< integrated from T0
  std::vector<double> displacementM;
  ShotMetrics metrics;
};

/// Throws ats::InputError for a class the rate cannot carry, a missing channel or too short a
/// pre-trigger; ats::Error when T0 cannot be found.
ShotAnalysis analyzeShot(const ShotData& shot, const AnalysisOptions& options = {});

/// The metrics as JSON with unit-bearing keys (CLI.md `ats analyze`): at least
/// peak_target_velocity_m_s, time_of_peak_target_velocity_s, t0_s (from the first sample), cfc,
/// variant; plus ft/s beside m/s.
nlohmann::json analysisJson(const ShotAnalysis& analysis);

}  // namespace ats::analysis
