#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "parameters.h"

namespace ats::model {

/// Loads a `*.case.json` file (keys of CLI.md, SI units in the key names), applies `--set`
/// overrides (`KEY=VALUE`, VALUE parsed as JSON, else taken as a string) and validates it.
/// `bag` may be an object or the path of a `*.bag.json` parameter set, relative to the case file;
/// so may `inflator.tank_curve_csv`. Throws InputError naming the key and the allowed range for a
/// missing, unknown, mistyped or out-of-range key.
Case loadCase(const std::string& path, const std::vector<std::string>& overrides = {});

/// The same from a parsed document; relative paths are resolved against `baseDirectory`.
Case parseCase(nlohmann::json document, const std::string& baseDirectory,
               const std::vector<std::string>& overrides = {});

/// One `--set KEY=VALUE` applied to a case document (the key must be a case key).
void applyOverride(nlohmann::json& document, const std::string& assignment);

/// One line per key of the case format, in schema order: the dotted key, its allowed values or
/// range with the unit, and whether it is required or its default. For `--help`.
std::vector<std::string> caseKeyHelp();

}  // namespace ats::model
