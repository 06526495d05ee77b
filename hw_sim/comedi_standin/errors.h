#pragma once

/// How the stand-in reports failures the way comedilib 0.11 does (COMEDI.md §6.3): a failing
/// "ioctl" sets libc `errno` and the thread-local `comedi_errno()` to a kernel errno value
/// (ENODEV, EBUSY, EINVAL ...), a failing library-side check sets only `comedi_errno()` to one of
/// the COMEDI_NOERROR+n codes of comedi_errno.h (EBAD_CT, EINVAL_SUBD, EBUF_OVR ...).
namespace ats::hw_sim::standin {

/// A failure the kernel would report: sets errno and comedi_errno. Returns -1 for convenience.
int kernelError(int errnoValue);

/// A failure comedilib itself detects (lib/error.c `internal_error`): sets comedi_errno only.
/// Returns -1 for convenience.
int libraryError(int comediErrno);

/// Sets comedi_errno without reporting (e.g. comedi_command copying errno after success).
void setComediErrno(int value);
int comediErrno();

/// comedi_loglevel: 1 by default, COMEDILIB_LOGLEVEL overrides it at the first comedi_open.
/// At 2 or more every error is printed to stderr, as the real library does.
int setLogLevel(int level);
int logLevel();
void initializeLogLevelFromEnvironment();

/// comedi_strerror: the library's own texts for COMEDI_NOERROR..ENOTSUPPORTED, strerror otherwise.
const char* errorText(int errnum);

}  // namespace ats::hw_sim::standin
