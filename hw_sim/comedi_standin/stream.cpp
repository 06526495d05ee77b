#include "stream.h"

#include <fcntl.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <deque>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

namespace ats::hw_sim::standin {
namespace {

using Clock = std::chrono::steady_clock;

/// Most scans generated in one call, so the simulator lock is never held for long.
constexpr std::size_t kGenerateStep = 4096;
/// How often the realtime producer looks at the wall clock: the resolution with which a fire
/// line write lands in the data.
constexpr auto kRealtimeTick = std::chrono::microseconds(1000);
/// How often the lock-step (Pace::Fast) producer checks whether the reader has drained.
constexpr auto kFastPoll = std::chrono::microseconds(200);

std::system_error systemError(const char* what) {
  return std::system_error(errno, std::generic_category(), what);
}

void encode(const std::vector<std::uint32_t>& raw, int sampleBytes,
            std::vector<std::uint8_t>& out) {
  for (const std::uint32_t value : raw) {
    for (int b = 0; b < sampleBytes; ++b) {
      out.push_back(static_cast<std::uint8_t>((value >> (8 * b)) & 0xffU));
    }
  }
}

}  // namespace

/// One DMA block on its way into the socket. With partial reads the newest block is sent in
/// two parts, the first ending at an odd byte count (inside a sample), the rest later.
struct Stream::Block {
  std::vector<std::uint8_t> bytes;
  std::size_t sent = 0;
  bool split = false;
};

int makeIdleReader() {
  int fds[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, fds) != 0) {
    throw systemError("socketpair");
  }
  ::close(fds[1]);
  return fds[0];
}

void replaceReader(int userFd, int newReader) {
  const int statusFlags = ::fcntl(userFd, F_GETFL);
  if (::dup2(newReader, userFd) < 0) {
    const auto error = systemError("dup2");
    ::close(newReader);
    throw error;
  }
  ::close(newReader);
  if (statusFlags >= 0) {
    ::fcntl(userFd, F_SETFL, statusFlags & (O_NONBLOCK | O_ASYNC));
  }
}

Stream::Stream(StreamConfig config, std::shared_ptr<SimHandle> sim, int userFd,
               std::function<void()> onDeviceLost)
    : config_(std::move(config)), sim_(std::move(sim)), onDeviceLost_(std::move(onDeviceLost)) {
  int fds[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, fds) != 0) {
    throw systemError("socketpair");
  }
  writer_ = fds[1];
  // Room for the emulated buffer plus the kernel's per-message overhead, so that the
  // stand-in's own accounting (queued + block > buffer) is what decides an overflow. Without
  // CAP_NET_ADMIN (SO_SNDBUFFORCE) the kernel caps SO_SNDBUF at net.core.wmem_max; then EAGAIN
  // may come first, which is an overflow too, only an earlier one.
  const std::size_t wanted = std::min<std::size_t>(config_.bufferBytes * 4, 1U << 30);
  const int sndbuf = static_cast<int>(std::max<std::size_t>(wanted, 65536));
  if (::setsockopt(writer_, SOL_SOCKET, SO_SNDBUFFORCE, &sndbuf, sizeof sndbuf) != 0) {
    ::setsockopt(writer_, SOL_SOCKET, SO_SNDBUF, &sndbuf, sizeof sndbuf);
  }

  monitor_ = ::fcntl(fds[0], F_DUPFD_CLOEXEC, 0);
  if (monitor_ < 0) {
    const auto error = systemError("fcntl(F_DUPFD_CLOEXEC)");
    ::close(fds[0]);
    ::close(writer_);
    throw error;
  }
  try {
    replaceReader(userFd, fds[0]);
  } catch (...) {
    ::close(monitor_);
    ::close(writer_);
    throw;
  }
  thread_ = std::thread([this] { run(); });
}

Stream::~Stream() {
  stop();
  ::close(writer_);
  ::close(monitor_);
}

bool Stream::trigger() {
  if (!config_.waitForTrigger || triggered_.exchange(true)) {
    return false;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  wake_.notify_all();
  return true;
}

void Stream::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
    wake_.notify_all();
  }
  if (thread_.joinable()) {
    thread_.join();
  }
  StreamEnd expected = StreamEnd::Running;
  end_.compare_exchange_strong(expected, StreamEnd::Cancelled);
}

