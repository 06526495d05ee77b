// The comedilib 0.11 C API of the stand-in (COMEDI.md §6.2): every function a program linked
// against the real -lcomedi may call, with the semantics of lib/*.c on top of the kernel
// behaviour of comedi_fops.c and the emulated drivers. The version nodes come from
// comedi_standin.map; the two functions that have an older hidden version are defined under
// internal names and bound with .symver below.

#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include <comedi_errno.h>
#include <comedilib.h>

#include "bench.h"
#include "board.h"
#include "calibration.h"
#include "errors.h"
#include "hw_sim/rig_simulator.h"
#include "hw_sim/sim_settings.h"
#include "stream.h"

namespace standin = ats::hw_sim::standin;

/// The opaque comedi_t of comedilib.h: one open file of a simulated device.
struct comedi_t_struct {
  std::uint32_t magic = 0;
  int fd = -1;  ///< comedi_fileno: the reader end of the data socket
  std::shared_ptr<standin::Bench> bench;
  std::shared_ptr<standin::PhysicalDevice> device;
  /// Copies of the ranges, so comedi_get_range can hand out pointers valid until close.
  std::vector<std::vector<comedi_range>> ranges;
  int readSubdevice = -1;  ///< per open file, like the kernel's
  int writeSubdevice = -1;
  /// The command this file started, if any.
  std::unique_ptr<standin::Stream> stream;
  std::shared_ptr<standin::SimHandle> sim;
  unsigned streamSubdevice = 0;
  unsigned startArg = 0;
  /// The end of the command has been reported (COMEDI_BUFINFO): the subdevice is not busy.
  bool released = true;
  std::optional<standin::StreamEnd> lastEnd;
};

