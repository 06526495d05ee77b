#pragma once

#include <string>

#include "model/error.h"

namespace ats::daq {

/// A failure of the data-acquisition layer, converted once at the backend boundary
/// (ARCHITECTURE.md §5.3): which library call failed, the library's own message, the object it
/// failed on (device, subdevice, channel) and what the user can do. Nothing above `daq/` sees a
/// Comedi return code or errno.
class Error : public ats::Error {
 public:
  enum class Kind {
    Configuration,  ///< the rig file asks for something the device cannot do
    Overrun,        ///< the device buffer overflowed: the scans after the gap are lost
    DeviceLost,     ///< the device vanished or stopped answering
    Io,             ///< any other failing call
  };

  /// `call` names the failing function (e.g. "comedi_command_test"), `libraryMessage` is the
  /// library's text (comedi_strerror, strerror), `object` names what it failed on
  /// (e.g. "/dev/comedi0 subdevice 0 channel 3") and `hint` says what to do.
  Error(Kind kind, std::string call, std::string libraryMessage, std::string object,
        std::string hint);

  Kind kind() const noexcept { return kind_; }
  const std::string& call() const noexcept { return call_; }
  const std::string& libraryMessage() const noexcept { return libraryMessage_; }
  const std::string& object() const noexcept { return object_; }

 private:
  Kind kind_;
  std::string call_;
  std::string libraryMessage_;
  std::string object_;
};

const char* toString(Error::Kind kind);

}  // namespace ats::daq
