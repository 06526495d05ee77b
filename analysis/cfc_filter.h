#pragma once

#include <string>
#include <vector>

/// The channel frequency class (CFC) filters of SAE J211-1 and ISO 6487 (STANDARDS.md §3.1): a
/// 2-pole Butterworth low-pass run forward then backward (4 poles, zero phase). The two standards
/// differ only in the design frequency: J211 ω_d = 2π·CFC·2.0775, ISO 6487 ω_d = 2π·CFC·25/12.
namespace ats::analysis {

enum class CfcVariant { SaeJ211, Iso6487 };
const char* toString(CfcVariant variant);  ///< "j211", "iso6487"
/// Throws ats::InputError(field, ...) for anything but "j211" / "iso6487".
CfcVariant cfcVariantFrom(const std::string& word, const std::string& field = "--variant");

/// Y[t] = a0 X[t] + a1 X[t−1] + a2 X[t−2] + b1 Y[t−1] + b2 Y[t−2] (J211 naming).
struct CfcCoefficients {
  double a0 = 0, a1 = 0, a2 = 0, b1 = 0, b2 = 0;
};

/// The −3 dB frequency of a class, Hz: 100 (CFC 60), 300 (180), 1000 (600), 1650 (1000).
double cfcCornerHz(int cfc);
/// The lowest sample rate that carries a class: 6 × its −3 dB frequency (5/3·CFC), i.e. 10·CFC:
/// 600 Hz, 1.8 kHz, 6 kHz, 10 kHz (STANDARDS.md §3.1 table).
double cfcMinimumSampleRateHz(int cfc);
/// Throws ats::InputError naming the class, the rate given and the rate needed when `cfc` is
/// not 60, 180, 600 or 1000 or the rate cannot carry it (at 5 kHz: CFC 600 and 1000).
void requireCfcSupported(int cfc, double sampleRateHz);

CfcCoefficients cfcCoefficients(int cfc, double sampleRateHz, CfcVariant variant);

/// The phaseless filter of `x` (sampled at `sampleRateHz`) with the end handling of
/// STANDARDS.md §3.1: each end padded with max(100 samples, 10 ms) of point-reflected data,
/// the first two outputs of each pass set to the mean of that pass's first 10 inputs, forward
/// then backward, then the padding cropped. Returns a new vector; `x` is never altered.
std::vector<double> cfcFilter(const std::vector<double>& x, int cfc, double sampleRateHz,
                              CfcVariant variant);

}  // namespace ats::analysis