namespace {

using standin::kernelError;
using standin::libraryError;

constexpr std::uint32_t kMagic = 0x41545343;  // "ATSC"
constexpr unsigned kMaxSamples = 65536;       // the kernel's MAX_SAMPLES
/// devinfo.version_code of the mainline Comedi core (0.7.76).
constexpr int kKernelVersionCode = COMEDI_VERSION_CODE(0, 7, 76);
constexpr auto kPollTimeout = std::chrono::milliseconds(100);

std::atomic<int> gOorBehavior{COMEDI_OOR_NAN};

std::map<int, comedi_t*>& handlesByFd() {
  static std::map<int, comedi_t*> handles;
  return handles;
}

// --- the library's argument checks (lib/error.c valid_dev, valid_subd, valid_chan) ----------

bool validDevice(const comedi_t* it) {
  if (it == nullptr || it->magic != kMagic) {
    libraryError(EBAD_CT);
    return false;
  }
  return true;
}

bool validSubdevice(const comedi_t* it, unsigned subdevice) {
  if (!validDevice(it)) {
    return false;
  }
  if (subdevice >= it->device->model.subdevices.size()) {
    libraryError(EINVAL_SUBD);
    return false;
  }
  return true;
}

bool validChannel(const comedi_t* it, unsigned subdevice, unsigned channel) {
  if (!validSubdevice(it, subdevice)) {
    return false;
  }
  if (channel >= it->device->model.subdevices[subdevice].channels) {
    libraryError(EINVAL_CHAN);
    return false;
  }
  return true;
}

const standin::SubdeviceModel& model(const comedi_t* it, unsigned subdevice) {
  return it->device->model.subdevices[subdevice];
}

standin::SubdeviceState& state(comedi_t* it, unsigned subdevice) {
  return it->device->subdevices[subdevice];
}

bool isDigital(int type) {
  return type == COMEDI_SUBD_DIO || type == COMEDI_SUBD_DO || type == COMEDI_SUBD_DI;
}

// --- the checks before an ioctl on one subdevice --------------------------------------------

/// One subdevice of an open device: what its driver describes and what the kernel keeps.
struct Subdevice {
  const standin::SubdeviceModel& model;
  standin::SubdeviceState& state;
};

/// Who rejects a subdevice index the device does not have. It decides the error of a bad index
/// on a lost device, so each function keeps the order of the real library and kernel.
enum class IndexCheck {
  Library,  ///< the library wrapper, before any ioctl (valid_subd): EINVAL_SUBD, then ENODEV
  Kernel,   ///< the kernel, after its ENODEV check: EINVAL
};

/// Runs `body` as the ioctl on `subdevice`: under the global mutex, after the library's handle
/// check (EBAD_CT), the lost-device check (ENODEV) and the index check `check`. Returns -1 if a
/// check fails, else what `body` returns.
template <typename Body>
int subdeviceIoctl(comedi_t* it, unsigned subdevice, IndexCheck check, Body&& body) {
  std::lock_guard<std::mutex> lock(standin::globalMutex());
  const bool validHandle =
      check == IndexCheck::Library ? validSubdevice(it, subdevice) : validDevice(it);
  if (!validHandle) {
    return -1;
  }
  if (it->device->lost.load()) {
    return kernelError(ENODEV);
  }
  if (subdevice >= it->device->model.subdevices.size()) {
    return kernelError(EINVAL);  // reached only with IndexCheck::Kernel
  }
  return body(Subdevice{model(it, subdevice), state(it, subdevice)});
}

// --- command ownership ----------------------------------------------------------------------

/// The file still owns its command: running, or data left to read, and the end not reported.
bool ownsActiveCommand(const comedi_t* h) {
  return h->stream && !h->released && (h->stream->running() || h->stream->queuedBytes() > 0);
}

bool subdeviceBusy(const comedi_t* it, unsigned subdevice) {
  const comedi_t* owner = it->device->subdevices[subdevice].busyOwner;
  return owner != nullptr && ownsActiveCommand(owner);
}

/// The end of the file's command has been seen: its subdevice is no longer busy.
void releaseSubdevice(comedi_t* h) {
  standin::SubdeviceState& s = state(h, h->streamSubdevice);
  if (s.busyOwner == h) {
    s.busyOwner = nullptr;
  }
  h->released = true;
}

/// Stops the file's command. `discard` replaces the reader with an idle one, throwing away the
/// unread data (comedi_cancel → do_become_nonbusy → comedi_buf_reset).
void endCommand(comedi_t* h, bool discard) {
  if (!h->stream) {
    return;
  }
  h->stream->stop();
  h->lastEnd = h->stream->end();
  if (discard) {
    try {
      standin::replaceReader(h->fd, standin::makeIdleReader());
    } catch (const std::exception&) {
      // Out of descriptors: the old socket stays; its producer has stopped, so reads end.
    }
  }
  h->stream.reset();
  if (h->bench->activeSim == h->sim) {
    h->bench->activeSim.reset();
  }
  h->sim.reset();
  releaseSubdevice(h);
}

// --- what the kernel checks before any cmdtest (__comedi_get_user_cmd, comedi_check_chanlist)

/// 0 or the errno.
int userCommandError(const comedi_t* it, const comedi_cmd* cmd) {
  if (cmd == nullptr) {
    return EFAULT;
  }
  if (it->device->lost.load()) {
    return ENODEV;
  }
  if (cmd->subdev >= it->device->model.subdevices.size()) {
    return ENODEV;
  }
  const standin::SubdeviceModel& s = model(it, cmd->subdev);
  if (s.type == COMEDI_SUBD_UNUSED || s.command == standin::CommandKind::None) {
    return EIO;
  }
  if (cmd->chanlist_len > s.maxChanlist) {
    return EINVAL;
  }
  if (cmd->chanlist != nullptr) {
    for (unsigned i = 0; i < cmd->chanlist_len; ++i) {
      if (CR_CHAN(cmd->chanlist[i]) >= s.channels ||
          CR_RANGE(cmd->chanlist[i]) >= s.ranges.size()) {
        return EINVAL;
      }
    }
  }
  return 0;
}

/// comedi_command/comedi_command_test report errno, but EIO (no command support) becomes
/// ECMDNOTSUPP in comedi_errno (lib/comedi.c).
int commandError(int errnoValue) {
  kernelError(errnoValue);
  if (errnoValue == EIO) {
    standin::setComediErrno(ECMDNOTSUPP);
  }
  return -1;
}

ats::daq::Aref arefOf(unsigned aref) {
  switch (aref) {
    case AREF_COMMON:
      return ats::daq::Aref::Common;
    case AREF_DIFF:
      return ats::daq::Aref::Differential;
    case AREF_OTHER:
      return ats::daq::Aref::Other;
    default:
      return ats::daq::Aref::Ground;
  }
}

/// The simulated rig as this command's channel list sees it, at the granted scan rate. On the
/// soft-calibrated board the ADC spans the calibrated range (calibration.h).
std::unique_ptr<ats::hw_sim::RigSimulator> buildSimulator(const standin::RigContext& context,
                                                          const standin::SubdeviceModel& s,
                                                          const comedi_cmd& cmd,
                                                          double scanRateHz) {
  std::vector<ats::daq::ChannelSpec> channels;
  std::vector<ats::daq::VoltageRange> ranges;
  for (unsigned i = 0; i < cmd.chanlist_len; ++i) {
    const unsigned packed = cmd.chanlist[i];
    ats::daq::ChannelSpec spec;
    spec.channel = static_cast<int>(CR_CHAN(packed));
    spec.range = static_cast<int>(CR_RANGE(packed));
    spec.aref = arefOf(CR_AREF(packed));
    channels.push_back(spec);
    const comedi_range& r = s.ranges[CR_RANGE(packed)];
    ranges.push_back((s.flags & SDF_SOFT_CALIBRATED) ? standin::calibratedSpan(r, s.maxdata)
                                                     : ats::daq::VoltageRange{r.min, r.max});
  }
  auto inputs =
      ats::hw_sim::adcInputsFor(context.rig, context.settings, channels, ranges, s.maxdata);
  return std::make_unique<ats::hw_sim::RigSimulator>(context.settings.rig, std::move(inputs),
                                                     scanRateHz);
}

// --- comedi_command and comedi_command_test (do_cmd_ioctl, do_cmdtest_ioctl) ----------------

/// Runs `body` on the command's subdevice as both ioctls do: under the global mutex, after the
/// library's handle check (EBAD_CT) and the kernel's checks of the command (userCommandError).
template <typename Body>
int commandIoctl(comedi_t* it, comedi_cmd* cmd, Body&& body) {
  std::lock_guard<std::mutex> lock(standin::globalMutex());
  if (!validDevice(it)) {
    return -1;
  }
  if (const int error = userCommandError(it, cmd)) {
    return commandError(error);
  }
  return body(model(it, cmd->subdev));
}

/// Why comedi_command refuses a command that comedi_command_test would take: 0 or the errno.
/// The kernel re-tests the command and hands back the edited copy if it is not valid (EAGAIN).
int commandRefusal(const comedi_t* it, comedi_cmd& cmd, const standin::SubdeviceModel& m) {
  const standin::SubdeviceState& s = it->device->subdevices[cmd.subdev];
  if (s.lockOwner != nullptr && s.lockOwner != it) {
    return EACCES;
  }
  if (subdeviceBusy(it, cmd.subdev)) {
    return EBUSY;
  }
  if (cmd.chanlist_len < 1 || cmd.chanlist == nullptr) {
    return EINVAL;
  }
  comedi_cmd tested = cmd;
  if (standin::commandTest(it->device->model, m, tested) != 0) {
    tested.chanlist = cmd.chanlist;
    tested.data = cmd.data;
    cmd = tested;
    return EAGAIN;
  }
  if (m.command == standin::CommandKind::A2150 && (cmd.flags & CMDF_PRIORITY)) {
    return EPERM;  // a2150_ai_cmd returns -1: DMA is incompatible with RT
  }
  return 0;
}

/// The time from one scan to the next (ns) that paces the simulated acquisition.
double scanPeriodNs(const comedi_cmd& cmd, const standin::RigContext& context) {
  if (cmd.scan_begin_src == TRIG_TIMER) {
    return cmd.scan_begin_arg;
  }
  if (cmd.convert_src == TRIG_TIMER) {
    return static_cast<double>(cmd.convert_arg) * cmd.chanlist_len;
  }
  return 1e9 / context.rig.ai.scanRateHz;  // an external scan clock at the rig's rate
}

/// The stream of a command: its samples and end from the command, the buffer from the
/// subdevice, pacing and transport faults from the rig's `sim` section.
standin::StreamConfig streamConfig(const comedi_cmd& cmd, const standin::SubdeviceModel& m,
                                   std::size_t bufferBytes, const standin::RigContext& context,
                                   double periodNs) {
  const ats::hw_sim::SimSettings& settings = context.settings;
  standin::StreamConfig config;
  config.channels = cmd.chanlist_len;
  config.sampleBytes = m.sampleBytes();
  config.scanLimit = cmd.stop_src == TRIG_COUNT ? cmd.stop_arg : 0;
  config.scanPeriodNs = periodNs;
  config.pace = settings.pace;
  config.timeScale = settings.timeScale;
  config.chunkScans = settings.dmaChunkScans;
  config.bufferBytes = bufferBytes;
  config.partialReads = settings.transport.partialReads;
  config.slowConsumer = settings.transport.slowConsumer;
  config.overrunAtScan = settings.transport.overrunAtScan;
  config.deviceLossAtScan = settings.transport.deviceLossAtScan;
  config.waitForTrigger = cmd.start_src == TRIG_INT;
  config.seed = settings.rig.seed;
  return config;
}

/// comedi_command past the kernel's checks: refuses (commandRefusal) or starts the simulated
/// acquisition — a simulator of the rig, its producer thread, the subdevice busy with this file.
int startCommand(comedi_t* it, comedi_cmd& cmd, const standin::SubdeviceModel& m) {
  if (const int refusal = commandRefusal(it, cmd, m)) {
    return commandError(refusal);
  }
  // The previous command of this file has ended and been drained: forget it.
  endCommand(it, false);

  const standin::RigContext& context = *it->bench->rig;
  const double periodNs = scanPeriodNs(cmd, context);
  auto sim = std::make_shared<standin::SimHandle>();
  try {
    sim->simulator = buildSimulator(context, m, cmd, 1e9 / periodNs);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "comedi_command: ATS Control stand-in: cannot simulate %s: %s\n",
                 context.path.c_str(), e.what());
    return commandError(EIO);
  }
  standin::SubdeviceState& s = state(it, cmd.subdev);
  const standin::StreamConfig config = streamConfig(cmd, m, s.bufferBytes, context, periodNs);

  // Before the first scan, the rig hears the fire line's present level.
  {
    std::lock_guard<std::mutex> simLock(sim->mutex);
    sim->simulator->setFireLine(it->bench->fireActive());
  }
  std::shared_ptr<standin::PhysicalDevice> device = it->device;
  try {
    it->stream = std::make_unique<standin::Stream>(config, sim, it->fd,
                                                   [device] { device->lost.store(true); });
  } catch (const std::system_error& e) {
    return commandError(e.code().value());
  }
  it->sim = sim;
  it->streamSubdevice = cmd.subdev;
  it->startArg = cmd.start_arg;
  it->released = false;
  it->lastEnd.reset();
  s.busyOwner = it;
  it->bench->activeSim = sim;
  it->bench->pushedFireLevel = it->bench->fireLevel();
  standin::setComediErrno(0);
  return 0;
}

