#pragma once

#include <comedilib.h>

#include "daq/backend.h"

/// The soft calibration of the emulated NI M-series board (SDF_SOFT_CALIBRATED).
///
/// The simulated ADC is slightly off its nominal range, as a real board is: for a range
/// [min, max] with maxdata M the true input voltage of raw count x is
///
///   V(x) = kOffsetFraction·(max − min) + kGain·(min + x·(max − min)/M),
///
/// so the hardcal converter (linear over [min, max]) reads a little wrong and the softcal
/// converter from any calibration file reads exactly. Written as comedilib's polynomial about
/// origin M/2: c0 = kOffsetFraction·(max − min) + kGain·(min + max)/2, c1 = kGain·(max − min)/M.
namespace ats::hw_sim::standin {

inline constexpr double kSoftcalGain = 1.001;
inline constexpr double kSoftcalOffsetFraction = 0.0002;  ///< of the range's span

comedi_polynomial_t softcalToPhysical(const comedi_range& range, lsampl_t maxdata);
comedi_polynomial_t softcalFromPhysical(const comedi_range& range, lsampl_t maxdata);

/// The input voltages at raw 0 and raw maxdata: what the simulated rig's ADC really spans.
daq::VoltageRange calibratedSpan(const comedi_range& range, lsampl_t maxdata);

/// What comedi_parse_calibration_file returns for an existing file: one setting per range of
/// the NI board's AI subdevice 0, all channels, all arefs. Freed by `freeCalibration`.
comedi_calibration_t* makeCalibration();
void freeCalibration(comedi_calibration_t* calibration);

}  // namespace ats::hw_sim::standin
