#include "tank_curve.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <utility>

#include "error.h"
#include "units.h"

namespace ats::model {
namespace {

// Fritsch–Carlson slopes: harmonic mean of the neighbouring secants where they agree in sign,
// zero at a local extremum, one-sided three-point formula at the ends (clipped the same way).
std::vector<double> monotoneSlopes(const std::vector<double>& t, const std::vector<double>& y) {
  const std::size_t n = t.size();
  std::vector<double> secant(n - 1);
  for (std::size_t i = 0; i + 1 < n; ++i) {
    secant[i] = (y[i + 1] - y[i]) / (t[i + 1] - t[i]);
  }
  std::vector<double> slope(n, 0.0);
  if (n == 2) {
    slope[0] = slope[1] = secant[0];
    return slope;
  }
  for (std::size_t i = 1; i + 1 < n; ++i) {
    if (secant[i - 1] * secant[i] > 0.0) {
      const double w1 = 2.0 * (t[i + 1] - t[i]) + (t[i] - t[i - 1]);
      const double w2 = (t[i + 1] - t[i]) + 2.0 * (t[i] - t[i - 1]);
      slope[i] = (w1 + w2) / (w1 / secant[i - 1] + w2 / secant[i]);
    }
  }
  auto endSlope = [](double h0, double h1, double s0, double s1) {
    double d = ((2.0 * h0 + h1) * s0 - h0 * s1) / (h0 + h1);
    if (d * s0 <= 0.0) {
      d = 0.0;
    } else if (s0 * s1 <= 0.0 && std::fabs(d) > std::fabs(3.0 * s0)) {
      d = 3.0 * s0;
    }
    return d;
  };
  slope[0] = endSlope(t[1] - t[0], t[2] - t[1], secant[0], secant[1]);
  slope[n - 1] = endSlope(t[n - 1] - t[n - 2], t[n - 2] - t[n - 3], secant[n - 2], secant[n - 3]);
  return slope;
}

std::string trim(const std::string& s) {
  const auto first = s.find_first_not_of(" \t\r");
  if (first == std::string::npos) {
    return {};
  }
  return s.substr(first, s.find_last_not_of(" \t\r") - first + 1);
}

std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream stream(line);
  std::string cell;
  while (std::getline(stream, cell, ',')) {
    cells.push_back(trim(cell));
  }
  return cells;
}

bool endsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// Factor from the header's unit suffix to SI, or 0 when the column is not of that kind.
double timeFactor(const std::string& name) {
  if (name.rfind("t", 0) != 0) {
    return 0;
  }
  if (endsWith(name, "_ms")) {
    return 1e-3;
  }
  return endsWith(name, "_s") ? 1.0 : 0.0;
}

double pressureFactor(const std::string& name) {
  static const std::pair<const char*, double> kUnits[] = {{"_kPa", 1e3},
                                                          {"_Pa", 1.0},
                                                          {"_psig", units::kPascalPerPsi},
                                                          {"_psi", units::kPascalPerPsi},
                                                          {"_bar", 1e5}};
  for (const auto& [suffix, factor] : kUnits) {
    if (endsWith(name, suffix)) {
      return factor;
    }
  }
  return 0;
}

double parseNumber(const std::string& cell, const std::string& where) {
  std::size_t used = 0;
  double value = 0;
  try {
    value = std::stod(cell, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != cell.size() || !std::isfinite(value)) {
    throw InputError(where, "'" + cell + "' is not a number",
                     "every data cell of a tank CSV must be a finite decimal number");
  }
  return value;
}

}  // namespace

TankCurve::TankCurve(std::vector<double> timeS, std::vector<double> risePa, std::string source)
    : timeS_(std::move(timeS)), risePa_(std::move(risePa)), source_(std::move(source)) {
  if (timeS_.size() < 2 || timeS_.size() != risePa_.size()) {
    throw InputError(source_, "a tank curve needs at least two samples of time and pressure");
  }
  for (std::size_t i = 1; i < timeS_.size(); ++i) {
    if (!(timeS_[i] > timeS_[i - 1])) {
      throw InputError(source_, "time must increase strictly (sample " + std::to_string(i + 1) +
                                    " is not after sample " + std::to_string(i) + ")");
    }
  }
  slope_ = monotoneSlopes(timeS_, risePa_);
}

std::size_t TankCurve::segment(double tS) const {
  const auto upper = std::upper_bound(timeS_.begin(), timeS_.end(), tS);
  const auto index = static_cast<std::size_t>(upper - timeS_.begin());
  return std::min(std::max<std::size_t>(index, 1), timeS_.size() - 1) - 1;
}

double TankCurve::rise(double tS) const {
  if (tS <= timeS_.front()) {
    return risePa_.front();
  }
  if (tS >= timeS_.back()) {
    return risePa_.back();
  }
  const std::size_t i = segment(tS);
  const double h = timeS_[i + 1] - timeS_[i];
  const double s = (tS - timeS_[i]) / h;
  const double h00 = (1 + 2 * s) * (1 - s) * (1 - s);
  const double h10 = s * (1 - s) * (1 - s);
  const double h01 = s * s * (3 - 2 * s);
  const double h11 = s * s * (s - 1);
  return h00 * risePa_[i] + h10 * h * slope_[i] + h01 * risePa_[i + 1] + h11 * h * slope_[i + 1];
}

double TankCurve::riseRate(double tS) const {
  if (tS <= timeS_.front() || tS >= timeS_.back()) {
    return 0.0;
  }
  const std::size_t i = segment(tS);
  const double h = timeS_[i + 1] - timeS_[i];
  const double s = (tS - timeS_[i]) / h;
  const double d00 = 6 * s * (s - 1) / h;
  const double d10 = (1 - s) * (1 - 3 * s);
  const double d01 = -d00;
  const double d11 = s * (3 * s - 2);
  return d00 * risePa_[i] + d10 * slope_[i] + d01 * risePa_[i + 1] + d11 * slope_[i + 1];
}

TankCurve readTankCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    throw InputError(path, "cannot open the tank CSV", "check the path and its permissions");
  }
  std::string line;
  int lineNumber = 0;
  std::vector<std::string> header;
  while (header.empty() && std::getline(in, line)) {
    ++lineNumber;
    if (!trim(line).empty() && trim(line)[0] != '#') {
      header = splitCsv(line);
    }
  }
  const std::string headerWhere = path + ":" + std::to_string(lineNumber);
  std::size_t timeColumn = header.size();
  std::size_t pressureColumn = header.size();
  double timeScale = 0;
  double pressureScale = 0;
  for (std::size_t c = 0; c < header.size(); ++c) {
    if (timeColumn == header.size() && timeFactor(header[c]) > 0) {
      timeColumn = c;
      timeScale = timeFactor(header[c]);
    } else if (pressureColumn == header.size() && pressureFactor(header[c]) > 0) {
      pressureColumn = c;
      pressureScale = pressureFactor(header[c]);
    }
  }
  if (timeColumn == header.size() || pressureColumn == header.size()) {
    throw InputError(headerWhere, "the header must name a time column and a pressure column",
                     "e.g. `t_ms,tank_pressure_psig`: time units s or ms, pressure units Pa, "
                     "kPa, psi, psig or bar, as the name's suffix");
  }
  std::vector<double> t;
  std::vector<double> p;
  while (std::getline(in, line)) {
    ++lineNumber;
    if (trim(line).empty() || trim(line)[0] == '#') {
      continue;
    }
    const auto cells = splitCsv(line);
    const std::string where = path + ":" + std::to_string(lineNumber);
    if (cells.size() <= std::max(timeColumn, pressureColumn)) {
      throw InputError(where, "expected " + std::to_string(header.size()) + " columns, found " +
                                  std::to_string(cells.size()));
    }
    t.push_back(timeScale *
                parseNumber(cells[timeColumn], where + " (" + header[timeColumn] + ")"));
    p.push_back(pressureScale *
                parseNumber(cells[pressureColumn], where + " (" + header[pressureColumn] + ")"));
  }
  if (!p.empty()) {
    const double initial = p.front();
    for (double& value : p) {
      value -= initial;
    }
  }
  return TankCurve(std::move(t), std::move(p), path);
}

}  // namespace ats::model