// --- instructions (parse_insn of comedi_fops.c on the emulated subdevices) -----------------

unsigned groupMask(const standin::SubdeviceModel& s, unsigned channel) {
  if (s.directionGroups.empty()) {
    return 1U << channel;
  }
  unsigned first = 0;
  for (const unsigned size : s.directionGroups) {
    if (channel < first + size) {
      return ((size >= 32 ? 0xffffffffU : ((1U << size) - 1)) << first);
    }
    first += size;
  }
  return 1U << channel;
}

lsampl_t zeroVoltCode(const comedi_range& r, lsampl_t maxdata) {
  const double x = std::floor((0.0 - r.min) / (r.max - r.min) * maxdata + 0.5);
  return static_cast<lsampl_t>(std::clamp(x, 0.0, static_cast<double>(maxdata)));
}

/// Pin levels of a digital subdevice: outputs read their latch, inputs read 0.
std::uint32_t readback(const standin::SubdeviceState& s) {
  return s.latch & s.outputMask;
}

int internalTrigger(comedi_t* it, const comedi_insn& insn) {
  if (insn.n < 1 || insn.subdev >= it->device->model.subdevices.size()) {
    return -EINVAL;
  }
  if (model(it, insn.subdev).command == standin::CommandKind::None) {
    return -EINVAL;
  }
  const comedi_t* owner = state(it, insn.subdev).busyOwner;
  if (owner == nullptr || !owner->stream || !owner->stream->waitingForTrigger()) {
    return -EAGAIN;
  }
  if (insn.data[0] != owner->startArg) {
    return -EINVAL;
  }
  owner->stream->trigger();
  return 1;
}

/// Runs one instruction; returns what the ioctl returns (≥ 0) or a negative errno.
int runInstruction(comedi_t* it, comedi_insn& insn) {
  if (it->device->lost.load()) {
    return -ENODEV;
  }
  if (insn.insn & INSN_MASK_SPECIAL) {
    switch (insn.insn) {
      case INSN_GTOD: {
        if (insn.n != 2) {
          return -EINVAL;
        }
        timeval tv{};
        ::gettimeofday(&tv, nullptr);
        insn.data[0] = static_cast<lsampl_t>(tv.tv_sec);
        insn.data[1] = static_cast<lsampl_t>(tv.tv_usec);
        return 2;
      }
      case INSN_WAIT: {
        if (insn.n != 1 || insn.data[0] >= 100000) {
          return -EINVAL;
        }
        std::this_thread::sleep_for(std::chrono::nanoseconds(insn.data[0]));
        return 1;
      }
      case INSN_INTTRIG:
        return internalTrigger(it, insn);
      default:
        return -EINVAL;
    }
  }

  if (insn.subdev >= it->device->model.subdevices.size()) {
    return -EINVAL;
  }
  const standin::SubdeviceModel& m = model(it, insn.subdev);
  standin::SubdeviceState& s = state(it, insn.subdev);
  if (m.type == COMEDI_SUBD_UNUSED) {
    return -EIO;
  }
  if (s.lockOwner != nullptr && s.lockOwner != it) {
    return -EACCES;
  }
  const unsigned channel = CR_CHAN(insn.chanspec);
  if (channel >= m.channels || CR_RANGE(insn.chanspec) >= m.ranges.size()) {
    return -EINVAL;
  }
  if (subdeviceBusy(it, insn.subdev)) {
    return -EBUSY;
  }
  const bool digital = isDigital(m.type);

  switch (insn.insn) {
    case INSN_READ:
      for (unsigned i = 0; i < insn.n; ++i) {
        if (m.type == COMEDI_SUBD_AI) {
          // Single conversions read 0 V: the simulated signal exists only in commands.
          insn.data[i] = zeroVoltCode(m.ranges[CR_RANGE(insn.chanspec)], m.maxdata);
        } else if (m.type == COMEDI_SUBD_AO) {
          insn.data[i] = s.analogOut[channel];
        } else if (digital) {
          insn.data[i] = (readback(s) >> channel) & 1U;
        } else {
          return -EINVAL;
        }
      }
      return static_cast<int>(insn.n);

    case INSN_WRITE:
      if (m.type != COMEDI_SUBD_AO && m.type != COMEDI_SUBD_DO && m.type != COMEDI_SUBD_DIO) {
        return -EINVAL;
      }
      for (unsigned i = 0; i < insn.n; ++i) {
        if (insn.data[i] > m.maxdata) {
          return -EINVAL;
        }
      }
      for (unsigned i = 0; i < insn.n; ++i) {
        if (m.type == COMEDI_SUBD_AO) {
          s.analogOut[channel] = insn.data[i];
        } else {
          s.latch = (s.latch & ~(1U << channel)) | ((insn.data[i] & 1U) << channel);
        }
      }
      it->bench->fireLineChanged();
      return static_cast<int>(insn.n);

    case INSN_BITS: {
      if (insn.n != 2 || !digital) {
        return -EINVAL;
      }
      // The kernel shifts the mask to base_channel for subdevices of up to 32 lines.
      const unsigned shift = m.channels <= 32 ? channel : 0;
      const std::uint32_t mask = shift < 32 ? insn.data[0] << shift : 0;
      const std::uint32_t bits = shift < 32 ? insn.data[1] << shift : 0;
      if (mask != 0 && m.type != COMEDI_SUBD_DI) {
        s.latch = (s.latch & ~mask) | (bits & mask);
        it->bench->fireLineChanged();
      }
      insn.data[1] = readback(s) >> shift;
      return 2;
    }

    case INSN_CONFIG: {
      if (m.type != COMEDI_SUBD_DIO || insn.n < 1) {
        return -EINVAL;
      }
      switch (insn.data[0]) {
        case INSN_CONFIG_DIO_INPUT:
        case INSN_CONFIG_DIO_OUTPUT: {
          if (insn.n != 1) {
            return -EINVAL;
          }
          const unsigned group = groupMask(m, channel);
          if (insn.data[0] == INSN_CONFIG_DIO_OUTPUT) {
            s.outputMask |= group;
          } else {
            s.outputMask &= ~group;
          }
          it->bench->fireLineChanged();
          return 1;
        }
        case INSN_CONFIG_DIO_QUERY:
          if (insn.n != 2) {
            return -EINVAL;
          }
          insn.data[1] = ((s.outputMask >> channel) & 1U) ? COMEDI_OUTPUT : COMEDI_INPUT;
          return 2;
        default:
          return -EINVAL;
      }
    }

    default:
      return -EINVAL;
  }
}

/// comedi_do_insn under the lock: the ioctl's return value, or -1 with errno.
int doInstruction(comedi_t* it, comedi_insn& insn) {
  if (insn.n > kMaxSamples) {
    insn.n = kMaxSamples;
  }
  const int ret = runInstruction(it, insn);
  if (ret < 0) {
    return kernelError(-ret);
  }
  return ret;
}

/// An instruction as the library's wrappers (lib/data.c, lib/dio.c) build it.
comedi_insn instruction(unsigned type, unsigned subdevice, unsigned chanspec, lsampl_t* data,
                        unsigned n) {
  comedi_insn insn{};
  insn.insn = type;
  insn.n = n;
  insn.data = data;
  insn.subdev = subdevice;
  insn.chanspec = chanspec;
  return insn;
}

/// comedi_do_insn of a wrapper's instruction: the handle check and the ioctl, under the lock.
int lockedInstruction(comedi_t* it, comedi_insn insn) {
  std::lock_guard<std::mutex> lock(standin::globalMutex());
  if (!validDevice(it)) {
    return -1;
  }
  return doInstruction(it, insn);
}