std::size_t Stream::queuedBytes() const {
  int n = 0;
  if (::ioctl(monitor_, FIONREAD, &n) != 0 || n < 0) {
    return 0;
  }
  return static_cast<std::size_t>(n);
}

std::size_t Stream::flush(std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  if (!running()) {
    return 0;
  }
  flushRequested_ = true;
  flushDone_ = false;
  wake_.notify_all();
  flushed_.wait_for(lock, timeout, [this] { return flushDone_ || !running(); });
  return flushDone_ ? flushedBytes_ : 0;
}

void Stream::finish(StreamEnd how) {
  if (how == StreamEnd::DeviceLost && onDeviceLost_) {
    onDeviceLost_();
  }
  // Publish how the command ended before the reader can see the end of the data.
  end_.store(how);
  ::shutdown(writer_, SHUT_WR);
  std::lock_guard<std::mutex> lock(mutex_);
  flushed_.notify_all();
}

void Stream::run() {
  try {
    produce();
  } catch (const std::exception&) {
    // The simulator failed mid-run: the device stops, like a board whose FIFO broke.
    if (running()) {
      finish(StreamEnd::Overflow);
    }
  }
}

Stream::SendResult Stream::send(const std::uint8_t* data, std::size_t size) {
  std::size_t queued = queuedBytes();
  if (config_.slowConsumer) {
    // The host reads at half the rate the ADC writes: the buffer fills whatever the real
    // reader does, so the overflow comes after about twice the buffer size.
    queued = std::max(queued, totalSent_ / 2);
  }
  const std::size_t room = config_.bufferBytes > queued ? config_.bufferBytes - queued : 0;
  bool overflow = false;
  if (size > room) {
    // As comedi_buf_write_samples does: write the whole samples that fit, then overflow.
    size = room - room % static_cast<std::size_t>(config_.sampleBytes);
    overflow = true;
  }
  while (size > 0) {
    const ssize_t n = ::send(writer_, data, size, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EINTR) {
        continue;
      }
      if (errno == EAGAIN || errno == EWOULDBLOCK) {
        return SendResult::Overflow;
      }
      return SendResult::ReaderGone;
    }
    data += n;
    size -= static_cast<std::size_t>(n);
    totalSent_ += static_cast<std::size_t>(n);
  }
  return overflow ? SendResult::Overflow : SendResult::Ok;
}

