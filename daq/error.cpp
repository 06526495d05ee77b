#include "error.h"

#include <utility>

namespace ats::daq {
namespace {

std::string composeMessage(const std::string& call, const std::string& libraryMessage,
                           const std::string& object) {
  std::string message = call + " failed";
  if (!object.empty())
    message += " on " + object;
  if (!libraryMessage.empty())
    message += ": " + libraryMessage;
  return message;
}

}  // namespace

Error::Error(Kind kind, std::string call, std::string libraryMessage, std::string object,
             std::string hint)
    : ats::Error(composeMessage(call, libraryMessage, object), std::move(hint)),
      kind_(kind),
      call_(std::move(call)),
      libraryMessage_(std::move(libraryMessage)),
      object_(std::move(object)) {}

const char* toString(Error::Kind kind) {
  switch (kind) {
    case Error::Kind::Configuration:
      return "configuration";
    case Error::Kind::Overrun:
      return "overrun";
    case Error::Kind::DeviceLost:
      return "device lost";
    case Error::Kind::Io:
      return "i/o";
  }
  return "?";
}

}  // namespace ats::daq