// --- conversions and buffers -------------------------------------------------------------------

/// lib/calib.c apply_polynomial: the sum of c_i (x - origin)^i, no out-of-range check.
double applyPolynomial(const comedi_polynomial_t& p, double x) {
  double value = 0;
  double term = 1;
  const unsigned order = std::min<unsigned>(p.order, COMEDI_MAX_NUM_POLYNOMIAL_COEFFICIENTS - 1);
  for (unsigned i = 0; i <= order; ++i) {
    value += p.coefficients[i] * term;
    term *= x - p.expansion_origin;
  }
  return value;
}

/// COMEDI_BUFCONFIG (do_bufconfig_ioctl) on one of the buffer's sizes: a subdevice without
/// commands has no buffer and reports 0; otherwise `change` applies the request (0 or an errno)
/// and the call reports the size `size` afterwards.
template <typename Change>
int bufferConfig(comedi_t* it, unsigned subdevice, std::size_t standin::SubdeviceState::*size,
                 Change&& change) {
  return subdeviceIoctl(it, subdevice, IndexCheck::Kernel, [&](Subdevice sub) {
    if (sub.model.command == standin::CommandKind::None) {
      return 0;
    }
    if (const int error = change(sub.state)) {
      return kernelError(error);
    }
    standin::setComediErrno(0);
    return static_cast<int>(sub.state.*size);
  });
}

/// COMEDI_BUFINFO answers only the file that runs a command on the subdevice, until it has
/// reported that command's end (-EINVAL otherwise).
bool answersBufferInfo(const comedi_t* it, unsigned subdevice) {
  return it->stream && !it->released && it->streamSubdevice == subdevice;
}

// --- the internal names of the functions with two versions --------------------------------

int getSubdeviceFlags(comedi_t* it, unsigned subdevice) {
  return subdeviceIoctl(it, subdevice, IndexCheck::Library, [&](Subdevice sub) {
    unsigned flags = sub.model.flags;
    if (sub.model.command != standin::CommandKind::None) {
      flags |= SDF_CMD;
    }
    if (subdeviceBusy(it, subdevice)) {
      flags |= SDF_BUSY;
      if (sub.state.busyOwner == it) {
        flags |= SDF_BUSY_OWNER;
      }
      if (sub.state.busyOwner->stream->running()) {
        flags |= SDF_RUNNING;
      }
    }
    if (sub.state.lockOwner != nullptr) {
      flags |= SDF_LOCKED;
      if (sub.state.lockOwner == it) {
        flags |= SDF_LOCK_OWNER;
      }
    }
    return static_cast<int>(flags);
  });
}

int genericTimed(comedi_t* it, unsigned subdevice, comedi_cmd* cmd, unsigned chanlistLength,
                 unsigned scanPeriodNs);

}  // namespace

extern "C" {

// The hidden old versions and the defaults of the two functions that have both
// (lib/get.c, lib/cmd.c). comedi_standin.map lists the public names in both nodes.
int ats_standin_get_subdevice_flags_v0_7_18(comedi_t* it, unsigned int subdevice);
int ats_standin_get_subdevice_flags_v0_8_0(comedi_t* it, unsigned int subdevice);
int ats_standin_generic_timed_v0_7_18(comedi_t* it, unsigned int subdevice, comedi_cmd* cmd,
                                      unsigned int ns);
int ats_standin_generic_timed_v0_9_0(comedi_t* it, unsigned int subdevice, comedi_cmd* cmd,
                                     unsigned int chanlist_len, unsigned int scan_period_ns);
__asm__(".symver ats_standin_get_subdevice_flags_v0_7_18,comedi_get_subdevice_flags@v0.7.18");
__asm__(".symver ats_standin_get_subdevice_flags_v0_8_0,comedi_get_subdevice_flags@@v0.8.0");
__asm__(".symver ats_standin_generic_timed_v0_7_18,comedi_get_cmd_generic_timed@v0.7.18");
__asm__(".symver ats_standin_generic_timed_v0_9_0,comedi_get_cmd_generic_timed@@v0.9.0");

int ats_standin_overflowed(int fd);
int ats_standin_device_lost(int fd);
int ats_standin_fire_line_level(void);

// --- open, close, errors --------------------------------------------------------------------

comedi_t* comedi_open(const char* fn) {
  standin::initializeLogLevelFromEnvironment();
  if (fn == nullptr) {
    kernelError(EFAULT);
    return nullptr;
  }
  const char* rigPath = std::getenv(standin::kRigEnvironment);
  if (rigPath == nullptr || *rigPath == '\0') {
    std::fprintf(stderr,
                 "comedi_open(%s): this libcomedi.so.0 is the ATS Control stand-in; set %s to "
                 "the rig file (*.rig.json) that describes the simulated devices\n",
                 fn, standin::kRigEnvironment);
    kernelError(ENOENT);
    return nullptr;
  }

  // The rig file is read at every open: tests switch rigs between cases.
  std::shared_ptr<standin::RigContext> context;
  try {
    auto loaded = std::make_shared<standin::RigContext>();
    loaded->path = rigPath;
    loaded->rig = ats::daq::loadRigFile(rigPath);
    loaded->settings = ats::hw_sim::parseSimSettings(loaded->rig);
    context = std::move(loaded);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "comedi_open(%s): ATS Control stand-in: cannot use %s=%s: %s\n", fn,
                 standin::kRigEnvironment, rigPath, e.what());
    kernelError(EINVAL);
    return nullptr;
  }
  const std::string path = fn;
  const bool analog = context->rig.ai.device == path;
  const bool digital = !analog && context->rig.fire.line.device == path;
  if (!analog && !digital) {
    kernelError(ENOENT);  // what open() of a missing /dev/comediN gives
    return nullptr;
  }

  std::lock_guard<std::mutex> lock(standin::globalMutex());
  std::shared_ptr<standin::Bench>& bench = standin::currentBench();
  if (!bench || bench->openHandles == 0 || bench->rigPath != context->path) {
    bench = std::make_shared<standin::Bench>();
    bench->rigPath = context->path;
  }
  if (analog || !bench->rig) {
    bench->rig = context;  // a fresh simulated rig per analog input open
  }
  std::shared_ptr<standin::PhysicalDevice>& device = bench->devices[path];
  if (!device) {
    const ats::daq::FireLineSpec& line = context->rig.fire.line;
    standin::DeviceModel m = analog ? standin::analogBoard(context->settings.boardProfile)
                                    : standin::digitalCard(line.kind, line.subdevice + 1);
    device = standin::makeDevice(path, std::move(m), analog, context->settings);
  }
  if (device->lost.load()) {
    kernelError(ENODEV);
    return nullptr;
  }

  auto handle = std::make_unique<comedi_t_struct>();
  try {
    handle->fd = standin::makeIdleReader();
  } catch (const std::system_error& e) {
    kernelError(e.code().value());
    return nullptr;
  }
  handle->magic = kMagic;
  handle->bench = bench;
  handle->device = device;
  handle->readSubdevice = device->model.readSubdevice;
  handle->writeSubdevice = device->model.writeSubdevice;
  for (const standin::SubdeviceModel& s : device->model.subdevices) {
    handle->ranges.push_back(s.ranges);
  }
  ++bench->openHandles;
  comedi_t* it = handle.release();
  handlesByFd()[it->fd] = it;
  return it;
}

