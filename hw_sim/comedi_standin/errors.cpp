#include "errors.h"

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include <comedi_errno.h>

namespace ats::hw_sim::standin {
namespace {

// comedilib keeps its errno per thread; the acquisition thread and the thread that writes the
// fire line must not see each other's errors.
thread_local int tlsComediErrno = 0;
std::atomic<int> gLogLevel{1};

// The texts of lib/error.c, indexed by code − COMEDI_NOERROR.
constexpr const char* kLibraryTexts[] = {
    "No error",          "Unknown error",         "Bad comedi_t structure",
    "Invalid subdevice", "Invalid channel",       "Buffer overflow",
    "Buffer underflow",  "Command not supported", "Not supported",
};
constexpr int kLibraryTextCount =
    static_cast<int>(sizeof(kLibraryTexts) / sizeof(kLibraryTexts[0]));

void report(const char* kind) {
  if (gLogLevel.load() >= 2) {
    std::fprintf(stderr, "%s: %s\n", kind, errorText(tlsComediErrno));
  }
}

}  // namespace

int kernelError(int errnoValue) {
  tlsComediErrno = errnoValue;
  errno = errnoValue;
  report("libc error");
  return -1;
}

int libraryError(int comediErrnoValue) {
  tlsComediErrno = comediErrnoValue;
  report("internal error");
  return -1;
}

void setComediErrno(int value) {
  tlsComediErrno = value;
}

int comediErrno() {
  return tlsComediErrno;
}

int setLogLevel(int level) {
  return gLogLevel.exchange(level);
}

int logLevel() {
  return gLogLevel.load();
}

void initializeLogLevelFromEnvironment() {
  static std::atomic<bool> done{false};
  if (done.exchange(true)) {
    return;
  }
  if (const char* value = std::getenv("COMEDILIB_LOGLEVEL")) {
    gLogLevel.store(static_cast<int>(std::strtol(value, nullptr, 0)));
  }
}

const char* errorText(int errnum) {
  if (errnum >= COMEDI_NOERROR && errnum < COMEDI_NOERROR + kLibraryTextCount) {
    return kLibraryTexts[errnum - COMEDI_NOERROR];
  }
  return std::strerror(errnum);
}

}  // namespace ats::hw_sim::standin
