#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "run_record.h"

/// What the CSV and ISO-MME exchanges share: numbers written the same in every locale (the GUI's
/// locale may use a decimal comma) and read back exactly, free text made safe for one line, and
/// the setup fields the exports name.
namespace ats::db::exchange {

/// The shortest text that reads back as the same double, "E" for the exponent: "0.0002",
/// "5000", "-0.1", "1.25E-07"; zero without a sign. For finite values.
std::string formatShortest(double value);
/// At most `decimals` after the point, trailing zeros dropped: (149.99999, 1) → "150".
std::string formatRounded(double value, int decimals);
/// The ISO-MME sample format, printf's "%.9E": "-1.234567890E-01", ten significant digits
/// (finer than any ADC's resolution), so a value written, read and written again is the same
/// text. Zero without a sign; for finite values.
std::string formatScientific(double value);

/// A whole token as a number: blanks around it and a leading '+' allowed, decimal or E notation.
std::optional<double> parseNumber(std::string_view text);
/// A whole token as an integer (blanks around it and a leading '+' allowed).
std::optional<std::int64_t> parseInteger(std::string_view text);

std::string_view trim(std::string_view text);
bool isValidUtf8(std::string_view bytes);
/// Text safe on one line of a text file: invalid UTF-8 bytes as U+FFFD, control characters as
/// spaces, trimmed. Applying it twice changes nothing, which the round trips rely on.
std::string singleLine(std::string_view text);

/// The setup fields the exports name (run_store.h): `bag.id`, `target.name`, `target.mass_kg`,
/// `target.standoff_m`, `reservoir.pressure_gauge_Pa`, `reservoir.orifice_diameter_m`. A key that
/// is missing or of another type is absent.
struct SetupFields {
  std::string bag;
  std::string target;
  std::optional<double> targetMassKg;
  std::optional<double> standoffM;
  std::optional<double> reservoirPressureGaugePa;
  std::optional<double> orificeDiameterM;
};
SetupFields setupFields(const nlohmann::json& setup);

/// Throws ats::Error naming `path` unless the run has a time base (a sample rate > 0) and all
/// its channels have the same number of samples: what both exports need.
void checkExportable(const RunRecord& run, const std::string& path);

}  // namespace ats::db::exchange
