#pragma once

#include <array>
#include <cstdint>

namespace ats::daq {

/// Raw → volts as Comedi's `comedi_polynomial_t`: v = Σᵢ cᵢ (raw − origin)ⁱ for i ≤ order (≤ 3).
/// The hardware converter of a range [min, max] with maxdata M is linear: c₀ = min,
/// c₁ = (max − min)/M, origin 0. A soft-calibrated subdevice gets its coefficients from the
/// calibration file (comedi_get_softcal_converter).
struct Polynomial {
  std::array<double, 4> coefficients{};
  double expansionOrigin = 0;
  int order = 1;

  double operator()(std::uint32_t raw) const {
    const double x = static_cast<double>(raw) - expansionOrigin;
    double v = 0;
    for (int i = order; i >= 0; --i)
      v = v * x + coefficients[static_cast<std::size_t>(i)];
    return v;
  }

  /// The linear converter of a range, as comedi_get_hardcal_converter builds it.
  static Polynomial linear(double minV, double maxV, std::uint32_t maxdata) {
    Polynomial p;
    p.coefficients = {minV, (maxV - minV) / static_cast<double>(maxdata), 0, 0};
    p.order = 1;
    return p;
  }
};

}  // namespace ats::daq