int comedi_close(comedi_t* it) {
  std::lock_guard<std::mutex> lock(standin::globalMutex());
  if (!validDevice(it)) {
    return -1;
  }
  endCommand(it, false);
  for (standin::SubdeviceState& s : it->device->subdevices) {
    if (s.lockOwner == it) {
      s.lockOwner = nullptr;
    }
    if (s.busyOwner == it) {
      s.busyOwner = nullptr;
    }
  }
  handlesByFd().erase(it->fd);
  ::close(it->fd);
  --it->bench->openHandles;
  it->magic = 0;
  delete it;
  return 0;
}

int comedi_loglevel(int loglevel) {
  return standin::setLogLevel(loglevel);
}

void comedi_perror(const char* s) {
  const int err = standin::comediErrno();
  if (standin::logLevel() >= 3) {
    std::fprintf(stderr, "comedi_perror(): __comedi_errno=%d\n", err);
  }
  std::fprintf(stderr, "%s: %s\n", s != nullptr ? s : "comedilib", standin::errorText(err));
}

const char* comedi_strerror(int errnum) {
  return standin::errorText(errnum);
}

int comedi_errno(void) {
  return standin::comediErrno();
}

int comedi_fileno(comedi_t* it) {
  if (it == nullptr) {
    return -1;
  }
  return it->fd;
}

enum comedi_oor_behavior comedi_set_global_oor_behavior(enum comedi_oor_behavior behavior) {
  return static_cast<comedi_oor_behavior>(gOorBehavior.exchange(behavior));
}

// --- device and subdevice queries (cached by the real library at open) -----------------------

int comedi_get_n_subdevices(comedi_t* it) {
  if (!validDevice(it)) {
    return -1;
  }
  return static_cast<int>(it->device->model.subdevices.size());
}

int comedi_get_version_code(comedi_t* it) {
  if (!validDevice(it)) {
    return -1;
  }
  return kKernelVersionCode;
}

const char* comedi_get_driver_name(comedi_t* it) {
  if (!validDevice(it)) {
    return nullptr;
  }
  return it->device->model.driver.c_str();
}

const char* comedi_get_board_name(comedi_t* it) {
  if (!validDevice(it)) {
    return nullptr;
  }
  return it->device->model.board.c_str();
}

int comedi_get_read_subdevice(comedi_t* dev) {
  if (!validDevice(dev)) {
    return -1;
  }
  return dev->readSubdevice;
}

int comedi_get_write_subdevice(comedi_t* dev) {
  if (!validDevice(dev)) {
    return -1;
  }
  return dev->writeSubdevice;
}

int comedi_set_read_subdevice(comedi_t* it, unsigned int subdevice) {
  return subdeviceIoctl(it, subdevice, IndexCheck::Kernel, [&](Subdevice sub) {
    if (!(sub.model.flags & SDF_CMD_READ)) {
      return kernelError(EINVAL);
    }
    // The file cannot switch away from a read subdevice its own command still runs on.
    if (it->readSubdevice >= 0 && static_cast<unsigned>(it->readSubdevice) != subdevice &&
        ownsActiveCommand(it) && it->streamSubdevice == static_cast<unsigned>(it->readSubdevice)) {
      return kernelError(EBUSY);
    }
    it->readSubdevice = static_cast<int>(subdevice);
    return 0;
  });
}

int comedi_set_write_subdevice(comedi_t* it, unsigned int subdevice) {
  return subdeviceIoctl(it, subdevice, IndexCheck::Kernel, [&](Subdevice sub) {
    if (!(sub.model.flags & SDF_CMD_WRITE)) {
      return kernelError(EINVAL);
    }
    it->writeSubdevice = static_cast<int>(subdevice);
    return 0;
  });
}

int comedi_get_subdevice_type(comedi_t* it, unsigned int subdevice) {
  if (!validSubdevice(it, subdevice)) {
    return -1;
  }
  return model(it, subdevice).type;
}

int comedi_find_subdevice_by_type(comedi_t* it, int type, unsigned int subd) {
  if (!validSubdevice(it, subd)) {
    return -1;
  }
  const auto& subdevices = it->device->model.subdevices;
  for (unsigned i = subd; i < subdevices.size(); ++i) {
    if (subdevices[i].type == type) {
      return static_cast<int>(i);
    }
  }
  return -1;
}

int ats_standin_get_subdevice_flags_v0_7_18(comedi_t* it, unsigned int subdevice) {
  if (!validSubdevice(it, subdevice)) {
    return 0;
  }
  const standin::SubdeviceModel& m = model(it, subdevice);
  return static_cast<int>(m.flags | (m.command != standin::CommandKind::None ? SDF_CMD : 0U));
}

int ats_standin_get_subdevice_flags_v0_8_0(comedi_t* it, unsigned int subdevice) {
  return getSubdeviceFlags(it, subdevice);
}

int comedi_get_n_channels(comedi_t* it, unsigned int subdevice) {
  if (!validSubdevice(it, subdevice)) {
    return -1;
  }
  return static_cast<int>(model(it, subdevice).channels);
}

int comedi_range_is_chan_specific(comedi_t* it, unsigned int subdevice) {
  if (!validSubdevice(it, subdevice)) {
    return -1;
  }
  return 0;
}

int comedi_maxdata_is_chan_specific(comedi_t* it, unsigned int subdevice) {
  if (!validSubdevice(it, subdevice)) {
    return -1;
  }
  return 0;
}

lsampl_t comedi_get_maxdata(comedi_t* it, unsigned int subdevice, unsigned int chan) {
  if (!validChannel(it, subdevice, chan)) {
    return 0;
  }
  return model(it, subdevice).maxdata;
}

int comedi_get_n_ranges(comedi_t* it, unsigned int subdevice, unsigned int chan) {
  if (!validChannel(it, subdevice, chan)) {
    return -1;
  }
  return static_cast<int>(it->ranges[subdevice].size());
}

comedi_range* comedi_get_range(comedi_t* it, unsigned int subdevice, unsigned int chan,
                               unsigned int range) {
  if (!validChannel(it, subdevice, chan)) {
    return nullptr;
  }
  if (range >= it->ranges[subdevice].size()) {
    return nullptr;
  }
  return &it->ranges[subdevice][range];
}

int comedi_find_range(comedi_t* it, unsigned int subd, unsigned int chan, unsigned int unit,
                      double min, double max) {
  if (!validChannel(it, subd, chan)) {
    return -1;
  }
  int best = -1;
  const auto& ranges = it->ranges[subd];
  for (std::size_t i = 0; i < ranges.size(); ++i) {
    const comedi_range& r = ranges[i];
    if (r.unit != unit || r.min > min || r.max < max) {
      continue;
    }
    if (best < 0 || (r.max - r.min) < (ranges[static_cast<std::size_t>(best)].max -
                                       ranges[static_cast<std::size_t>(best)].min)) {
      best = static_cast<int>(i);
    }
  }
  return best;
}

// --- physical units ---------------------------------------------------------------------------

double comedi_to_phys(lsampl_t data, comedi_range* rng, lsampl_t maxdata) {
  if (rng == nullptr || maxdata == 0) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  if (gOorBehavior.load() == COMEDI_OOR_NAN && (data == 0 || data >= maxdata)) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  return rng->min + static_cast<double>(data) / maxdata * (rng->max - rng->min);
}

lsampl_t comedi_from_phys(double data, comedi_range* rng, lsampl_t maxdata) {
  if (rng == nullptr || maxdata == 0) {
    return 0;
  }
  const double s = (data - rng->min) / (rng->max - rng->min) * maxdata;
  if (!(s >= 0)) {
    return 0;
  }
  if (s > maxdata) {
    return maxdata;
  }
  return static_cast<lsampl_t>(std::floor(s + 0.5));
}

