#pragma once

/// The stand-in's own entry points (version node ATS_STANDIN_1.0), for the things a socket
/// cannot express (COMEDI.md §6.1, §6.3). A program linked against the real libcomedi looks them
/// up at run time with dlsym(RTLD_DEFAULT, ...): they exist only when the stand-in is loaded.
///
///   int ats_standin_overflowed(int fd);     1 once the last command on the comedi_fileno `fd`
///                                           ended by a buffer overflow (the EOF that follows the
///                                           data is, on a real device, read() = -1/EPIPE); else 0
///   int ats_standin_device_lost(int fd);    1 once the device of `fd` has vanished (the EOF
///                                           that follows is read() = -1/ENODEV); else 0
///   int ats_standin_fire_line_level(void);  the physical level (0/1) of the rig's fire line,
///                                           -1 before any rig file was loaded
namespace ats::hw_sim::standin {

using FdQueryFunction = int (*)(int fd);
using LevelQueryFunction = int (*)();

inline constexpr const char* kOverflowedSymbol = "ats_standin_overflowed";
inline constexpr const char* kDeviceLostSymbol = "ats_standin_device_lost";
inline constexpr const char* kFireLineLevelSymbol = "ats_standin_fire_line_level";

}  // namespace ats::hw_sim::standin
