#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <sys/types.h>

#include "daq/backend.h"

struct comedi_t_struct;
struct comedi_cmd_struct;

namespace ats::daq {

/// The Comedi card, through comedilib 0.11 (COMEDI.md): the command-test loop with the real
/// channel list, the granted rate read back, 16- or 32-bit samples, reads that may end anywhere,
/// EOF at the end of a counted scan, EPIPE after an overrun (data first), cancel, and a fire line
/// that may sit on another subdevice or another card (`comedi_dio_config` only on DIO
/// subdevices). Every failing comedilib call becomes a `daq::Error`.
class ComediBackend : public Backend {
 public:
  /// How bytes are read from the device file: `::read` on a card. Tests of the comedilib
  /// stand-in pass a seam here, because a socket cannot fail a read with EPIPE (COMEDI.md §6.1).
  using ReadFunction = std::function<ssize_t(int fd, void* buffer, std::size_t bytes)>;

  struct Options {
    std::string aiDevice = "/dev/comedi0";
    std::size_t bufferBytes = 0;  ///< kernel buffer to request; 0 keeps the driver's
    ReadFunction read;            ///< empty: ::read
  };

  explicit ComediBackend(Options options);
  ~ComediBackend() override;
  ComediBackend(const ComediBackend&) = delete;
  ComediBackend& operator=(const ComediBackend&) = delete;

  DeviceInfo describe() const override;
  ScanSetup setupScan(const ScanRequest& request) override;
  void start() override;
  ReadResult read(std::uint8_t* buffer, std::size_t capacity,
                  std::chrono::milliseconds timeout) override;
  std::size_t bufferedBytes() override;
  void stop() override;
  void configureFireLine(const FireLineSpec& line) override;
  void setFireLine(bool active) override;
  bool fireLineActive() override;

 private:
  struct Closer {
    void operator()(comedi_t_struct* device) const;
  };
  using DevicePtr = std::unique_ptr<comedi_t_struct, Closer>;

  static DevicePtr open(const std::string& path);
  comedi_t_struct* fireDevice() const;
  void checkChannelList(const ScanRequest& request) const;
  void prepareCommand(const ScanRequest& request);
  void testCommandUntilValid(const ScanRequest& request);
  std::uint64_t grantedPeriodNs() const;
  ScanSetup describeGrant(const ScanRequest& request) const;
  std::vector<Polynomial> converters(const ScanRequest& request,
                                     std::vector<bool>& softCalibrated) const;
  std::string aiObject(int channel = -1) const;
  std::string fireObject() const;

  Options options_;
  DevicePtr ai_;
  DevicePtr separateFireDevice_;  // when the fire line is on another card
  int subdevice_ = -1;
  std::vector<unsigned> chanlist_;
  std::unique_ptr<comedi_cmd_struct> command_;
  bool internalStart_ = false;  // the driver starts on TRIG_INT only
  bool running_ = false;
  bool fireConfigured_ = false;
  FireLineSpec fire_;
};

}  // namespace ats::daq
