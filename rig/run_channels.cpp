#include "rig/run_channels.h"

namespace ats::rig {
namespace {

db::ChannelScaling scalingRecordOf(const daq::ChannelScaling& s) {
  db::ChannelScaling r;
  r.maxdata = s.maxdata;
  r.rangeMinV = s.range.minV;
  r.rangeMaxV = s.range.maxV;
  for (std::size_t k = 0; k < r.polynomial.size(); ++k)
    r.polynomial[k] = s.toVolts.coefficients[k];
  r.polynomialOrigin = s.toVolts.expansionOrigin;
  r.polynomialOrder = s.toVolts.order;
  r.softCalibrated = s.softCalibrated;
  r.sensitivityVPerSi = s.sensor.sensitivityVPerSi;
  r.offsetV = s.sensor.offsetV;
  r.invert = s.sensor.invert;
  return r;
}

nlohmann::json sensorJson(const daq::SensorRecord& s) {
  return {{"serial", s.serial},
          {"model", s.model},
          {"quantity", daq::toString(s.quantity)},
          {"sensitivity_V_per_SI", s.sensitivityVPerSi},
          {"offset_V", s.offsetV},
          {"invert", s.invert},
          {"calibrated", s.calibrationDate},
          {"calibration_due", s.calibrationDueDate}};
}

nlohmann::json channelJson(const daq::ChannelConfig& c) {
  return {{"name", c.name},
          {"role", daq::toString(c.role)},
          {"channel", c.spec.channel},
          {"range", c.spec.range},
          {"aref", daq::toString(c.spec.aref)},
          {"sensor", c.sensorSerial},
          {"threshold_V", c.loopbackThresholdV}};
}

}  // namespace

std::vector<db::ChannelRecord> channelRecordsOf(const daq::RigFile& rig,
                                                const std::vector<daq::ChannelScaling>& scaling) {
  std::vector<db::ChannelRecord> channels;
  channels.reserve(scaling.size());
  for (std::size_t i = 0; i < scaling.size(); ++i) {
    const daq::ChannelScaling& s = scaling[i];
    db::ChannelRecord c;
    c.name = s.name;
    c.role = daq::toString(s.role);
    c.quantity = daq::toString(daq::quantityOf(s.role));
    c.unit = daq::siUnit(daq::quantityOf(s.role));
    c.sensorSerial = i < rig.channels.size() ? rig.channels[i].sensorSerial : std::string();
    c.scaling = scalingRecordOf(s);
    channels.push_back(std::move(c));
  }
  return channels;
}

void fillRaw(std::vector<db::ChannelRecord>& channels,
             const std::vector<std::uint32_t>& interleaved) {
  const std::size_t n = channels.size();
  if (n == 0)
    return;
  const std::size_t scans = interleaved.size() / n;
  for (std::size_t c = 0; c < n; ++c) {
    std::vector<std::uint32_t>& raw = channels[c].raw;
    raw.resize(scans);
    for (std::size_t s = 0; s < scans; ++s)
      raw[s] = interleaved[s * n + c];
  }
}

nlohmann::json rigJson(const daq::RigFile& rig) {
  nlohmann::json channels = nlohmann::json::array();
  for (const auto& c : rig.channels)
    channels.push_back(channelJson(c));
  nlohmann::json sensors = nlohmann::json::array();
  for (const auto& s : rig.sensors)
    sensors.push_back(sensorJson(s));
  const daq::FireLineSpec& line = rig.fire.line;
  return {{"name", rig.name},
          {"path", rig.path},
          {"backend", daq::toString(rig.backend)},
          {"ai",
           {{"device", rig.ai.device},
            {"scan_rate_Hz", rig.ai.scanRateHz},
            {"pretrigger_s", rig.ai.pretriggerS},
            {"posttrigger_s", rig.ai.posttriggerS}}},
          {"channels", channels},
          {"sensors", sensors},
          {"fire_line",
           {{"device", line.device},
            {"subdevice", line.subdevice},
            {"channel", line.channel},
            {"type", line.kind == daq::DigitalLineKind::Dio ? "dio" : "do"},
            {"active", line.activeHigh ? "high" : "low"},
            {"pulse_s", rig.fire.pulseS}}},
          {"limits",
           {{"max_reservoir_pressure_gauge_Pa", rig.limits.maxReservoirPressureGaugePa},
            {"arm_timeout_s", rig.limits.armTimeoutS},
            {"misfire_window_s", rig.limits.misfireWindowS},
            {"baseline_s", rig.limits.baselineS}}},
          {"sim", rig.sim}};
}

}  // namespace ats::rig
