#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "hw_sim/rig_simulator.h"
#include "hw_sim/sim_settings.h"

/// The data path of a running command: a socket pair whose reader end is the fd that
/// comedi_fileno returns, and a producer thread that writes the simulated rig's scans to the
/// writer end, little-endian, in DMA-sized blocks (COMEDI.md §6.1, §6.3).
namespace ats::hw_sim::standin {

/// The simulated rig of one command, shared between the producer (which generates scans) and
/// whoever writes the fire line (which calls setFireLine) from another thread.
struct SimHandle {
  std::mutex mutex;
  std::unique_ptr<RigSimulator> simulator;
};

struct StreamConfig {
  std::size_t channels = 1;
  int sampleBytes = 2;
  std::uint64_t scanLimit = 0;  ///< TRIG_COUNT stop_arg; 0 = until cancelled (TRIG_NONE)
  double scanPeriodNs = 200'000;
  Pace pace = Pace::Realtime;
  double timeScale = 1;
  std::size_t chunkScans = 64;        ///< scans per DMA block
  std::size_t bufferBytes = 1 << 20;  ///< the emulated Comedi buffer
  bool partialReads = false;
  bool slowConsumer = false;
  std::optional<std::uint64_t> overrunAtScan;
  std::optional<std::uint64_t> deviceLossAtScan;
  bool waitForTrigger = false;  ///< TRIG_INT: nothing happens until trigger()
  std::uint64_t seed = 1;       ///< where blocks are split for partial reads
};

/// How a command's stream ended.
enum class StreamEnd {
  Running,
  Completed,   ///< every scan of a TRIG_COUNT run was written; the reader sees EOF after them
  Overflow,    ///< the buffer overflowed (or sim.faults.overrun_at_scan): EOF after the data
  DeviceLost,  ///< sim.faults.device_loss_at_scan: EOF after the data, the device is gone
  Cancelled,   ///< comedi_cancel / comedi_close
  ReaderGone,  ///< the reader end was closed under us
};

/// A reader fd whose writer is already closed: reads return 0 at once, poll() reports POLLIN.
/// The fd of a device with no command running.
int makeIdleReader();

/// Points `userFd` at `newReader`'s socket (dup2), keeping the file status flags (O_NONBLOCK)
/// the user set on `userFd`, and closes `newReader`. Whatever was unread on the old socket is
/// gone once its other references close.
void replaceReader(int userFd, int newReader);

class Stream {
 public:
  /// Creates the socket pair, puts its reader end on `userFd` and starts the producer.
  /// `onDeviceLost` runs on the producer thread before the reader can see the end.
  Stream(StreamConfig config, std::shared_ptr<SimHandle> sim, int userFd,
         std::function<void()> onDeviceLost);
  ~Stream();
  Stream(const Stream&) = delete;
  Stream& operator=(const Stream&) = delete;

  /// TRIG_INT: starts the scan. False if it was not waiting for a trigger.
  bool trigger();
  bool waitingForTrigger() const { return config_.waitForTrigger && !triggered_.load(); }

  /// Stops the producer (joins it). The unread data stays in the socket until the caller
  /// replaces the reader.
  void stop();

  StreamEnd end() const { return end_.load(); }
  bool running() const { return end() == StreamEnd::Running; }

  /// Bytes written to the socket and not read yet (FIONREAD on the reader end).
  std::size_t queuedBytes() const;

  /// comedi_poll: moves the scans acquired since the last DMA block into the buffer now.
  /// Returns the number of bytes moved.
  std::size_t flush(std::chrono::milliseconds timeout);

 private:
  struct Block;
  enum class SendResult { Ok, Overflow, ReaderGone };

  void run();
  void produce();
  SendResult send(const std::uint8_t* data, std::size_t size);
  void finish(StreamEnd how);

  StreamConfig config_;
  std::shared_ptr<SimHandle> sim_;
  std::function<void()> onDeviceLost_;
  int writer_ = -1;
  int monitor_ = -1;           ///< our own descriptor of the reader end, for FIONREAD
  std::size_t totalSent_ = 0;  ///< producer thread only

  std::atomic<StreamEnd> end_{StreamEnd::Running};
  std::atomic<bool> stop_{false};
  std::atomic<bool> triggered_{false};
  std::mutex mutex_;
  std::condition_variable wake_;
  bool flushRequested_ = false;  // guarded by mutex_
  bool flushDone_ = false;       // guarded by mutex_
  std::size_t flushedBytes_ = 0;
  std::condition_variable flushed_;
  std::thread thread_;
};

}  // namespace ats::hw_sim::standin