void Stream::produce() {
  const StreamConfig& c = config_;
  {
    std::unique_lock<std::mutex> lock(mutex_);
    wake_.wait(lock,
               [this] { return stop_.load() || !config_.waitForTrigger || triggered_.load(); });
  }
  if (stop_) {
    return;
  }

  constexpr std::uint64_t kUnlimited = std::numeric_limits<std::uint64_t>::max();
  const std::uint64_t scanLimit = c.scanLimit > 0 ? c.scanLimit : kUnlimited;
  // The transport faults end the run after exactly that many scans.
  std::uint64_t faultScan = kUnlimited;
  StreamEnd faultEnd = StreamEnd::Completed;
  if (c.overrunAtScan && *c.overrunAtScan < faultScan) {
    faultScan = *c.overrunAtScan;
    faultEnd = StreamEnd::Overflow;
  }
  if (c.deviceLossAtScan && *c.deviceLossAtScan < faultScan) {
    faultScan = *c.deviceLossAtScan;
    faultEnd = StreamEnd::DeviceLost;
  }
  const std::uint64_t lastScan = std::min(scanLimit, faultScan);
  const StreamEnd endAtLast = faultScan <= scanLimit ? faultEnd : StreamEnd::Completed;

  const std::size_t scanBytes = c.channels * static_cast<std::size_t>(c.sampleBytes);
  const std::size_t chunk = std::max<std::size_t>(c.chunkScans, 1);
  const double wallNsPerScan = c.scanPeriodNs / std::max(c.timeScale, 1e-9);
  const bool lockStep = c.pace == Pace::Fast && !c.slowConsumer;

  std::mt19937_64 splitRng(c.seed ^ 0x9e3779b97f4a7c15ULL);
  std::deque<Block> outbox;
  std::vector<std::uint8_t> acquired;  // scans generated but not yet in a DMA block
  std::size_t acquiredScans = 0;
  std::uint64_t generated = 0;
  std::vector<std::uint32_t> raw;
  const Clock::time_point t0 = Clock::now();

  while (!stop_) {
    bool flushNow = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      flushNow = flushRequested_;
    }

    // 1. Acquire: how far the fake ADC has got.
    std::uint64_t target = generated;
    if (c.slowConsumer && c.pace == Pace::Fast) {
      // As fast as the simulator runs; the host model (see send) falls behind.
      target = generated + chunk;
    } else if (lockStep) {
      if (outbox.empty() && queuedBytes() == 0) {
        target = generated + chunk;
      }
    } else {
      const double elapsedNs = std::chrono::duration<double, std::nano>(Clock::now() - t0).count();
      const double due = std::floor(elapsedNs / wallNsPerScan);
      target =
          due >= static_cast<double>(kUnlimited) ? kUnlimited : static_cast<std::uint64_t>(due);
    }
    target = std::min(target, lastScan);
    while (generated < target) {
      const auto n =
          static_cast<std::size_t>(std::min<std::uint64_t>(target - generated, kGenerateStep));
      raw.resize(n * c.channels);
      {
        std::lock_guard<std::mutex> lock(sim_->mutex);
        sim_->simulator->generate(n, raw.data());
      }
      encode(raw, c.sampleBytes, acquired);
      acquiredScans += n;
      generated += n;
    }

    // 2. The DMA engine: whole blocks, the short last one, or everything on comedi_poll.
    std::size_t flushed = 0;
    auto from = acquired.begin();
    while (acquiredScans > 0 && (acquiredScans >= chunk || generated == lastScan || flushNow)) {
      const std::size_t scans = std::min(acquiredScans, chunk);
      const auto bytes = static_cast<std::ptrdiff_t>(scans * scanBytes);
      Block block;
      block.bytes.assign(from, from + bytes);
      from += bytes;
      acquiredScans -= scans;
      flushed += static_cast<std::size_t>(bytes);
      outbox.push_back(std::move(block));
    }
    acquired.erase(acquired.begin(), from);

    // 3. Into the buffer. A split block's rest waits for the next round (in lock step, for the
    // reader to have drained the first part) so the reader sees a read end inside a sample.
    SendResult result = SendResult::Ok;
    while (!outbox.empty() && result == SendResult::Ok) {
      Block& block = outbox.front();
      std::size_t upTo = block.bytes.size();
      if (c.partialReads && !block.split && block.sent == 0 && outbox.size() == 1 &&
          block.bytes.size() > 1) {
        std::uniform_int_distribution<std::size_t> pick(0, (block.bytes.size() - 2) / 2);
        upTo = 1 + 2 * pick(splitRng);  // odd: inside a sample
        block.split = true;
      } else if (block.split && block.sent > 0 && lockStep && queuedBytes() > 0) {
        break;
      }
      result = send(block.bytes.data() + block.sent, upTo - block.sent);
      block.sent = upTo;
      if (block.sent == block.bytes.size()) {
        outbox.pop_front();
      } else {
        break;
      }
    }
    if (flushNow) {
      std::lock_guard<std::mutex> lock(mutex_);
      flushRequested_ = false;
      flushDone_ = true;
      flushedBytes_ = flushed;
      flushed_.notify_all();
    }
    if (result == SendResult::Overflow) {
      finish(StreamEnd::Overflow);
      return;
    }
    if (result == SendResult::ReaderGone) {
      finish(StreamEnd::ReaderGone);
      return;
    }
    if (generated == lastScan && acquiredScans == 0 && outbox.empty()) {
      finish(endAtLast);
      return;
    }

    // 4. Wait for the next tick (or a stop, trigger or flush request).
    std::unique_lock<std::mutex> lock(mutex_);
    if (c.slowConsumer && c.pace == Pace::Fast) {
      continue;
    }
    const auto pause = lockStep ? std::chrono::duration_cast<Clock::duration>(kFastPoll)
                                : std::chrono::duration_cast<Clock::duration>(kRealtimeTick);
    wake_.wait_for(lock, pause, [this] { return stop_.load() || flushRequested_; });
  }
}

}  // namespace ats::hw_sim::standin