int comedi_sampl_to_phys(double* dest, int dst_stride, sampl_t* src, int src_stride,
                         comedi_range* rng, lsampl_t maxdata, int n) {
  if (rng == nullptr || maxdata == 0) {
    return -1;
  }
  const double mult = (rng->max - rng->min) / maxdata;
  const bool nan = gOorBehavior.load() == COMEDI_OOR_NAN;
  int outOfRange = 0;
  auto* out = reinterpret_cast<unsigned char*>(dest);
  auto* in = reinterpret_cast<unsigned char*>(src);
  for (int i = 0; i < n; ++i) {
    sampl_t raw = 0;
    std::memcpy(&raw, in, sizeof raw);
    double value = rng->min + mult * raw;
    if (raw == 0 || raw == maxdata) {
      ++outOfRange;
      if (nan) {
        value = std::numeric_limits<double>::quiet_NaN();
      }
    }
    std::memcpy(out, &value, sizeof value);
    out += dst_stride;
    in += src_stride;
  }
  return outOfRange;
}

int comedi_get_hardcal_converter(comedi_t* dev, unsigned subdevice, unsigned channel,
                                 unsigned range, enum comedi_conversion_direction direction,
                                 comedi_polynomial_t* polynomial) {
  comedi_range* r = comedi_get_range(dev, subdevice, channel, range);
  if (r == nullptr) {
    return -1;
  }
  const lsampl_t maxdata = comedi_get_maxdata(dev, subdevice, channel);
  if (maxdata == 0) {
    return -1;
  }
  polynomial->order = 1;
  if (direction == COMEDI_TO_PHYSICAL) {
    polynomial->expansion_origin = 0;
    polynomial->coefficients[0] = r->min;
    polynomial->coefficients[1] = (r->max - r->min) / maxdata;
  } else {
    polynomial->expansion_origin = r->min;
    polynomial->coefficients[0] = 0;
    polynomial->coefficients[1] = maxdata / (r->max - r->min);
  }
  return 0;
}

int comedi_get_softcal_converter(unsigned subdevice, unsigned channel, unsigned range,
                                 enum comedi_conversion_direction direction,
                                 const comedi_calibration_t* calibration,
                                 comedi_polynomial_t* polynomial) {
  if (calibration == nullptr) {
    return -1;
  }
  for (unsigned i = 0; i < calibration->num_settings; ++i) {
    const comedi_calibration_setting_t& s = calibration->settings[i];
    if (s.subdevice != subdevice) {
      continue;
    }
    const bool channelMatches =
        s.num_channels == 0 ||
        std::find(s.channels, s.channels + s.num_channels, channel) != s.channels + s.num_channels;
    const bool rangeMatches = s.num_ranges == 0 || std::find(s.ranges, s.ranges + s.num_ranges,
                                                             range) != s.ranges + s.num_ranges;
    if (!channelMatches || !rangeMatches) {
      continue;
    }
    const comedi_polynomial_t* p =
        direction == COMEDI_TO_PHYSICAL ? s.soft_calibration.to_phys : s.soft_calibration.from_phys;
    if (p == nullptr) {
      continue;
    }
    *polynomial = *p;
    return 0;
  }
  return -1;
}

double comedi_to_physical(lsampl_t data, const comedi_polynomial_t* conversion_polynomial) {
  return applyPolynomial(*conversion_polynomial, static_cast<double>(data));
}

lsampl_t comedi_from_physical(double data, const comedi_polynomial_t* conversion_polynomial) {
  const double rounded = std::nearbyint(applyPolynomial(*conversion_polynomial, data));
  if (!(rounded >= 0)) {
    return 0;
  }
  return rounded >= 4294967295.0 ? 0xffffffffU : static_cast<lsampl_t>(rounded);
}

// --- calibration files ----------------------------------------------------------------------

char* comedi_get_default_calibration_path(comedi_t* dev) {
  if (!validDevice(dev)) {
    return nullptr;
  }
  if (const char* overridden = std::getenv(standin::kCalibrationEnvironment)) {
    return strdup(overridden);
  }
  std::string board = dev->device->model.board;
  std::replace(board.begin(), board.end(), '/', '-');
  char* path = nullptr;
  if (asprintf(&path, "/var/lib/comedi/calibrations/%s_%s_comedi%d",
               dev->device->model.driver.c_str(), board.c_str(), dev->device->minor) < 0) {
    return nullptr;
  }
  return path;
}

comedi_calibration_t* comedi_parse_calibration_file(const char* cal_file_path) {
  if (cal_file_path == nullptr) {
    errno = EFAULT;
    return nullptr;
  }
  std::FILE* file = std::fopen(cal_file_path, "r");
  if (file == nullptr) {
    return nullptr;  // errno from fopen, e.g. ENOENT
  }
  std::fclose(file);
  // The file's contents are not parsed: any existing file carries the stand-in's known
  // calibration (calibration.h), so a test can tell softcal from hardcal.
  return standin::makeCalibration();
}

void comedi_cleanup_calibration(comedi_calibration_t* calibration) {
  standin::freeCalibration(calibration);
}

// --- buffers --------------------------------------------------------------------------------

int comedi_set_buffer_size(comedi_t* it, unsigned int subdev, unsigned int len) {
  return bufferConfig(it, subdev, &standin::SubdeviceState::bufferBytes,
                      [&](standin::SubdeviceState& s) {
                        if (len == 0) {
                          return 0;  // a query
                        }
                        if (len > s.maxBufferBytes) {
                          return EPERM;
                        }
                        if (subdeviceBusy(it, subdev)) {
                          return EBUSY;
                        }
                        s.bufferBytes = (static_cast<std::size_t>(len) + 4095) / 4096 * 4096;
                        return 0;
                      });
}

int comedi_get_buffer_size(comedi_t* it, unsigned int subdev) {
  return comedi_set_buffer_size(it, subdev, 0);
}

int comedi_set_max_buffer_size(comedi_t* it, unsigned int subdev, unsigned int max_size) {
  return bufferConfig(it, subdev, &standin::SubdeviceState::maxBufferBytes,
                      [&](standin::SubdeviceState& s) {
                        if (max_size == 0) {
                          return 0;  // a query
                        }
                        if (::geteuid() != 0) {
                          return EPERM;  // raising the maximum needs CAP_SYS_ADMIN
                        }
                        s.maxBufferBytes = max_size;
                        return 0;
                      });
}

int comedi_get_max_buffer_size(comedi_t* it, unsigned int subdevice) {
  return comedi_set_max_buffer_size(it, subdevice, 0);
}

int comedi_get_buffer_contents(comedi_t* it, unsigned int subdev) {
  return subdeviceIoctl(it, subdev, IndexCheck::Library, [&](Subdevice) {
    if (!answersBufferInfo(it, subdev)) {
      return kernelError(EINVAL);
    }
    const std::size_t queued = it->stream->queuedBytes();
    if (it->stream->running() || queued > 0) {
      return static_cast<int>(queued);
    }
    // Stopped and drained: the subdevice becomes non-busy; an error end is reported once.
    const standin::StreamEnd end = it->stream->end();
    releaseSubdevice(it);
    if (end == standin::StreamEnd::Overflow || end == standin::StreamEnd::ReaderGone) {
      kernelError(EPIPE);
      standin::setComediErrno(EBUF_OVR);
      return -1;
    }
    return 0;
  });
}

