// The CSV export (CLI.md "CSV export"): a `# key: value` header block, a header row, one row per
// scan. Numbers are the shortest text that reads back as the same double; a missing value (NaN)
// is an empty cell. The file appears complete or not at all (AtomicFile).
#include "exchange.h"

#include <cmath>
#include <ostream>

#include "atomic_output.h"
#include "exchange_common.h"

namespace ats::db {
namespace {

using exchange::formatShortest;
using exchange::singleLine;

void keyValue(std::ostream& out, const std::string& key, const std::string& value) {
  out << "# " << key << ':' << (value.empty() ? "" : " ") << value << '\n';
}

std::string optionalNumber(const std::optional<double>& value) {
  return value ? formatShortest(*value) : std::string();
}

std::string optionalScan(const std::optional<std::int64_t>& scan) {
  return scan ? std::to_string(*scan) : std::string();
}

/// The scan `t_s` counts from, as RunRecord::timeOfScanS chooses it.
std::string timeZero(const RunRecord& run) {
  if (run.t0Scan) {
    return "t0_scan";
  }
  return run.fireScan ? "fire_scan" : "first_scan";
}

void writeRunKeys(std::ostream& out, const RunRecord& run) {
  const RunHeader& h = run.header;
  keyValue(out, "run_id", std::to_string(run.id));
  keyValue(out, "uuid", singleLine(h.uuid));
  keyValue(out, "started_utc", singleLine(h.startedUtc));
  keyValue(out, "ended_utc", singleLine(run.endedUtc));
  keyValue(out, "operator", singleLine(h.operatorName));
  keyValue(out, "status", toString(run.status));
  keyValue(out, "sample_rate_Hz", formatShortest(h.sampleRateHz));
  keyValue(out, "scans", std::to_string(run.scanCount()));
  keyValue(out, "pretrigger_scans", std::to_string(h.pretriggerScans));
  keyValue(out, "fire_scan", optionalScan(run.fireScan));
  keyValue(out, "fire_scan_source", singleLine(run.fireScanSource));
  keyValue(out, "t0_scan", optionalScan(run.t0Scan));
  keyValue(out, "time_zero", timeZero(run));
  keyValue(out, "tags",
           nlohmann::json(h.tags).dump(-1, ' ', true, nlohmann::json::error_handler_t::replace));
  keyValue(out, "notes", singleLine(h.notes));
}

void writeSetupKeys(std::ostream& out, const exchange::SetupFields& setup) {
  keyValue(out, "bag", singleLine(setup.bag));
  keyValue(out, "target", singleLine(setup.target));
  keyValue(out, "target_mass_kg", optionalNumber(setup.targetMassKg));
  keyValue(out, "standoff_m", optionalNumber(setup.standoffM));
  keyValue(out, "reservoir_pressure_gauge_Pa", optionalNumber(setup.reservoirPressureGaugePa));
  keyValue(out, "orifice_diameter_m", optionalNumber(setup.orificeDiameterM));
}

/// How raw counts became the channel's column (run_record.h ChannelScaling).
void writeScalingKeys(std::ostream& out, const std::string& prefix, const ChannelScaling& s) {
  keyValue(out, prefix + "maxdata", std::to_string(s.maxdata));
  keyValue(out, prefix + "range_V",
           formatShortest(s.rangeMinV) + " " + formatShortest(s.rangeMaxV));
  std::string polynomial;
  for (const double c : s.polynomial) {
    polynomial += (polynomial.empty() ? "" : " ") + formatShortest(c);
  }
  keyValue(out, prefix + "polynomial_V", polynomial);
  keyValue(out, prefix + "polynomial_origin", formatShortest(s.polynomialOrigin));
  keyValue(out, prefix + "polynomial_order", std::to_string(s.polynomialOrder));
  keyValue(out, prefix + "soft_calibrated", s.softCalibrated ? "true" : "false");
  keyValue(out, prefix + "sensitivity_V_per_SI", formatShortest(s.sensitivityVPerSi));
  keyValue(out, prefix + "offset_V", formatShortest(s.offsetV));
  keyValue(out, prefix + "invert", s.invert ? "true" : "false");
}

void writeChannelKeys(std::ostream& out, const ChannelRecord& channel) {
  const std::string prefix = "channel." + singleLine(channel.name) + ".";
  keyValue(out, prefix + "role", singleLine(channel.role));
  keyValue(out, prefix + "quantity", singleLine(channel.quantity));
  keyValue(out, prefix + "unit", singleLine(channel.unit));
  keyValue(out, prefix + "sensor_serial", singleLine(channel.sensorSerial));
  // "raw": the column is the scaling below applied to the ADC counts; "values": the channel
  // arrived as engineering values (an import, a derived channel) and has no scaling.
  keyValue(out, prefix + "record", channel.raw.empty() ? "values" : "raw");
  if (!channel.raw.empty()) {
    writeScalingKeys(out, prefix, channel.scaling);
  }
}

/// `<name>_<unit>`: P1_gauge_Pa (pressures are gauge), ACC_m_s2, FIRE_V, VEL_m_s.
std::string columnName(const ChannelRecord& channel) {
  if (channel.quantity == "pressure" && channel.unit == "Pa") {
    return channel.name + "_gauge_Pa";
  }
  std::string suffix;
  for (const char c : channel.unit) {
    if (c == '/') {
      suffix += '_';
    } else if (c != '^' && c != '(' && c != ')' && c != '*') {
      suffix += c;
    }
  }
  return suffix.empty() ? channel.name : channel.name + "_" + suffix;
}

/// RFC 4180 quoting, for a field holding a comma, a quote or a line break.
std::string csvField(const std::string& text) {
  if (text.find_first_of(",\"\r\n") == std::string::npos) {
    return text;
  }
  std::string quoted = "\"";
  for (const char c : text) {
    quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
  }
  return quoted + "\"";
}

void writeRows(std::ostream& out, const RunRecord& run) {
  out << "t_s";
  for (const ChannelRecord& channel : run.channels) {
    out << ',' << csvField(columnName(channel));
  }
  out << '\n';
  std::string row;
  for (std::size_t scan = 0; scan < run.scanCount(); ++scan) {
    row = formatShortest(run.timeOfScanS(scan));
    for (const ChannelRecord& channel : run.channels) {
      const double value = channel.engineering(scan);
      row += ',';
      row += std::isfinite(value) ? formatShortest(value) : std::string();
    }
    row += '\n';
    out << row;
  }
}

}  // namespace

void exportCsv(const RunRecord& run, const std::string& path) {
  exchange::checkExportable(run, path);
  AtomicFile file(path);
  std::ostream& out = file.stream();
  writeRunKeys(out, run);
  writeSetupKeys(out, exchange::setupFields(run.header.setup));
  for (const ChannelRecord& channel : run.channels) {
    writeChannelKeys(out, channel);
  }
  writeRows(out, run);
  file.commit();
}

}  // namespace ats::db
