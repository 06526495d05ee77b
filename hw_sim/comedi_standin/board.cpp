#include "board.h"

#include <limits>

namespace ats::hw_sim::standin {
namespace {

// The comedi_check_trigger_* helpers of the kernel (drivers.c). Each returns true on error and
// edits its argument the way the kernel does.

/// Stage 1: keeps only the allowed sources; an error if anything was removed or nothing is left.
bool checkSource(unsigned& source, unsigned allowed) {
  const unsigned original = source;
  source &= allowed;
  return source == TRIG_INVALID || source != original;
}

/// Stage 2: at most one source bit.
bool checkUnique(unsigned source) {
  return (source & (source - 1)) != 0;
}

bool argIs(unsigned& arg, unsigned value) {
  if (arg != value) {
    arg = value;
    return true;
  }
  return false;
}

bool argMin(unsigned& arg, unsigned value) {
  if (arg < value) {
    arg = value;
    return true;
  }
  return false;
}

bool argMax(unsigned& arg, unsigned value) {
  if (arg > value) {
    arg = value;
    return true;
  }
  return false;
}

/// The stop checks of stage 3, written alike in both drivers: TRIG_COUNT runs 1 to `maxCount`
/// scans (upper bound first, as ni_ai_cmdtest checks it), TRIG_NONE takes 0.
bool checkStopArg(comedi_cmd& cmd, unsigned maxCount) {
  if (cmd.stop_src != TRIG_COUNT) {
    return argIs(cmd.stop_arg, 0);
  }
  const bool aboveMax = argMax(cmd.stop_arg, maxCount);
  const bool belowMin = argMin(cmd.stop_arg, 1);
  return aboveMax || belowMin;
}

// --- ni_at_a2150 ---------------------------------------------------------------------------

/// a2150_ai_cmdtest sets no upper bound on a counted run.
constexpr unsigned kA2150MaxScans = std::numeric_limits<unsigned>::max();

/// a2150_ai_check_chanlist: consecutive channels counting up, 1, 2 or 4 of them, a pair starts
/// at 0 or 2, and channels 0/1 and 2/3 share their analog reference.
bool a2150ChanlistInvalid(const comedi_cmd& cmd) {
  const unsigned chan0 = CR_CHAN(cmd.chanlist[0]);
  unsigned aref0 = CR_AREF(cmd.chanlist[0]);
  if (cmd.chanlist_len == 2 && (chan0 == 1 || chan0 == 3)) {
    return true;
  }
  if (cmd.chanlist_len == 3) {
    return true;
  }
  for (unsigned i = 1; i < cmd.chanlist_len; ++i) {
    const unsigned chan = CR_CHAN(cmd.chanlist[i]);
    const unsigned aref = CR_AREF(cmd.chanlist[i]);
    if (chan != chan0 + i) {
      return true;
    }
    if (chan == 2) {
      aref0 = aref;
    }
    if (aref != aref0) {
      return true;
    }
  }
  return false;
}

int a2150CommandTest(const DeviceModel& device, comedi_cmd& cmd) {
  bool err = false;
  err |= checkSource(cmd.start_src, TRIG_NOW | TRIG_EXT);
  err |= checkSource(cmd.scan_begin_src, TRIG_TIMER);
  err |= checkSource(cmd.convert_src, TRIG_NOW);
  err |= checkSource(cmd.scan_end_src, TRIG_COUNT);
  err |= checkSource(cmd.stop_src, TRIG_COUNT | TRIG_NONE);
  if (err) {
    return 1;
  }

  err |= checkUnique(cmd.start_src);
  err |= checkUnique(cmd.stop_src);
  if (err) {
    return 2;
  }

  err |= argIs(cmd.start_arg, 0);
  if (cmd.convert_src == TRIG_TIMER) {
    err |= argMin(cmd.convert_arg, device.aiSpeedNs);
  }
  err |= argMin(cmd.chanlist_len, 1);
  err |= argIs(cmd.scan_end_arg, cmd.chanlist_len);
  err |= checkStopArg(cmd, kA2150MaxScans);
  if (err) {
    return 3;
  }

  if (cmd.scan_begin_src == TRIG_TIMER) {
    err |= argIs(cmd.scan_begin_arg, a2150Period(device.clocksNs, cmd.scan_begin_arg, cmd.flags));
  }
  if (err) {
    return 4;
  }

  if (cmd.chanlist != nullptr && cmd.chanlist_len > 0 && a2150ChanlistInvalid(cmd)) {
    return 5;
  }
  return 0;
}

// --- ni_mio_common (M series) -----------------------------------------------------------------

constexpr unsigned kNiClockNs = 50;            // the 20 MHz timebase
constexpr unsigned kNiMaxScans = 0x01000000U;  // ni_ai_cmdtest max_count (no 611x stages)

/// The PFI-line arguments of TRIG_EXT: the channel capped at 16 plus the allowed flag bits.
unsigned niExternalArg(unsigned arg, unsigned allowedFlags) {
  unsigned channel = CR_CHAN(arg);
  if (channel > 16) {
    channel = 16;
  }
  return channel | (arg & allowedFlags);
}

int niMCommandTest(const DeviceModel& device, comedi_cmd& cmd) {
  bool err = false;
  err |= checkSource(cmd.start_src, TRIG_NOW | TRIG_INT | TRIG_EXT);
  err |= checkSource(cmd.scan_begin_src, TRIG_TIMER | TRIG_EXT);
  err |= checkSource(cmd.convert_src, TRIG_TIMER | TRIG_EXT);
  err |= checkSource(cmd.scan_end_src, TRIG_COUNT);
  err |= checkSource(cmd.stop_src, TRIG_COUNT | TRIG_NONE);
  if (err) {
    return 1;
  }

  err |= checkUnique(cmd.start_src);
  err |= checkUnique(cmd.scan_begin_src);
  err |= checkUnique(cmd.convert_src);
  err |= checkUnique(cmd.stop_src);
  if (err) {
    return 2;
  }

  switch (cmd.start_src) {
    case TRIG_NOW:
    case TRIG_INT:
      err |= argIs(cmd.start_arg, 0);
      break;
    case TRIG_EXT:
      err |= argIs(cmd.start_arg, niExternalArg(cmd.start_arg, CR_INVERT | CR_EDGE));
      break;
    default:
      break;
  }
  if (cmd.scan_begin_src == TRIG_TIMER) {
    err |= argMin(cmd.scan_begin_arg, device.aiSpeedNs * cmd.chanlist_len);
    err |= argMax(cmd.scan_begin_arg, kNiClockNs * 0xffffffU);
  } else {
    err |= argIs(cmd.scan_begin_arg, niExternalArg(cmd.scan_begin_arg, CR_INVERT | CR_EDGE));
  }
  if (cmd.convert_src == TRIG_TIMER) {
    err |= argMin(cmd.convert_arg, device.aiSpeedNs);
    err |= argMax(cmd.convert_arg, kNiClockNs * 0xffffU);
  } else {
    err |= argIs(cmd.convert_arg, niExternalArg(cmd.convert_arg, CR_ALT_FILTER | CR_INVERT));
  }
  err |= argIs(cmd.scan_end_arg, cmd.chanlist_len);
  err |= checkStopArg(cmd, kNiMaxScans);
  if (err) {
    return 3;
  }

  if (cmd.scan_begin_src == TRIG_TIMER) {
    err |= argIs(cmd.scan_begin_arg, niRoundPeriod(cmd.scan_begin_arg, kNiClockNs, cmd.flags));
  }
  if (cmd.convert_src == TRIG_TIMER) {
    err |= argIs(cmd.convert_arg, niRoundPeriod(cmd.convert_arg, kNiClockNs, cmd.flags));
    if (cmd.scan_begin_src == TRIG_TIMER &&
        cmd.scan_begin_arg < cmd.convert_arg * cmd.scan_end_arg) {
      cmd.scan_begin_arg = cmd.convert_arg * cmd.scan_end_arg;
      err = true;
    }
  }
  if (err) {
    return 4;
  }
  // ni_ai_cmdtest has no stage 5: any channel list the kernel's range checks accept is valid.
  return 0;
}

comedi_range volts(double min, double max) {
  return comedi_range{min, max, UNIT_volt};
}

SubdeviceModel digitalSubdevice(int type, unsigned channels) {
  SubdeviceModel s;
  s.type = type;
  s.channels = channels;
  s.maxdata = 1;
  s.ranges = {volts(0, 1)};  // the kernel's range_digital
  s.maxChanlist = channels;
  switch (type) {
    case COMEDI_SUBD_DI:
      s.flags = SDF_READABLE;
      break;
    case COMEDI_SUBD_DO:
      s.flags = SDF_WRITABLE;
      break;
    default:
      s.flags = SDF_READABLE | SDF_WRITABLE;
      break;
  }
  return s;
}

}  // namespace

unsigned a2150Period(const std::vector<unsigned>& clocksNs, unsigned periodNs, unsigned flags) {
  // The least upper and greatest lower bound among clock × 2^i, starting from the slowest and
  // the fastest setting, as a2150_get_timing does.
  const std::size_t n = clocksNs.size();
  unsigned lub = clocksNs[0] * 8;
  unsigned glb = clocksNs[n - 1];
  unsigned period = periodNs;
  if (period < glb) {
    period = glb;
  }
  if (period > lub) {
    period = lub;
  }
  for (unsigned shift = 0; shift < 4; ++shift) {
    for (std::size_t j = 0; j < n; ++j) {
      const unsigned candidate = clocksNs[j] << shift;
      if (candidate < lub && candidate >= period) {
        lub = candidate;
      }
      if (candidate > glb && candidate <= period) {
        glb = candidate;
      }
    }
  }
  switch (flags & CMDF_ROUND_MASK) {
    case CMDF_ROUND_UP:
      return lub;
    case CMDF_ROUND_DOWN:
      return glb;
    case CMDF_ROUND_NEAREST:
    default:
      return (lub - period < period - glb) ? lub : glb;
  }
}

unsigned niRoundPeriod(unsigned ns, unsigned clockNs, unsigned flags) {
  unsigned divider = 0;
  switch (flags & CMDF_ROUND_MASK) {
    case CMDF_ROUND_UP:
      divider = (ns + clockNs - 1) / clockNs;
      break;
    case CMDF_ROUND_DOWN:
      divider = ns / clockNs;
      break;
    case CMDF_ROUND_NEAREST:
    default:
      divider = (ns + clockNs / 2) / clockNs;
      break;
  }
  return clockNs * divider;
}

DeviceModel analogBoard(BoardProfile profile) {
  DeviceModel d;
  if (profile == BoardProfile::NiMSeries) {
    d.driver = "ni_pcimio";
    d.board = "pci-6221";
    d.aiSpeedNs = 4000;  // 250 kS/s aggregate

    SubdeviceModel ai;
    ai.type = COMEDI_SUBD_AI;
    ai.flags = SDF_READABLE | SDF_GROUND | SDF_COMMON | SDF_DIFF | SDF_OTHER | SDF_LSAMPL |
               SDF_SOFT_CALIBRATED | SDF_CMD_READ;
    ai.channels = 16;
    ai.maxdata = 0xffff;
    ai.ranges = {volts(-10, 10), volts(-5, 5), volts(-1, 1), volts(-0.2, 0.2)};
    ai.maxChanlist = 512;
    ai.command = CommandKind::NiMSeries;
    ai.hasPoll = true;

    SubdeviceModel ao;
    ao.type = COMEDI_SUBD_AO;
    ao.flags = SDF_READABLE | SDF_WRITABLE | SDF_GROUND;
    ao.channels = 2;
    ao.maxdata = 0xffff;
    ao.ranges = {volts(-10, 10)};
    ao.maxChanlist = 2;

    SubdeviceModel dio = digitalSubdevice(COMEDI_SUBD_DIO, 32);  // M series: per-line direction

    d.subdevices = {ai, ao, dio};
    d.readSubdevice = 0;
    return d;
  }

  d.driver = "ni_at_a2150";
  if (profile == BoardProfile::A2150C) {
    d.board = "at-a2150c";
    d.clocksNs = {31250, 22676, 20833, 19531};
    d.aiSpeedNs = 19531;
  } else {
    d.board = "at-a2150s";
    d.clocksNs = {62500, 50000, 41667};
    d.aiSpeedNs = 41667;
  }
  SubdeviceModel ai;
  ai.type = COMEDI_SUBD_AI;
  ai.flags = SDF_READABLE | SDF_GROUND | SDF_OTHER | SDF_CMD_READ;
  ai.channels = 4;
  ai.maxdata = 0xffff;
  ai.ranges = {volts(-2.828, 2.828)};
  ai.maxChanlist = 4;
  ai.command = CommandKind::A2150;
  ai.hasPoll = false;
  d.subdevices = {ai};
  d.readSubdevice = 0;
  return d;
}

DeviceModel digitalCard(daq::DigitalLineKind kind, int subdevices) {
  DeviceModel d;
  const int count = subdevices < 1 ? 1 : subdevices;
  if (kind == daq::DigitalLineKind::Dio) {
    d.driver = "8255";
    d.board = "8255";
    SubdeviceModel port = digitalSubdevice(COMEDI_SUBD_DIO, 24);
    port.directionGroups = {8, 8, 4, 4};
    d.subdevices.assign(static_cast<std::size_t>(count), port);
  } else {
    d.driver = "pcl730";
    d.board = "pcl730";
    d.subdevices.assign(static_cast<std::size_t>(count), digitalSubdevice(COMEDI_SUBD_DO, 16));
  }
  return d;
}

int commandTest(const DeviceModel& device, const SubdeviceModel& subdevice, comedi_cmd& cmd) {
  switch (subdevice.command) {
    case CommandKind::A2150:
      return a2150CommandTest(device, cmd);
    case CommandKind::NiMSeries:
      return niMCommandTest(device, cmd);
    case CommandKind::None:
      break;
  }
  return 1;
}

}  // namespace ats::hw_sim::standin
