#include "acquisition.h"

#include <cstring>
#include <exception>

#include "error.h"
#include "model/log.h"

namespace ats::daq {
namespace {

// Samples are little-endian, 2 or 4 bytes (COMEDI.md §1.1 step 8: SDF_LSAMPL).
std::uint32_t decodeSample(const std::uint8_t* p, int sampleBytes) {
  std::uint32_t v = static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8);
  if (sampleBytes == 4) {
    v |= (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
  }
  return v;
}

}  // namespace

const char* toString(FireIndexSource source) {
  switch (source) {
    case FireIndexSource::None:
      return "none";
    case FireIndexSource::Loopback:
      return "loopback";
    case FireIndexSource::Estimated:
      return "estimated";
  }
  return "?";
}

const char* toString(AcquisitionEnd end) {
  switch (end) {
    case AcquisitionEnd::Running:
      return "running";
    case AcquisitionEnd::Completed:
      return "completed";
    case AcquisitionEnd::Stopped:
      return "stopped";
    case AcquisitionEnd::Overrun:
      return "overrun";
    case AcquisitionEnd::DeviceLost:
      return "device lost";
    case AcquisitionEnd::Failed:
      return "failed";
  }
  return "?";
}

FireIndexSource FireRecord::source() const {
  if (loopbackScan)
    return FireIndexSource::Loopback;
  return commanded ? FireIndexSource::Estimated : FireIndexSource::None;
}

std::optional<std::uint64_t> FireRecord::fireScan() const {
  if (loopbackScan)
    return loopbackScan;
  if (commanded)
    return commandScanEstimate;
  return std::nullopt;
}

Acquisition::Acquisition(Backend& backend, ScanSetup setup, std::vector<ChannelScaling> scaling,
                         std::optional<std::size_t> loopback, double loopbackThresholdV,
                         AcquisitionOptions options)
    : backend_(backend),
      setup_(std::move(setup)),
      scaling_(std::move(scaling)),
      loopback_(loopback),
      loopbackThresholdV_(loopbackThresholdV),
      options_(std::move(options)),
      channels_(setup_.channelCount()),
      ring_(options_.liveViewScans, channels_),
      readBuffer_(options_.readBytes) {
  if (scaling_.size() != channels_ || channels_ == 0) {
    throw Error(Error::Kind::Configuration, "Acquisition", "",
                std::to_string(channels_) + " channels",
                "give one scaling record per channel-list entry");
  }
  if (loopback_ && *loopback_ >= channels_) {
    throw Error(Error::Kind::Configuration, "Acquisition", "",
                "loop-back index " + std::to_string(*loopback_),
                "the fire loop-back must be one of the scanned channels");
  }
  counters_.saturated.assign(channels_, 0);
  if (setup_.scanCount > 0)
    record_.reserve(setup_.scanCount * channels_);
}

Acquisition::~Acquisition() {
  requestStop();
  if (thread_.joinable())
    thread_.join();
}

void Acquisition::start() {
  thread_ = std::thread([this] { run(); });
}

void Acquisition::requestStop() {
  stopRequested_.store(true, std::memory_order_release);
}

bool Acquisition::scheduleFire(std::uint64_t atScan, std::uint64_t pulseScans) {
  std::lock_guard lock(mutex_);
  if (fireAtScan_ || finished() || fireCancelled_.load())
    return false;
  fireAtScan_ = atScan;
  pulseScans_ = pulseScans;
  return true;
}

void Acquisition::cancelFire() {
  // Under the lock that the raise holds: once this returns, the line is either not raised at
  // all or raised already (and dropped at the next loop).
  std::lock_guard lock(mutex_);
  fireCancelled_.store(true, std::memory_order_release);
}

bool Acquisition::wait(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  return finishedChanged_.wait_for(lock, timeout, [this] { return finished(); });
}

AcquisitionCounters Acquisition::counters() const {
  std::lock_guard lock(mutex_);
  AcquisitionCounters c = counters_;
  c.scans = scans_.load();
  return c;
}

FireRecord Acquisition::fire() const {
  std::lock_guard lock(mutex_);
  return fire_;
}

AcquisitionOutcome Acquisition::outcome() const {
  std::lock_guard lock(mutex_);
  return outcome_;
}

const std::vector<std::uint32_t>& Acquisition::record() const {
  if (!finished()) {
    throw Error(Error::Kind::Io, "Acquisition::record", "the acquisition is still running", "",
                "wait() for the end before taking the record");
  }
  return record_;
}

void Acquisition::run() {
  auto log = log::get("daq");
  try {
    backend_.start();
    readUntilEnd();
  } catch (const Error& e) {
    const bool overrun = e.kind() == Error::Kind::Overrun;
    const bool lost = e.kind() == Error::Kind::DeviceLost;
    {
      std::lock_guard lock(mutex_);
      if (overrun)
        ++counters_.overruns;
      if (!overrun && !lost)
        ++counters_.readErrors;
    }
    log->error("acquisition ended after {} scans: {}", scans_.load(), e.what());
    finish(overrun ? AcquisitionEnd::Overrun
           : lost  ? AcquisitionEnd::DeviceLost
                   : AcquisitionEnd::Failed,
           e.what(), e.hint());
  } catch (const std::exception& e) {
    log->error("acquisition ended after {} scans: {}", scans_.load(), e.what());
    finish(AcquisitionEnd::Failed, e.what(), "the scans read so far are kept; report this");
  } catch (...) {  // whatever a callback throws, the line must still be made safe
    log->error("acquisition ended after {} scans: an unknown exception", scans_.load());
    finish(AcquisitionEnd::Failed, "an unknown exception ended the acquisition",
           "the scans read so far are kept; report this");
  }
}

void Acquisition::readUntilEnd() {
  while (!stopRequested_.load(std::memory_order_acquire)) {
    driveFireLine();
    const ReadResult r =
        backend_.read(readBuffer_.data(), readBuffer_.size(), options_.readTimeout);
    if (r.status == ReadStatus::Data)
      assemble(readBuffer_.data(), r.bytes);
    if (r.status == ReadStatus::End) {
      finish(AcquisitionEnd::Completed, "acquired " + std::to_string(scans_.load()) + " scans", "");
      return;
    }
  }
  finish(AcquisitionEnd::Stopped, "stopped after " + std::to_string(scans_.load()) + " scans", "");
}

// The fire line is written only here, on the acquisition thread, so the scan count at the
// moment of the write is known: scans read plus those buffered in the host (COMEDI.md §2.3).
void Acquisition::driveFireLine() {
  std::optional<std::uint64_t> fireAt;
  std::uint64_t pulse = 0;
  FireRecord fire;
  {
    std::lock_guard lock(mutex_);
    fireAt = fireAtScan_;
    pulse = pulseScans_;
    fire = fire_;
  }
  const bool active = lineActive_.load(std::memory_order_acquire);
  if (fireCancelled_.load(std::memory_order_acquire)) {
    if (active) {
      backend_.setFireLine(false);
      lineActive_.store(false, std::memory_order_release);
    }
    return;
  }
  if (!fireAt)
    return;
  const std::uint64_t read = scans_.load(std::memory_order_relaxed);
  const std::uint64_t acquired = read + backend_.bufferedBytes() / setup_.scanBytes();
  if (!fire.commanded && read >= *fireAt) {
    std::lock_guard lock(mutex_);
    if (fireCancelled_.load(std::memory_order_acquire))
      return;  // cancelled meanwhile
    backend_.setFireLine(true);
    lineActive_.store(true, std::memory_order_release);
    fire_.commanded = true;
    fire_.commandScanEstimate = acquired;
    log::get("daq")->info("fire line active at scan ~{}", acquired);
  } else if (fire.commanded && active && acquired >= fire.commandScanEstimate &&
             acquired - fire.commandScanEstimate >= pulse) {
    backend_.setFireLine(false);
    lineActive_.store(false, std::memory_order_release);
    std::lock_guard lock(mutex_);
    fire_.releaseScanEstimate = acquired;
  }
}

void Acquisition::assemble(const std::uint8_t* bytes, std::size_t count) {
  const std::size_t scanBytes = setup_.scanBytes();
  pending_.insert(pending_.end(), bytes, bytes + count);
  const std::size_t scans = pending_.size() / scanBytes;
  const std::size_t firstSample = record_.size();
  const std::size_t sampleBytes = static_cast<std::size_t>(setup_.sampleBytes);
  record_.resize(firstSample + scans * channels_);
  for (std::size_t i = 0; i < scans * channels_; ++i) {
    record_[firstSample + i] = decodeSample(&pending_[i * sampleBytes], setup_.sampleBytes);
  }
  pending_.erase(pending_.begin(),
                 pending_.begin() + static_cast<std::ptrdiff_t>(scans * scanBytes));
  acceptScans(firstSample, scans);
  std::lock_guard lock(mutex_);
  ++counters_.reads;
  if (!pending_.empty())
    ++counters_.partialReads;
}

void Acquisition::acceptScans(std::size_t firstSample, std::size_t scans) {
  if (scans == 0)
    return;
  const std::uint32_t* samples = &record_[firstSample];
  const std::uint64_t firstScan = scans_.load(std::memory_order_relaxed);
  std::vector<std::uint64_t> saturated(channels_, 0);
  std::optional<std::uint64_t> loopbackScan;
  for (std::size_t s = 0; s < scans; ++s) {
    for (std::size_t c = 0; c < channels_; ++c) {
      if (scaling_[c].isSaturated(samples[s * channels_ + c]))
        ++saturated[c];
    }
    if (loopback_ && !loopbackScan &&
        scaling_[*loopback_].volts(samples[s * channels_ + *loopback_]) > loopbackThresholdV_) {
      loopbackScan = firstScan + s;
    }
  }
  const std::size_t pushed = ring_.push(samples, scans);
  scans_.store(firstScan + scans, std::memory_order_release);
  {
    std::lock_guard lock(mutex_);
    for (std::size_t c = 0; c < channels_; ++c)
      counters_.saturated[c] += saturated[c];
    counters_.liveViewDropped += scans - pushed;
    if (loopbackScan && !fire_.loopbackScan)
      fire_.loopbackScan = loopbackScan;
  }
  if (options_.onChunk)
    options_.onChunk(Chunk{firstScan, scans, channels_, samples});
}

void Acquisition::finish(AcquisitionEnd end, std::string message, std::string hint) {
  if (forceFireLineSafe(backend_)) {
    lineActive_.store(false, std::memory_order_release);
  } else {
    message += "; the fire line could not be driven to its safe level";
    hint = "make the rig safe by hand: close the reservoir supply and vent it. " + hint;
  }
  try {
    backend_.stop();
  } catch (const std::exception& e) {
    log::get("daq")->warn("stopping the scan failed: {}", e.what());
  }
  {
    std::lock_guard lock(mutex_);
    outcome_ = AcquisitionOutcome{end, std::move(message), std::move(hint)};
    finished_.store(true, std::memory_order_release);
  }
  finishedChanged_.notify_all();
}

}  // namespace ats::daq
