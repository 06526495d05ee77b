#include "calibration.h"

#include <cstdlib>
#include <cstring>

#include "board.h"

namespace ats::hw_sim::standin {

comedi_polynomial_t softcalToPhysical(const comedi_range& range, lsampl_t maxdata) {
  const double span = range.max - range.min;
  comedi_polynomial_t p{};
  p.order = 1;
  p.expansion_origin = static_cast<double>(maxdata) / 2.0;
  p.coefficients[0] = kSoftcalOffsetFraction * span + kSoftcalGain * (range.min + range.max) / 2.0;
  p.coefficients[1] = kSoftcalGain * span / static_cast<double>(maxdata);
  return p;
}

comedi_polynomial_t softcalFromPhysical(const comedi_range& range, lsampl_t maxdata) {
  const comedi_polynomial_t to = softcalToPhysical(range, maxdata);
  comedi_polynomial_t p{};
  p.order = 1;
  p.expansion_origin = to.coefficients[0];
  p.coefficients[0] = to.expansion_origin;
  p.coefficients[1] = 1.0 / to.coefficients[1];
  return p;
}

daq::VoltageRange calibratedSpan(const comedi_range& range, lsampl_t maxdata) {
  const comedi_polynomial_t p = softcalToPhysical(range, maxdata);
  const double m = static_cast<double>(maxdata);
  return {p.coefficients[0] + p.coefficients[1] * (0.0 - p.expansion_origin),
          p.coefficients[0] + p.coefficients[1] * (m - p.expansion_origin)};
}

comedi_calibration_t* makeCalibration() {
  const DeviceModel board = analogBoard(BoardProfile::NiMSeries);
  const SubdeviceModel& ai = board.subdevices[0];
  const std::size_t n = ai.ranges.size();

  auto* c = static_cast<comedi_calibration_t*>(std::calloc(1, sizeof(comedi_calibration_t)));
  c->driver_name = strdup(board.driver.c_str());
  c->board_name = strdup(board.board.c_str());
  c->num_settings = static_cast<unsigned>(n);
  c->settings = static_cast<comedi_calibration_setting_t*>(
      std::calloc(n, sizeof(comedi_calibration_setting_t)));
  for (std::size_t i = 0; i < n; ++i) {
    comedi_calibration_setting_t& s = c->settings[i];
    s.subdevice = 0;
    s.channels = nullptr;  // num_channels 0: every channel
    s.num_channels = 0;
    s.ranges = static_cast<unsigned*>(std::calloc(1, sizeof(unsigned)));
    s.ranges[0] = static_cast<unsigned>(i);
    s.num_ranges = 1;
    s.num_arefs = 0;  // every aref
    s.caldacs = nullptr;
    s.num_caldacs = 0;
    s.soft_calibration.to_phys =
        static_cast<comedi_polynomial_t*>(std::calloc(1, sizeof(comedi_polynomial_t)));
    *s.soft_calibration.to_phys = softcalToPhysical(ai.ranges[i], ai.maxdata);
    s.soft_calibration.from_phys =
        static_cast<comedi_polynomial_t*>(std::calloc(1, sizeof(comedi_polynomial_t)));
    *s.soft_calibration.from_phys = softcalFromPhysical(ai.ranges[i], ai.maxdata);
  }
  return c;
}

void freeCalibration(comedi_calibration_t* c) {
  if (c == nullptr) {
    return;
  }
  for (unsigned i = 0; i < c->num_settings; ++i) {
    comedi_calibration_setting_t& s = c->settings[i];
    std::free(s.channels);
    std::free(s.ranges);
    std::free(s.caldacs);
    std::free(s.soft_calibration.to_phys);
    std::free(s.soft_calibration.from_phys);
  }
  std::free(c->settings);
  std::free(c->driver_name);
  std::free(c->board_name);
  std::free(c);
}

}  // namespace ats::hw_sim::standin