int comedi_mark_buffer_read(comedi_t* it, unsigned int subdev, unsigned int bytes) {
  return subdeviceIoctl(it, subdev, IndexCheck::Library, [&](Subdevice) {
    if (!answersBufferInfo(it, subdev)) {
      return kernelError(EINVAL);
    }
    // The data is consumed from the socket (there is no mmap'ed buffer to mark).
    std::vector<unsigned char> scratch(std::min<std::size_t>(bytes, it->stream->queuedBytes()));
    std::size_t done = 0;
    while (done < scratch.size()) {
      const ssize_t n = ::recv(it->fd, scratch.data() + done, scratch.size() - done, MSG_DONTWAIT);
      if (n <= 0) {
        break;
      }
      done += static_cast<std::size_t>(n);
    }
    return static_cast<int>(done);
  });
}

// --- instructions -----------------------------------------------------------------------------

int comedi_do_insn(comedi_t* it, comedi_insn* insn) {
  std::lock_guard<std::mutex> lock(standin::globalMutex());
  if (!validDevice(it)) {
    return -1;
  }
  if (insn == nullptr) {
    return kernelError(EFAULT);
  }
  return doInstruction(it, *insn);
}

int comedi_do_insnlist(comedi_t* it, comedi_insnlist* il) {
  std::lock_guard<std::mutex> lock(standin::globalMutex());
  if (!validDevice(it)) {
    return -1;
  }
  if (il == nullptr || (il->n_insns > 0 && il->insns == nullptr)) {
    return kernelError(EFAULT);
  }
  // One ioctl, the instructions in order; the first failure ends the list.
  for (unsigned i = 0; i < il->n_insns; ++i) {
    if (il->insns[i].n > kMaxSamples) {
      return kernelError(EINVAL);
    }
    const int ret = runInstruction(it, il->insns[i]);
    if (ret < 0) {
      return kernelError(-ret);
    }
  }
  standin::setComediErrno(0);
  return static_cast<int>(il->n_insns);
}

int comedi_lock(comedi_t* it, unsigned int subdevice) {
  return subdeviceIoctl(it, subdevice, IndexCheck::Kernel, [&](Subdevice sub) {
    if (subdeviceBusy(it, subdevice) || sub.state.lockOwner != nullptr) {
      return kernelError(EBUSY);
    }
    sub.state.lockOwner = it;
    return 0;
  });
}

int comedi_unlock(comedi_t* it, unsigned int subdevice) {
  return subdeviceIoctl(it, subdevice, IndexCheck::Kernel, [&](Subdevice sub) {
    if (subdeviceBusy(it, subdevice)) {
      return kernelError(EBUSY);
    }
    if (sub.state.lockOwner != nullptr && sub.state.lockOwner != it) {
      return kernelError(EACCES);
    }
    sub.state.lockOwner = nullptr;
    return 0;
  });
}

int comedi_data_read(comedi_t* it, unsigned int subd, unsigned int chan, unsigned int range,
                     unsigned int aref, lsampl_t* data) {
  return lockedInstruction(it, instruction(INSN_READ, subd, CR_PACK(chan, range, aref), data, 1));
}

int comedi_data_read_n(comedi_t* it, unsigned int subd, unsigned int chan, unsigned int range,
                       unsigned int aref, lsampl_t* data, unsigned int n) {
  return lockedInstruction(it, instruction(INSN_READ, subd, CR_PACK(chan, range, aref), data, n));
}

int comedi_data_read_hint(comedi_t* it, unsigned int subd, unsigned int chan, unsigned int range,
                          unsigned int aref) {
  lsampl_t dummy = 0;
  // n = 0 selects the channel without converting.
  return lockedInstruction(it, instruction(INSN_READ, subd, CR_PACK(chan, range, aref), &dummy, 0));
}

int comedi_data_read_delayed(comedi_t* it, unsigned int subd, unsigned int chan, unsigned int range,
                             unsigned int aref, lsampl_t* data, unsigned int nano_sec) {
  if (comedi_data_read_hint(it, subd, chan, range, aref) < 0) {
    return -1;
  }
  std::this_thread::sleep_for(std::chrono::nanoseconds(nano_sec));
  return comedi_data_read(it, subd, chan, range, aref, data);
}

int comedi_data_write(comedi_t* it, unsigned int subd, unsigned int chan, unsigned int range,
                      unsigned int aref, lsampl_t data) {
  return lockedInstruction(it, instruction(INSN_WRITE, subd, CR_PACK(chan, range, aref), &data, 1));
}

// --- digital I/O (lib/dio.c) --------------------------------------------------------------------

int comedi_dio_config(comedi_t* it, unsigned int subd, unsigned int chan, unsigned int dir) {
  std::lock_guard<std::mutex> lock(standin::globalMutex());
  if (!validChannel(it, subd, chan)) {
    return -1;
  }
  if (model(it, subd).type != COMEDI_SUBD_DIO) {
    return libraryError(EINVAL_SUBD);  // a pure DO subdevice cannot be configured
  }
  if (dir != COMEDI_INPUT && dir != COMEDI_OUTPUT) {
    return libraryError(EINVAL);
  }
  lsampl_t data = dir == COMEDI_OUTPUT ? INSN_CONFIG_DIO_OUTPUT : INSN_CONFIG_DIO_INPUT;
  comedi_insn insn = instruction(INSN_CONFIG, subd, CR_PACK(chan, 0, 0), &data, 1);
  return doInstruction(it, insn) < 0 ? -1 : 0;
}

int comedi_dio_get_config(comedi_t* it, unsigned int subd, unsigned int chan, unsigned int* dir) {
  std::lock_guard<std::mutex> lock(standin::globalMutex());
  if (!validChannel(it, subd, chan)) {
    return -1;
  }
  if (model(it, subd).type != COMEDI_SUBD_DIO) {
    return -1;
  }
  lsampl_t data[2] = {INSN_CONFIG_DIO_QUERY, 0};
  comedi_insn insn = instruction(INSN_CONFIG, subd, CR_PACK(chan, 0, 0), data, 2);
  const int ret = doInstruction(it, insn);
  if (ret < 0) {
    return ret;
  }
  *dir = data[1];
  return 0;
}

int comedi_dio_read(comedi_t* it, unsigned int subd, unsigned int chan, unsigned int* bit) {
  std::lock_guard<std::mutex> lock(standin::globalMutex());
  if (!validChannel(it, subd, chan)) {
    return -1;
  }
  if (!isDigital(model(it, subd).type)) {
    return -1;
  }
  lsampl_t data = 0;
  comedi_insn insn = instruction(INSN_READ, subd, CR_PACK(chan, 0, 0), &data, 1);
  const int ret = doInstruction(it, insn);
  *bit = data;
  return ret;
}

int comedi_dio_write(comedi_t* it, unsigned int subd, unsigned int chan, unsigned int bit) {
  std::lock_guard<std::mutex> lock(standin::globalMutex());
  if (!validChannel(it, subd, chan)) {
    return -1;
  }
  const int type = model(it, subd).type;
  if (type != COMEDI_SUBD_DIO && type != COMEDI_SUBD_DO) {
    return -1;
  }
  lsampl_t data = bit;
  comedi_insn insn = instruction(INSN_WRITE, subd, CR_PACK(chan, 0, 0), &data, 1);
  return doInstruction(it, insn);  // 1 on success, like comedi_data_write
}

int comedi_dio_bitfield2(comedi_t* it, unsigned int subd, unsigned int write_mask,
                         unsigned int* bits, unsigned int base_channel) {
  std::lock_guard<std::mutex> lock(standin::globalMutex());
  if (!validSubdevice(it, subd)) {
    return -1;
  }
  if (!isDigital(model(it, subd).type)) {
    return -1;
  }
  lsampl_t data[2] = {write_mask, *bits};
  comedi_insn insn = instruction(INSN_BITS, subd, base_channel, data, 2);
  const int ret = doInstruction(it, insn);
  if (ret < 0) {
    return ret;
  }
  *bits = data[1];
  return 0;
}

