#include "gui/display_units.h"

#include <algorithm>
#include <cmath>

#include "model/units.h"

namespace ats::gui {
namespace {

/// How many SI units one display unit is, for each quantity in each system.
double siPerDisplayUnit(UnitSystem system, Quantity quantity) {
  const bool lab = system == UnitSystem::Lab;
  switch (quantity) {
    case Quantity::GaugePressure:
    case Quantity::Pressure:
      return lab ? units::kPascalPerPsi : 1e3;
    case Quantity::Velocity:
      return lab ? units::kMetrePerFoot : 1.0;
    case Quantity::Acceleration:
      return lab ? units::kStandardGravity : 1.0;
    case Quantity::Length:
      return lab ? units::kMetrePerInch : 1e-3;
    case Quantity::Area:
      return lab ? units::kMetrePerInch * units::kMetrePerInch : 1e-6;
  }
  return 1.0;
}

/// `value` with `digits` significant digits, never in exponent form (689 kPa, 7.01 m/s).
QString significant(double value, int digits) {
  const double magnitude = std::abs(value);
  const int decimals = magnitude > 0 && std::isfinite(magnitude)
                           ? std::max(0, digits - 1 - int(std::floor(std::log10(magnitude))))
                           : 0;
  return QString::number(value, 'f', decimals);
}

UnitSystem otherSystem(UnitSystem system) {
  return system == UnitSystem::Lab ? UnitSystem::SI : UnitSystem::Lab;
}

}  // namespace

double fromSi(UnitSystem system, Quantity quantity, double si) {
  return si / siPerDisplayUnit(system, quantity);
}

double toSi(UnitSystem system, Quantity quantity, double shown) {
  return shown * siPerDisplayUnit(system, quantity);
}

QString unitSymbol(UnitSystem system, Quantity quantity) {
  const bool lab = system == UnitSystem::Lab;
  switch (quantity) {
    case Quantity::GaugePressure:
      return lab ? "psig" : "kPag";
    case Quantity::Pressure:
      return lab ? "psi" : "kPa";
    case Quantity::Velocity:
      return lab ? "ft/s" : "m/s";
    case Quantity::Acceleration:
      return lab ? "g" : "m/s²";
    case Quantity::Length:
      return lab ? "in" : "mm";
    case Quantity::Area:
      return lab ? "in²" : "mm²";
  }
  return {};
}

QString valueText(UnitSystem system, Quantity quantity, double si, int decimals) {
  const UnitSystem other = otherSystem(system);
  return QString("%1 %2 (%3 %4)")
      .arg(fromSi(system, quantity, si), 0, 'f', decimals)
      .arg(unitSymbol(system, quantity))
      .arg(significant(fromSi(other, quantity, si), 3))
      .arg(unitSymbol(other, quantity));
}

QString otherSystemText(UnitSystem system, Quantity quantity, double si) {
  const UnitSystem other = otherSystem(system);
  return significant(fromSi(other, quantity, si), 4) + " " + unitSymbol(other, quantity);
}

QString systemKey(UnitSystem system) {
  return system == UnitSystem::Lab ? "lab" : "si";
}

UnitSystem systemFromKey(const QString& key) {
  return key == "si" ? UnitSystem::SI : UnitSystem::Lab;
}

DisplayUnits& DisplayUnits::instance() {
  static DisplayUnits& units = *new DisplayUnits;  // lives as long as the QApplication
  return units;
}

std::vector<double> DisplayUnits::fromSi(Quantity quantity, const std::vector<double>& si) const {
  std::vector<double> shown(si.size());
  const double factor = siPerDisplayUnit(system_, quantity);
  std::transform(si.begin(), si.end(), shown.begin(), [factor](double v) { return v / factor; });
  return shown;
}

void DisplayUnits::setSystem(UnitSystem system) {
  if (system == system_)
    return;
  system_ = system;
  emit changed();
}

}  // namespace ats::gui
