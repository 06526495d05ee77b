#pragma once

#include <vector>

#include <QObject>
#include <QString>

/// The units the GUI shows numbers in (issue 7 §5). Inside everything is SI; the screens convert
/// at their edge through this one table (the factors are model/units.h). The lab's units (psi,
/// in, ft/s, g) are the default; SI (kPa, mm, m/s, m/s²) is the other choice. Mass stays in kg
/// and temperature in K in both.
namespace ats::gui {

enum class UnitSystem { Lab, SI };

/// What a number measures, for choosing its display unit.
enum class Quantity {
  GaugePressure,  ///< Pa gauge → psig | kPag
  Pressure,       ///< a pressure difference or rise → psi | kPa
  Velocity,       ///< m/s → ft/s | m/s
  Acceleration,   ///< m/s² → g | m/s²
  Length,         ///< m → in | mm
  Area,           ///< m² → in² | mm²
};

/// `si` in the display unit of `quantity` in `system`.
double fromSi(UnitSystem system, Quantity quantity, double si);
/// The inverse: a value typed in the display unit, in SI.
double toSi(UnitSystem system, Quantity quantity, double shown);
/// The unit's symbol, e.g. "psig", "kPa", "ft/s", "m/s²", "in", "mm".
QString unitSymbol(UnitSystem system, Quantity quantity);
/// "23.0 ft/s (7.01 m/s)": the value in `system` with `decimals` digits, and in the other
/// system beside it in brackets with 3 significant digits (never in exponent form).
QString valueText(UnitSystem system, Quantity quantity, double si, int decimals);

/// `si` in the other system than `system`, 4 significant digits: "101.6 mm", "4.000 in".
QString otherSystemText(UnitSystem system, Quantity quantity, double si);

/// "lab" / "si", as stored in QSettings under `display/units`; parse falls back to Lab.
QString systemKey(UnitSystem system);
UnitSystem systemFromKey(const QString& key);

/// The application's choice. The main window loads and saves it (QSettings `display/units`);
/// the settings screen changes it; every screen that shows numbers listens to `changed` and
/// redraws. Lives on the GUI thread.
class DisplayUnits : public QObject {
  Q_OBJECT
 public:
  static DisplayUnits& instance();

  UnitSystem system() const { return system_; }
  /// Emits `changed` when the system differs from the current one.
  void setSystem(UnitSystem system);

  double fromSi(Quantity quantity, double si) const { return gui::fromSi(system_, quantity, si); }
  QString unit(Quantity quantity) const { return unitSymbol(system_, quantity); }
  QString text(Quantity quantity, double si, int decimals) const {
    return valueText(system_, quantity, si, decimals);
  }
  /// An axis or column title: "velocity (ft/s)".
  QString titled(const QString& what, Quantity quantity) const {
    return what + " (" + unit(quantity) + ")";
  }
  /// Every value of `si` in the display unit.
  std::vector<double> fromSi(Quantity quantity, const std::vector<double>& si) const;

 signals:
  void changed();

 private:
  DisplayUnits() = default;
  UnitSystem system_ = UnitSystem::Lab;
};

}  // namespace ats::gui