int comedi_dio_bitfield(comedi_t* it, unsigned int subd, unsigned int write_mask,
                        unsigned int* bits) {
  return comedi_dio_bitfield2(it, subd, write_mask, bits, 0);
}

// --- commands ---------------------------------------------------------------------------------

int comedi_get_cmd_src_mask(comedi_t* it, unsigned int subdevice, comedi_cmd* cmd) {
  if (!validSubdevice(it, subdevice)) {
    return -1;
  }
  std::memset(cmd, 0, sizeof *cmd);
  cmd->subdev = subdevice;
  cmd->start_src = TRIG_ANY;
  cmd->scan_begin_src = TRIG_ANY;
  cmd->convert_src = TRIG_ANY;
  cmd->scan_end_src = TRIG_ANY;
  cmd->stop_src = TRIG_ANY;
  if (comedi_command_test(it, cmd) < 0) {
    return -1;
  }
  return 0;
}

int ats_standin_generic_timed_v0_9_0(comedi_t* it, unsigned int subdevice, comedi_cmd* cmd,
                                     unsigned int chanlist_len, unsigned int scan_period_ns) {
  return genericTimed(it, subdevice, cmd, chanlist_len, scan_period_ns);
}

int ats_standin_generic_timed_v0_7_18(comedi_t* it, unsigned int subdevice, comedi_cmd* cmd,
                                      unsigned int ns) {
  return genericTimed(it, subdevice, cmd, 1, ns);
}

int comedi_command_test(comedi_t* it, comedi_cmd* cmd) {
  return commandIoctl(it, cmd, [&](const standin::SubdeviceModel& m) {
    const int stage = standin::commandTest(it->device->model, m, *cmd);
    standin::setComediErrno(0);
    return stage;
  });
}

int comedi_command(comedi_t* it, comedi_cmd* cmd) {
  return commandIoctl(it, cmd,
                      [&](const standin::SubdeviceModel& m) { return startCommand(it, *cmd, m); });
}

int comedi_cancel(comedi_t* it, unsigned int subdevice) {
  return subdeviceIoctl(it, subdevice, IndexCheck::Kernel, [&](Subdevice sub) {
    if (sub.model.command == standin::CommandKind::None) {
      return kernelError(EINVAL);
    }
    const comedi_t* owner = sub.state.busyOwner;
    if (owner != nullptr && owner != it && ownsActiveCommand(owner)) {
      return kernelError(EBUSY);
    }
    if (it->stream && it->streamSubdevice == subdevice) {
      endCommand(it, true);
    }
    return 0;
  });
}

int comedi_poll(comedi_t* dev, unsigned int subdevice) {
  return subdeviceIoctl(dev, subdevice, IndexCheck::Kernel, [&](Subdevice sub) {
    const comedi_t* owner = sub.state.busyOwner;
    if (owner == nullptr || !ownsActiveCommand(owner)) {
      return 0;
    }
    if (owner != dev) {
      return kernelError(EBUSY);
    }
    if (!sub.model.hasPoll) {
      return kernelError(EINVAL);  // e.g. ni_at_a2150 has no poll handler
    }
    return static_cast<int>(dev->stream->flush(kPollTimeout));
  });
}

int comedi_internal_trigger(comedi_t* dev, unsigned subd, unsigned trignum) {
  lsampl_t data = trignum;
  return lockedInstruction(dev, instruction(INSN_INTTRIG, subd, 0, &data, 1)) >= 0 ? 0 : -1;
}

// --- the stand-in's own entry points (standin_seam.h) --------------------------------------

int ats_standin_overflowed(int fd) {
  std::lock_guard<std::mutex> lock(standin::globalMutex());
  const auto it = handlesByFd().find(fd);
  if (it == handlesByFd().end()) {
    return 0;
  }
  const comedi_t* h = it->second;
  const std::optional<standin::StreamEnd> end = h->stream ? h->stream->end() : h->lastEnd;
  return end == standin::StreamEnd::Overflow ? 1 : 0;
}

int ats_standin_device_lost(int fd) {
  std::lock_guard<std::mutex> lock(standin::globalMutex());
  const auto it = handlesByFd().find(fd);
  if (it == handlesByFd().end()) {
    return 0;
  }
  return it->second->device->lost.load() ? 1 : 0;
}

int ats_standin_fire_line_level(void) {
  std::lock_guard<std::mutex> lock(standin::globalMutex());
  const std::shared_ptr<standin::Bench>& bench = standin::currentBench();
  if (!bench || !bench->rig) {
    return -1;
  }
  return bench->fireLevel();
}

}  // extern "C"

namespace {

/// comedi_get_cmd_generic_timed of lib/cmd.c: the source mask, then NOW (or INT), one of three
/// pacing schemes, scan_end COUNT, stop COUNT with stop_arg 2 (or NONE), chanlist left NULL,
/// one or two tests; 0 even if the last test returned 4.
int genericTimed(comedi_t* it, unsigned subdevice, comedi_cmd* cmd, unsigned chanlistLength,
                 unsigned scanPeriodNs) {
  if (!validSubdevice(it, subdevice)) {
    return -1;
  }
  if (chanlistLength < 1) {
    standin::setComediErrno(EINVAL);
    return -1;
  }
  comedi_cmd c{};
  if (comedi_get_cmd_src_mask(it, subdevice, &c) < 0) {
    return -1;
  }
  standin::setComediErrno(ENOTSUPPORTED);
  if (c.start_src & TRIG_NOW) {
    c.start_src = TRIG_NOW;
  } else if (c.start_src & TRIG_INT) {
    c.start_src = TRIG_INT;
  } else {
    return -1;
  }
  c.start_arg = 0;

  const unsigned convertPeriodNs = (scanPeriodNs + chanlistLength / 2) / chanlistLength;
  if ((c.convert_src & TRIG_TIMER) && (c.scan_begin_src & TRIG_FOLLOW)) {
    c.convert_src = TRIG_TIMER;
    c.convert_arg = convertPeriodNs;
    c.scan_begin_src = TRIG_FOLLOW;
    c.scan_begin_arg = 0;
  } else if ((c.convert_src & TRIG_NOW) && (c.scan_begin_src & TRIG_TIMER)) {
    c.convert_src = TRIG_NOW;
    c.convert_arg = 0;
    c.scan_begin_src = TRIG_TIMER;
    c.scan_begin_arg = scanPeriodNs;
  } else if ((c.convert_src & TRIG_TIMER) && (c.scan_begin_src & TRIG_TIMER)) {
    c.convert_src = TRIG_TIMER;
    c.convert_arg = convertPeriodNs;
    c.scan_begin_src = TRIG_TIMER;
    c.scan_begin_arg = scanPeriodNs;
  } else {
    return -1;
  }
  c.scan_end_src = TRIG_COUNT;
  c.scan_end_arg = chanlistLength;
  if (c.stop_src & TRIG_COUNT) {
    c.stop_src = TRIG_COUNT;
    c.stop_arg = 2;
  } else if (c.stop_src & TRIG_NONE) {
    c.stop_src = TRIG_NONE;
    c.stop_arg = 0;
  } else {
    return -1;
  }
  c.chanlist_len = chanlistLength;

  int ret = comedi_command_test(it, &c);
  if (ret == 3) {
    ret = comedi_command_test(it, &c);
  }
  if (ret == 4 || ret == 0) {
    *cmd = c;
    standin::setComediErrno(0);
    return 0;
  }
  return -1;
}

}  // namespace
