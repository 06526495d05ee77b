#include "bench.h"

#include <algorithm>
#include <cctype>

namespace ats::hw_sim::standin {
namespace {

constexpr std::size_t kPageBytes = 4096;
/// CONFIG_COMEDI_DEFAULT_BUF_MAXSIZE_KB of mainline kernels (COMEDI.md §1.1 item 6).
constexpr std::size_t kDefaultMaxBufferBytes = 20480 * 1024;

std::size_t roundUpToPage(std::size_t bytes) {
  return (bytes + kPageBytes - 1) / kPageBytes * kPageBytes;
}

int minorOf(const std::string& path) {
  std::size_t i = path.size();
  while (i > 0 && std::isdigit(static_cast<unsigned char>(path[i - 1]))) {
    --i;
  }
  if (i == path.size()) {
    return 0;
  }
  return std::stoi(path.substr(i, std::min<std::size_t>(path.size() - i, 6)));
}

}  // namespace

std::mutex& globalMutex() {
  static std::mutex mutex;
  return mutex;
}

std::shared_ptr<Bench>& currentBench() {
  static std::shared_ptr<Bench> bench;
  return bench;
}

std::shared_ptr<PhysicalDevice> makeDevice(const std::string& path, DeviceModel model, bool analog,
                                           const SimSettings& settings) {
  auto device = std::make_shared<PhysicalDevice>();
  device->path = path;
  device->analog = analog;
  device->minor = minorOf(path);
  device->subdevices.resize(model.subdevices.size());
  for (std::size_t i = 0; i < model.subdevices.size(); ++i) {
    const SubdeviceModel& m = model.subdevices[i];
    SubdeviceState& s = device->subdevices[i];
    if (m.type == COMEDI_SUBD_DO) {
      s.outputMask = m.channels >= 32 ? 0xffffffffU : ((1U << m.channels) - 1);
    }
    if (m.type == COMEDI_SUBD_AO) {
      s.analogOut.assign(m.channels, (m.maxdata + 1) / 2);
    }
    if (m.command != CommandKind::None) {
      s.bufferBytes = roundUpToPage(std::max<std::size_t>(settings.bufferBytes, kPageBytes));
      s.maxBufferBytes = std::max(kDefaultMaxBufferBytes, s.bufferBytes);
    }
  }
  device->model = std::move(model);
  return device;
}

int lineLevel(const PhysicalDevice& device, unsigned subdevice, unsigned channel) {
  if (device.lost.load() || subdevice >= device.subdevices.size() || channel >= 32) {
    return 0;
  }
  const SubdeviceState& s = device.subdevices[subdevice];
  if (((s.outputMask >> channel) & 1U) == 0) {
    return 0;
  }
  return static_cast<int>((s.latch >> channel) & 1U);
}

int Bench::fireLevel() const {
  if (!rig) {
    return 0;
  }
  const daq::FireLineSpec& line = rig->rig.fire.line;
  const auto it = devices.find(line.device);
  if (it == devices.end() || line.subdevice < 0 || line.channel < 0) {
    return 0;
  }
  return lineLevel(*it->second, static_cast<unsigned>(line.subdevice),
                   static_cast<unsigned>(line.channel));
}

bool Bench::fireActive() const {
  const bool activeHigh = rig ? rig->rig.fire.line.activeHigh : true;
  return (fireLevel() == 1) == activeHigh;
}

void Bench::fireLineChanged() {
  const int level = fireLevel();
  if (level == pushedFireLevel) {
    return;
  }
  pushedFireLevel = level;
  if (activeSim) {
    std::lock_guard<std::mutex> lock(activeSim->mutex);
    if (activeSim->simulator) {
      activeSim->simulator->setFireLine(fireActive());
    }
  }
}

}  // namespace ats::hw_sim::standin
