// The comedilib stand-in (hw_sim/comedi_standin) through the plain comedilib C API, from a binary
// linked against the real -lcomedi and run with the stand-in on LD_LIBRARY_PATH: the version
// nodes, the emulated boards' command tests, the stream's ends and faults, the fire-line loop-back.

#include <comedi_errno.h>
#include <comedilib.h>
#include <dlfcn.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "hw_sim/comedi_standin/standin_seam.h"
#include "tests/support/cases.h"

namespace {

using nlohmann::json;
namespace seam = ats::hw_sim::standin;

template <typename Function>
Function standinFunction(const char* name) {
  return reinterpret_cast<Function>(dlsym(RTLD_DEFAULT, name));
}

int overflowed(int fd) {
  static auto* f = standinFunction<seam::FdQueryFunction>(seam::kOverflowedSymbol);
  return f != nullptr ? f(fd) : -1;
}

int deviceLost(int fd) {
  static auto* f = standinFunction<seam::FdQueryFunction>(seam::kDeviceLostSymbol);
  return f != nullptr ? f(fd) : -1;
}

int fireLineLevel() {
  static auto* f = standinFunction<seam::LevelQueryFunction>(seam::kFireLineLevelSymbol);
  return f != nullptr ? f() : -2;
}

struct Closer {
  void operator()(comedi_t* dev) const { comedi_close(dev); }
};
using Device = std::unique_ptr<comedi_t, Closer>;

/// What a reader got from the stream: the bytes, the size of every read(), and how it ended.
struct Received {
  std::vector<std::uint8_t> bytes;
  std::vector<std::size_t> reads;
  bool eof = false;
};

/// Reads until EOF or until `limit` bytes have arrived, waiting at most 10 s for each read.
Received readStream(int fd, std::size_t limit = SIZE_MAX) {
  Received r;
  std::vector<std::uint8_t> buffer(1 << 16);
  while (r.bytes.size() < limit) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 10000) != 1) {
      ADD_FAILURE() << "no data within 10 s after " << r.bytes.size() << " bytes";
      break;
    }
    const std::size_t want = std::min(buffer.size(), limit - r.bytes.size());
    const ssize_t n = ::read(fd, buffer.data(), want);
    if (n < 0) {
      ADD_FAILURE() << "read: " << std::strerror(errno);
      break;
    }
    if (n == 0) {
      r.eof = true;
      break;
    }
    r.reads.push_back(static_cast<std::size_t>(n));
    r.bytes.insert(r.bytes.end(), buffer.begin(), buffer.begin() + n);
  }
  return r;
}

/// Little-endian samples of `sampleBytes` each.
std::vector<std::uint32_t> samples(const std::vector<std::uint8_t>& bytes, int sampleBytes) {
  std::vector<std::uint32_t> out;
  const auto width = static_cast<std::size_t>(sampleBytes);
  for (std::size_t i = 0; i + width <= bytes.size(); i += width) {
    std::uint32_t v = 0;
    for (std::size_t b = 0; b < width; ++b) {
      v |= static_cast<std::uint32_t>(bytes[i + b]) << (8 * b);
    }
    out.push_back(v);
  }
  return out;
}

int fionread(int fd) {
  int n = -1;
  ::ioctl(fd, FIONREAD, &n);
  return n;
}

/// A hand-built timed command: convert NOW (A2150) or TIMER (NI), `period` per scan.
comedi_cmd timedCommand(std::vector<unsigned>& chanlist, unsigned periodNs, bool simultaneous,
                        unsigned stopSrc, unsigned stopArg) {
  comedi_cmd cmd{};
  cmd.subdev = 0;
  cmd.start_src = TRIG_NOW;
  cmd.scan_begin_src = TRIG_TIMER;
  cmd.scan_begin_arg = periodNs;
  cmd.convert_src = simultaneous ? TRIG_NOW : TRIG_TIMER;
  cmd.convert_arg = simultaneous ? 0 : periodNs / static_cast<unsigned>(chanlist.size());
  cmd.scan_end_src = TRIG_COUNT;
  cmd.scan_end_arg = static_cast<unsigned>(chanlist.size());
  cmd.stop_src = stopSrc;
  cmd.stop_arg = stopArg;
  cmd.chanlist = chanlist.data();
  cmd.chanlist_len = static_cast<unsigned>(chanlist.size());
  return cmd;
}

std::vector<unsigned> chanlist(unsigned channels, unsigned range) {
  std::vector<unsigned> list;
  for (unsigned c = 0; c < channels; ++c) {
    list.push_back(CR_PACK(c, range, AREF_GROUND));
  }
  return list;
}

/// One instruction of an instruction list, on subdevice 0, channel 0.
comedi_insn instruction(unsigned type, lsampl_t* data, unsigned n) {
  comedi_insn insn{};
  insn.insn = type;
  insn.n = n;
  insn.data = data;
  return insn;
}

/// A rig patch for the tests of DMA-block delivery: `sim` at real-time pace, every read a
/// whole block (no partial reads), plus `settings`.
json realtimeBlocks(json settings) {
  settings["pace"] = "realtime";
  settings["faults"]["partial_reads"] = false;
  return {{"sim", settings}};
}

/// The tests' scan period: 200 µs, 5 kHz.
constexpr unsigned kScanPeriodNs = 200000;

/// Each test writes its own rig file (the shipped AT-A2150S rig with a separate 8255 card,
/// changed by a JSON merge patch) and points the stand-in at it.
class Standin : public ::testing::Test {
 protected:
  void TearDown() override {
    for (const auto& path : files_) {
      std::filesystem::remove(path);
    }
  }

  /// `profile`: the board; `patch`: merged into the rig file (e.g. sim.faults).
  std::string useRig(const std::string& profile, const json& patch = json::object()) {
    std::ifstream in(ats::test::configPath("a2150s_dio.rig.json"));
    json rig = json::parse(in);
    rig["sim"]["case"] = ats::test::configPath("bag_a_ats.case.json");
    rig["sim"]["pace"] = "fast";
    rig["sim"]["board_profile"] = profile;
    mSeries_ = profile == "ni_m";
    if (mSeries_) {
      // The M-series rig: ±5 V inputs and the fire line on the board's own DIO subdevice.
      for (auto& channel : rig["channels"]) {
        channel["range"] = 1;
      }
      rig["fire_line"]["device"] = "/dev/comedi0";
      rig["fire_line"]["subdevice"] = 2;
    }
    // Built once per rig, so every command of a test points at the same channel list.
    scanChannels_ = chanlist(4, mSeries_ ? 1 : 0);
    rig.merge_patch(patch);
    const auto path = std::filesystem::temp_directory_path() /
                      ("ats-standin-test-" + std::to_string(::getpid()) + "-" +
                       std::to_string(files_.size()) + ".rig.json");
    std::ofstream(path) << rig.dump(2);
    files_.push_back(path);
    ::setenv("ATS_COMEDI_STANDIN_RIG", path.c_str(), 1);
    return path.string();
  }

  static Device open(const char* path) {
    comedi_t* dev = comedi_open(path);
    EXPECT_NE(dev, nullptr) << "comedi_open(" << path << "): " << comedi_strerror(comedi_errno());
    return Device(dev);
  }

  /// useRig, then its analog board, /dev/comedi0.
  Device openBoard(const std::string& profile, const json& patch = json::object()) {
    useRig(profile, patch);
    return open("/dev/comedi0");
  }

  /// The tests' acquisition on the rig's board: its channels 0–3 at their range, every
  /// `periodNs`, converted all at once on the A2150 and one after the other on the M series.
  comedi_cmd fourChannelScan(unsigned periodNs, unsigned stopSrc, unsigned stopArg) {
    return timedCommand(scanChannels_, periodNs, !mSeries_, stopSrc, stopArg);
  }

  /// Starts fourChannelScan at 5 kHz on `dev`. Returns its data descriptor (comedi_fileno), or
  /// -1 with a test failure if comedi_command refuses it.
  int startScan(comedi_t* dev, unsigned stopSrc, unsigned stopArg) {
    comedi_cmd cmd = fourChannelScan(kScanPeriodNs, stopSrc, stopArg);
    if (comedi_command(dev, &cmd) != 0) {
      ADD_FAILURE() << "comedi_command: " << comedi_strerror(comedi_errno());
      return -1;
    }
    return comedi_fileno(dev);
  }

  /// A run of `scans` scans of fourChannelScan at 5 kHz, read to its end (nothing if refused).
  Received acquire(comedi_t* dev, unsigned scans) {
    const int fd = startScan(dev, TRIG_COUNT, scans);
    return fd < 0 ? Received{} : readStream(fd);
  }

  /// comedi_command_test of fourChannelScan asking for `periodNs` under the CMDF_* `flags`: the
  /// stage it returns and the scan period it edits in.
  std::pair<int, unsigned> testScanPeriod(comedi_t* dev, unsigned periodNs, unsigned flags = 0) {
    comedi_cmd cmd = fourChannelScan(periodNs, TRIG_COUNT, 10);
    cmd.flags = flags;
    const int stage = comedi_command_test(dev, &cmd);
    return {stage, cmd.scan_begin_arg};
  }

 private:
  std::vector<std::filesystem::path> files_;
  bool mSeries_ = false;
  std::vector<unsigned> scanChannels_;
};

TEST(StandinLibrary, IsTheLoadedLibcomedi) {
  ASSERT_NE(dlsym(RTLD_DEFAULT, "ats_standin_overflowed"), nullptr)
      << "run with the stand-in on LD_LIBRARY_PATH (CTest sets it to the build's standin/)";
  Dl_info info{};
  ASSERT_NE(dladdr(dlsym(RTLD_DEFAULT, "comedi_open"), &info), 0);
  EXPECT_NE(std::string(info.dli_fname).find("standin/libcomedi.so.0"), std::string::npos)
      << info.dli_fname;
}

TEST(StandinLibrary, CarriesTheRealVersionNodes) {
  // The binary is linked with -z now, so every symbol it uses resolved at start-up; these are the
  // versions a binary linked against the real library asks for, and the hidden old ones.
  void* timed5 = dlvsym(RTLD_DEFAULT, "comedi_get_cmd_generic_timed", "v0.9.0");
  void* timed4 = dlvsym(RTLD_DEFAULT, "comedi_get_cmd_generic_timed", "v0.7.18");
  ASSERT_NE(timed5, nullptr);
  ASSERT_NE(timed4, nullptr);
  EXPECT_NE(timed5, timed4);
  EXPECT_EQ(timed5, dlsym(RTLD_DEFAULT, "comedi_get_cmd_generic_timed"));  // the default
  EXPECT_NE(dlvsym(RTLD_DEFAULT, "comedi_get_subdevice_flags", "v0.8.0"), nullptr);
  EXPECT_NE(dlvsym(RTLD_DEFAULT, "comedi_get_subdevice_flags", "v0.7.18"), nullptr);
  EXPECT_NE(dlvsym(RTLD_DEFAULT, "comedi_open", "v0.7.18"), nullptr);
  EXPECT_NE(dlvsym(RTLD_DEFAULT, "comedi_get_read_subdevice", "v0.7.19"), nullptr);
  EXPECT_NE(dlvsym(RTLD_DEFAULT, "comedi_parse_calibration_file", "v0.7.20"), nullptr);
  EXPECT_NE(dlvsym(RTLD_DEFAULT, "comedi_to_physical", "v0.8.0"), nullptr);
  EXPECT_NE(dlvsym(RTLD_DEFAULT, "comedi_internal_trigger", "v0.9.0"), nullptr);
  EXPECT_NE(dlvsym(RTLD_DEFAULT, "comedi_set_read_subdevice", "v0.11.0"), nullptr);
  EXPECT_NE(dlvsym(RTLD_DEFAULT, "ats_standin_fire_line_level", "ATS_STANDIN_1.0"), nullptr);
}

TEST_F(Standin, OpenWithoutARigFileSaysWhatToSet) {
  ::unsetenv("ATS_COMEDI_STANDIN_RIG");
  ::testing::internal::CaptureStderr();
  comedi_t* dev = comedi_open("/dev/comedi0");
  const std::string message = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(dev, nullptr);
  EXPECT_EQ(comedi_errno(), ENOENT);
  EXPECT_NE(message.find("ATS_COMEDI_STANDIN_RIG"), std::string::npos) << message;
  EXPECT_EQ(std::count(message.begin(), message.end(), '\n'), 1) << message;
}

TEST_F(Standin, APathTheRigDoesNotNameIsAMissingDevice) {
  useRig("a2150s");
  EXPECT_EQ(comedi_open("/dev/comedi7"), nullptr);
  EXPECT_EQ(comedi_errno(), ENOENT);
  EXPECT_STREQ(comedi_strerror(comedi_errno()), std::strerror(ENOENT));
}

TEST_F(Standin, TheA2150HasOneFourChannelAnalogInputOnly) {
  Device dev = openBoard("a2150c");
  ASSERT_TRUE(dev);
  EXPECT_STREQ(comedi_get_driver_name(dev.get()), "ni_at_a2150");
  EXPECT_STREQ(comedi_get_board_name(dev.get()), "at-a2150c");
  EXPECT_EQ(comedi_get_n_subdevices(dev.get()), 1);
  EXPECT_EQ(comedi_get_subdevice_type(dev.get(), 0), COMEDI_SUBD_AI);
  EXPECT_EQ(comedi_get_read_subdevice(dev.get()), 0);
  EXPECT_EQ(comedi_get_n_channels(dev.get(), 0), 4);
  EXPECT_EQ(comedi_get_maxdata(dev.get(), 0, 0), 0xffffu);
  ASSERT_EQ(comedi_get_n_ranges(dev.get(), 0, 0), 1);
  const comedi_range* r = comedi_get_range(dev.get(), 0, 0, 0);
  ASSERT_NE(r, nullptr);
  EXPECT_DOUBLE_EQ(r->min, -2.828);
  EXPECT_DOUBLE_EQ(r->max, 2.828);
  const int flags = comedi_get_subdevice_flags(dev.get(), 0);
  EXPECT_TRUE(flags & SDF_CMD_READ);
  EXPECT_TRUE(flags & SDF_GROUND);
  EXPECT_TRUE(flags & SDF_OTHER);
  EXPECT_FALSE(flags & SDF_LSAMPL);  // 2-byte samples
  EXPECT_FALSE(flags & SDF_DIFF);
  EXPECT_EQ(comedi_find_subdevice_by_type(dev.get(), COMEDI_SUBD_DIO, 0), -1);
  EXPECT_EQ(comedi_get_n_channels(dev.get(), 1), -1);
  EXPECT_EQ(comedi_errno(), EINVAL_SUBD);
}

TEST_F(Standin, A2150CommandTestReturnsTheFirstFailingStageAndEditsTheCommand) {
  Device dev = openBoard("a2150c");
  ASSERT_TRUE(dev);

  comedi_cmd cmd = fourChannelScan(181408, TRIG_COUNT, 100);
  cmd.start_src = TRIG_INT;  // the A2150 has no internal trigger
  EXPECT_EQ(comedi_command_test(dev.get(), &cmd), 1);
  EXPECT_EQ(cmd.start_src, 0u);  // the unsupported bit was cleared

  cmd = fourChannelScan(181408, TRIG_COUNT, 100);
  cmd.start_src = TRIG_NOW | TRIG_EXT;
  EXPECT_EQ(comedi_command_test(dev.get(), &cmd), 2);

  cmd = fourChannelScan(181408, TRIG_COUNT, 100);
  cmd.start_arg = 7;
  cmd.scan_end_arg = 3;
  EXPECT_EQ(comedi_command_test(dev.get(), &cmd), 3);
  EXPECT_EQ(cmd.start_arg, 0u);
  EXPECT_EQ(cmd.scan_end_arg, 4u);

  cmd = fourChannelScan(200000, TRIG_COUNT, 100);
  EXPECT_EQ(comedi_command_test(dev.get(), &cmd), 4);
  EXPECT_EQ(cmd.scan_begin_arg, 181408u);
  EXPECT_EQ(comedi_command_test(dev.get(), &cmd), 0);  // converges on the second call

  std::vector<unsigned> three = chanlist(3, 0);
  cmd = timedCommand(three, 181408, true, TRIG_COUNT, 100);
  EXPECT_EQ(comedi_command_test(dev.get(), &cmd), 5);
  cmd.chanlist = nullptr;  // stage 5 only runs with a channel list
  EXPECT_EQ(comedi_command_test(dev.get(), &cmd), 0);

  std::vector<unsigned> pair = {CR_PACK(1, 0, AREF_GROUND), CR_PACK(2, 0, AREF_GROUND)};
  cmd = timedCommand(pair, 181408, true, TRIG_COUNT, 100);
  EXPECT_EQ(comedi_command_test(dev.get(), &cmd), 5);  // a pair is 0,1 or 2,3
  std::vector<unsigned> mixedAref = {CR_PACK(0, 0, AREF_GROUND), CR_PACK(1, 0, AREF_OTHER)};
  cmd = timedCommand(mixedAref, 181408, true, TRIG_COUNT, 100);
  EXPECT_EQ(comedi_command_test(dev.get(), &cmd), 5);  // channels 0/1 share their aref

  std::vector<unsigned> badRange = {CR_PACK(0, 1, AREF_GROUND)};
  cmd = timedCommand(badRange, 181408, true, TRIG_COUNT, 100);
  EXPECT_EQ(comedi_command_test(dev.get(), &cmd), -1);
  EXPECT_EQ(errno, EINVAL);
}

TEST_F(Standin, TheA2150CCannotDo5kHzAndRoundsPerTheCommandFlags) {
  Device dev = openBoard("a2150c");
  ASSERT_TRUE(dev);
  const std::pair<int, unsigned> nearest = testScanPeriod(dev.get(), 200000);
  EXPECT_EQ(nearest, std::pair(4, 181408u));  // 22676 ns × 8
  EXPECT_NEAR(1e9 / nearest.second, 5512.4, 0.05);
  EXPECT_EQ(testScanPeriod(dev.get(), 200000, CMDF_ROUND_UP),
            std::pair(4, 250000u));  // 31250 ns × 8 = 4 kHz
  EXPECT_EQ(testScanPeriod(dev.get(), 200000, CMDF_ROUND_DOWN), std::pair(4, 181408u));
  EXPECT_EQ(testScanPeriod(dev.get(), 10000), std::pair(4, 19531u));  // the fastest the C scans
}

TEST_F(Standin, TheA2150SScansAtExactly5kHz) {
  Device dev = openBoard("a2150s");
  ASSERT_TRUE(dev);
  EXPECT_STREQ(comedi_get_board_name(dev.get()), "at-a2150s");
  EXPECT_EQ(testScanPeriod(dev.get(), 200000), std::pair(0, 200000u));  // 50000 ns × 4
  EXPECT_EQ(testScanPeriod(dev.get(), 181408), std::pair(4, 166668u));  // 41667 ns × 4, nearest
}

TEST_F(Standin, GenericTimedLeavesTheChanlistNullAndStopArgTwo) {
  Device dev = openBoard("a2150c");
  ASSERT_TRUE(dev);
  comedi_cmd cmd = fourChannelScan(1, TRIG_NONE, 0);  // every field to be overwritten
  ASSERT_EQ(comedi_get_cmd_generic_timed(dev.get(), 0, &cmd, 4, 200000), 0);
  EXPECT_EQ(cmd.chanlist, nullptr);
  EXPECT_EQ(cmd.chanlist_len, 4u);
  EXPECT_EQ(cmd.stop_src, static_cast<unsigned>(TRIG_COUNT));
  EXPECT_EQ(cmd.stop_arg, 2u);
  EXPECT_EQ(cmd.start_src, static_cast<unsigned>(TRIG_NOW));
  EXPECT_EQ(cmd.convert_src, static_cast<unsigned>(TRIG_NOW));  // simultaneous sampling
  EXPECT_EQ(cmd.scan_begin_src, static_cast<unsigned>(TRIG_TIMER));
  EXPECT_EQ(cmd.scan_begin_arg, 181408u);
  EXPECT_EQ(cmd.scan_end_arg, 4u);
  // A program that forgets to set the chanlist gets an error from comedi_command.
  EXPECT_EQ(comedi_command(dev.get(), &cmd), -1);
  EXPECT_EQ(errno, EINVAL);

  comedi_cmd mask{};
  ASSERT_EQ(comedi_get_cmd_src_mask(dev.get(), 0, &mask), 0);
  EXPECT_EQ(mask.start_src, static_cast<unsigned>(TRIG_NOW | TRIG_EXT));
  EXPECT_EQ(mask.stop_src, static_cast<unsigned>(TRIG_COUNT | TRIG_NONE));
  EXPECT_EQ(mask.convert_src, static_cast<unsigned>(TRIG_NOW));
}

TEST_F(Standin, GenericTimedOnTheMSeriesUsesTwoTimersIn50nsSteps) {
  Device dev = openBoard("ni_m");
  ASSERT_TRUE(dev);
  comedi_cmd cmd{};
  ASSERT_EQ(comedi_get_cmd_generic_timed(dev.get(), 0, &cmd, 4, 200010), 0);
  EXPECT_EQ(cmd.convert_src, static_cast<unsigned>(TRIG_TIMER));
  EXPECT_EQ(cmd.scan_begin_src, static_cast<unsigned>(TRIG_TIMER));
  EXPECT_EQ(cmd.scan_begin_arg % 50, 0u);
  EXPECT_EQ(cmd.scan_begin_arg, 200000u);
  EXPECT_EQ(cmd.convert_arg, 50000u);
  EXPECT_EQ(cmd.chanlist, nullptr);
  EXPECT_EQ(cmd.stop_arg, 2u);
  comedi_cmd mask{};
  ASSERT_EQ(comedi_get_cmd_src_mask(dev.get(), 0, &mask), 0);
  EXPECT_EQ(mask.start_src, static_cast<unsigned>(TRIG_NOW | TRIG_INT | TRIG_EXT));
}

TEST_F(Standin, CommandRetestsAndRefusesWithEagainOrEbusy) {
  Device dev = openBoard("a2150c");
  ASSERT_TRUE(dev);
  std::vector<unsigned> three = chanlist(3, 0);
  comedi_cmd cmd = timedCommand(three, 181408, true, TRIG_COUNT, 10);
  EXPECT_EQ(comedi_command(dev.get(), &cmd), -1);
  EXPECT_EQ(errno, EAGAIN);

  cmd = fourChannelScan(200000, TRIG_NONE, 0);
  const unsigned* const channels = cmd.chanlist;
  EXPECT_EQ(comedi_command(dev.get(), &cmd), -1);
  EXPECT_EQ(errno, EAGAIN);
  EXPECT_EQ(cmd.scan_begin_arg, 181408u);  // handed back edited
  EXPECT_EQ(cmd.chanlist, channels);

  ASSERT_EQ(comedi_command(dev.get(), &cmd), 0);
  EXPECT_TRUE(comedi_get_subdevice_flags(dev.get(), 0) & SDF_RUNNING);
  EXPECT_TRUE(comedi_get_subdevice_flags(dev.get(), 0) & SDF_BUSY_OWNER);
  EXPECT_EQ(comedi_command(dev.get(), &cmd), -1);
  EXPECT_EQ(errno, EBUSY);
  EXPECT_EQ(comedi_set_buffer_size(dev.get(), 0, 65536), -1);
  EXPECT_EQ(errno, EBUSY);
  // ni_at_a2150 has no poll handler.
  EXPECT_EQ(comedi_poll(dev.get(), 0), -1);
  EXPECT_EQ(comedi_errno(), EINVAL);
  EXPECT_EQ(comedi_cancel(dev.get(), 0), 0);
  EXPECT_FALSE(comedi_get_subdevice_flags(dev.get(), 0) & SDF_BUSY);
  EXPECT_EQ(comedi_poll(dev.get(), 0), 0);  // nothing running
}

TEST_F(Standin, ToPhysIsNanAtTheRailsAndToPhysicalNever) {
  Device dev = openBoard("a2150c");
  ASSERT_TRUE(dev);
  comedi_range* r = comedi_get_range(dev.get(), 0, 0, 0);
  ASSERT_NE(r, nullptr);
  EXPECT_TRUE(std::isnan(comedi_to_phys(0, r, 0xffff)));
  EXPECT_TRUE(std::isnan(comedi_to_phys(0xffff, r, 0xffff)));
  EXPECT_NEAR(comedi_to_phys(1, r, 0xffff), -2.828 + 5.656 / 65535, 1e-12);

  comedi_polynomial_t p{};
  ASSERT_EQ(comedi_get_hardcal_converter(dev.get(), 0, 0, 0, COMEDI_TO_PHYSICAL, &p), 0);
  EXPECT_DOUBLE_EQ(comedi_to_physical(0, &p), -2.828);
  EXPECT_NEAR(comedi_to_physical(0xffff, &p), 2.828, 1e-12);

  EXPECT_EQ(comedi_set_global_oor_behavior(COMEDI_OOR_NUMBER), COMEDI_OOR_NAN);
  EXPECT_DOUBLE_EQ(comedi_to_phys(0, r, 0xffff), -2.828);
  EXPECT_EQ(comedi_set_global_oor_behavior(COMEDI_OOR_NAN), COMEDI_OOR_NUMBER);
}

TEST_F(Standin, ADoCardCannotBeConfiguredAndDioWriteReturnsOne) {
  useRig("a2150s", {{"fire_line", {{"type", "do"}}}});
  Device ai = open("/dev/comedi0");
  Device card = open("/dev/comedi1");
  ASSERT_TRUE(ai && card);
  EXPECT_EQ(comedi_get_subdevice_type(card.get(), 0), COMEDI_SUBD_DO);
  EXPECT_EQ(comedi_dio_config(card.get(), 0, 0, COMEDI_OUTPUT), -1);
  EXPECT_EQ(comedi_errno(), EINVAL_SUBD);
  EXPECT_STREQ(comedi_strerror(comedi_errno()), "Invalid subdevice");
  EXPECT_EQ(fireLineLevel(), 0);
  EXPECT_EQ(comedi_dio_write(card.get(), 0, 0, 1), 1);
  EXPECT_EQ(fireLineLevel(), 1);
  unsigned bit = 0;
  EXPECT_EQ(comedi_dio_read(card.get(), 0, 0, &bit), 1);
  EXPECT_EQ(bit, 1u);
  unsigned bits = 0;
  EXPECT_EQ(comedi_dio_bitfield2(card.get(), 0, 0x1, &bits, 0), 0);  // drive it low again
  EXPECT_EQ(bits, 0u);
  EXPECT_EQ(fireLineLevel(), 0);
  EXPECT_EQ(comedi_dio_write(card.get(), 0, 0, 2), -1);  // above maxdata
  EXPECT_EQ(errno, EINVAL);
}

TEST_F(Standin, A8255LineDrivesOnlyOnceConfiguredAsAnOutputAndPortsShareADirection) {
  useRig("a2150s");
  Device card = open("/dev/comedi1");
  ASSERT_TRUE(card);
  EXPECT_STREQ(comedi_get_driver_name(card.get()), "8255");
  EXPECT_EQ(comedi_get_subdevice_type(card.get(), 0), COMEDI_SUBD_DIO);
  EXPECT_EQ(comedi_dio_write(card.get(), 0, 0, 1), 1);
  EXPECT_EQ(fireLineLevel(), 0);  // still an input: nothing driven
  ASSERT_EQ(comedi_dio_config(card.get(), 0, 0, COMEDI_OUTPUT), 0);
  EXPECT_EQ(fireLineLevel(), 1);  // the latched 1 appears on the pin
  unsigned direction = 99;
  ASSERT_EQ(comedi_dio_get_config(card.get(), 0, 7, &direction), 0);
  EXPECT_EQ(direction, static_cast<unsigned>(COMEDI_OUTPUT));  // port A configures as one
  ASSERT_EQ(comedi_dio_get_config(card.get(), 0, 8, &direction), 0);
  EXPECT_EQ(direction, static_cast<unsigned>(COMEDI_INPUT));

  // [GTOD, BITS, GTOD] in one insn list brackets the edge.
  lsampl_t before[2] = {0, 0};
  lsampl_t bits[2] = {0x1, 0x0};
  lsampl_t after[2] = {0, 0};
  comedi_insn insns[3] = {instruction(INSN_GTOD, before, 2), instruction(INSN_BITS, bits, 2),
                          instruction(INSN_GTOD, after, 2)};
  comedi_insnlist list{3, insns};
  EXPECT_EQ(comedi_do_insnlist(card.get(), &list), 3);
  EXPECT_EQ(fireLineLevel(), 0);
  EXPECT_GE(static_cast<double>(after[0]) + after[1] * 1e-6,
            static_cast<double>(before[0]) + before[1] * 1e-6);
  EXPECT_GT(before[0], 1'600'000'000u);  // a wall-clock time, in seconds
}

TEST_F(Standin, PartialReadsSplitSamples) {
  Device dev = openBoard("ni_m", {{"sim", {{"faults", {{"partial_reads", true}}}}}});
  ASSERT_TRUE(dev);
  const Received r = acquire(dev.get(), 640);
  EXPECT_TRUE(r.eof);
  EXPECT_EQ(r.bytes.size(), 640u * 4 * 4);
  const auto odd =
      std::count_if(r.reads.begin(), r.reads.end(), [](std::size_t n) { return n % 2 == 1; });
  EXPECT_GT(odd, 0) << "no read ended inside a sample";
}

TEST_F(Standin, WithoutPartialReadsEveryReadIsAWholeBlock) {
  Device dev = openBoard(
      "ni_m", {{"sim", {{"dma_chunk_scans", 50}, {"faults", {{"partial_reads", false}}}}}});
  ASSERT_TRUE(dev);
  const Received r = acquire(dev.get(), 520);
  ASSERT_TRUE(r.eof);
  ASSERT_FALSE(r.reads.empty());
  for (std::size_t i = 0; i + 1 < r.reads.size(); ++i) {
    EXPECT_EQ(r.reads[i] % (50 * 16), 0u) << "read " << i;  // lock step: one DMA block a read
  }
  EXPECT_EQ(r.bytes.size(), 520u * 16);
}

TEST_F(Standin, RealtimePaceDeliversWholeDmaBlocks) {
  Device dev = openBoard("a2150s", realtimeBlocks({{"time_scale", 50}, {"dma_chunk_scans", 100}}));
  ASSERT_TRUE(dev);
  const Received r = acquire(dev.get(), 1050);
  EXPECT_TRUE(r.eof);
  ASSERT_EQ(r.bytes.size(), 1050u * 8);
  for (std::size_t i = 0; i + 1 < r.reads.size(); ++i) {
    EXPECT_EQ(r.reads[i] % (100 * 8), 0u) << "read " << i;  // data arrives in DMA blocks
  }
  EXPECT_EQ(r.reads.back() % (100 * 8), 50u * 8);  // the short last block
}

TEST_F(Standin, ComediPollMovesTheScansOfAnUnfinishedDmaBlockIntoTheBuffer) {
  // A 10 s DMA block at 5 kHz: without comedi_poll nothing would arrive during the test.
  Device dev = openBoard("ni_m", realtimeBlocks({{"dma_chunk_scans", 50000}}));
  ASSERT_TRUE(dev);
  const int fd = startScan(dev.get(), TRIG_NONE, 0);
  ASSERT_GE(fd, 0);
  int moved = 0;
  for (int attempt = 0; attempt < 500 && moved == 0; ++attempt) {
    pollfd p{fd, POLLIN, 0};
    ::poll(&p, 1, 10);  // let some scans be acquired
    moved = comedi_poll(dev.get(), 0);
    ASSERT_GE(moved, 0) << comedi_strerror(comedi_errno());
  }
  ASSERT_GT(moved, 0);
  EXPECT_EQ(moved % 16, 0);  // whole scans of four 4-byte samples
  EXPECT_EQ(fionread(fd), moved);
  EXPECT_EQ(comedi_get_buffer_contents(dev.get(), 0), moved);
  EXPECT_EQ(comedi_cancel(dev.get(), 0), 0);
}

TEST_F(Standin, BufferSizesRoundToPagesAndStayWithinTheMaximum) {
  Device dev = openBoard("a2150s", {{"sim", {{"buffer_bytes", 1048576}}}});
  ASSERT_TRUE(dev);
  EXPECT_EQ(comedi_get_buffer_size(dev.get(), 0), 1048576);
  EXPECT_EQ(comedi_set_buffer_size(dev.get(), 0, 10000), 12288);
  EXPECT_EQ(comedi_get_buffer_size(dev.get(), 0), 12288);
  const int max = comedi_get_max_buffer_size(dev.get(), 0);
  EXPECT_GE(max, 1048576);
  EXPECT_EQ(comedi_set_buffer_size(dev.get(), 0, static_cast<unsigned>(max) + 4096), -1);
  EXPECT_EQ(errno, EPERM);
}

TEST_F(Standin, ACountedRunEndsInEofAfterExactlyItsBytes) {
  Device dev = openBoard("a2150s");
  ASSERT_TRUE(dev);
  EXPECT_EQ(comedi_get_buffer_contents(dev.get(), 0), -1);  // not this file's command (yet)
  const Received r = acquire(dev.get(), 1000);
  EXPECT_TRUE(r.eof);
  EXPECT_EQ(r.bytes.size(), 1000u * 4 * 2);
  const int fd = comedi_fileno(dev.get());
  char extra = 0;
  EXPECT_EQ(::read(fd, &extra, 1), 0);  // and stays at the end
  EXPECT_EQ(overflowed(fd), 0);
  EXPECT_EQ(deviceLost(fd), 0);
  EXPECT_EQ(comedi_get_buffer_contents(dev.get(), 0), 0);   // the end, reported once...
  EXPECT_EQ(comedi_get_buffer_contents(dev.get(), 0), -1);  // ...then no longer this file's
  EXPECT_EQ(comedi_errno(), EINVAL);
  // A new command can start on the same file.
  EXPECT_EQ(acquire(dev.get(), 10).bytes.size(), 10u * 4 * 2);
}

TEST_F(Standin, TheMSeriesStreamsFourByteLittleEndianSamples) {
  Device dev = openBoard("ni_m");
  ASSERT_TRUE(dev);
  EXPECT_TRUE(comedi_get_subdevice_flags(dev.get(), 0) & SDF_LSAMPL);
  const Received r = acquire(dev.get(), 300);
  ASSERT_EQ(r.bytes.size(), 300u * 4 * 4);
  const std::vector<std::uint32_t> values = samples(r.bytes, 4);
  // The reservoir is at its fill pressure before the shot: P1 reads well above 0 V, the bag's
  // P2 near 0 V (mid-scale), and no sample spills into the upper 16 bits.
  double p1 = 0;
  double p2 = 0;
  for (std::size_t s = 0; s < 300; ++s) {
    ASSERT_LE(values[s * 4], 0xffffu);
    p1 += values[s * 4];
    p2 += values[s * 4 + 1];
  }
  p1 /= 300;
  p2 /= 300;
  EXPECT_GT(p1, 0x8000 + 3000);
  EXPECT_NEAR(p2, 0x8000, 300);
}

TEST_F(Standin, AForcedOverrunEndsTheDataAndIsReportedAsAnOverflow) {
  Device dev = openBoard("a2150s", {{"sim", {{"faults", {{"overrun_at_scan", 500}}}}}});
  ASSERT_TRUE(dev);
  const int fd = startScan(dev.get(), TRIG_NONE, 0);
  ASSERT_GE(fd, 0);
  const Received r = readStream(fd);
  EXPECT_TRUE(r.eof);
  EXPECT_EQ(r.bytes.size(), 500u * 4 * 2);  // the scans before the overrun are kept
  EXPECT_EQ(overflowed(fd), 1);
  EXPECT_EQ(deviceLost(fd), 0);
  EXPECT_EQ(comedi_get_buffer_contents(dev.get(), 0), -1);
  EXPECT_EQ(comedi_errno(), EBUF_OVR);
  EXPECT_STREQ(comedi_strerror(comedi_errno()), "Buffer overflow");
}

TEST_F(Standin, AnUnreadBufferOverflowsInsteadOfThrottlingTheBoard) {
  // Real-time pace, 1000× faster than a real rig, into a 16 KiB buffer nobody reads.
  Device dev = openBoard("a2150s", realtimeBlocks({{"time_scale", 1000}, {"buffer_bytes", 16384}}));
  ASSERT_TRUE(dev);
  const int fd = startScan(dev.get(), TRIG_NONE, 0);
  ASSERT_GE(fd, 0);
  // The board stops writing (the peer shuts down) when its buffer overflows.
  pollfd p{fd, POLLRDHUP, 0};
  ASSERT_EQ(::poll(&p, 1, 20000), 1) << "no overflow within 20 s";
  EXPECT_EQ(overflowed(fd), 1);
  EXPECT_FALSE(comedi_get_subdevice_flags(dev.get(), 0) & SDF_RUNNING);
  EXPECT_EQ(comedi_get_buffer_contents(dev.get(), 0), fionread(fd));
  const Received r = readStream(fd);
  EXPECT_TRUE(r.eof);
  EXPECT_LE(r.bytes.size(), 16384u);  // never more than the buffer holds
  EXPECT_GT(r.bytes.size(), 16384u - 64 * 8);
  EXPECT_EQ(r.bytes.size() % 2, 0u);  // whole samples
}

TEST_F(Standin, ASlowConsumerEndsInAnOverflowEvenWhenItReadsEverything) {
  Device dev = openBoard(
      "a2150s", {{"sim", {{"buffer_bytes", 8192}, {"faults", {{"slow_consumer", true}}}}}});
  ASSERT_TRUE(dev);
  const int fd = startScan(dev.get(), TRIG_NONE, 0);
  ASSERT_GE(fd, 0);
  const Received r = readStream(fd, 1 << 20);
  EXPECT_TRUE(r.eof);
  EXPECT_EQ(overflowed(fd), 1);
  EXPECT_LE(r.bytes.size(), 2u * 8192 + 64 * 8);
}

TEST_F(Standin, CancelDiscardsUnreadData) {
  Device dev = openBoard("ni_m");
  ASSERT_TRUE(dev);
  const int fd = startScan(dev.get(), TRIG_NONE, 0);
  ASSERT_GE(fd, 0);
  pollfd p{fd, POLLIN, 0};
  ASSERT_EQ(::poll(&p, 1, 10000), 1);
  ASSERT_GT(comedi_get_buffer_contents(dev.get(), 0), 0);
  EXPECT_GT(fionread(fd), 0);
  ASSERT_EQ(comedi_cancel(dev.get(), 0), 0);
  EXPECT_EQ(fionread(fd), 0);
  char byte = 0;
  EXPECT_EQ(::read(fd, &byte, 1), 0);  // nothing left: the data was thrown away
  EXPECT_EQ(comedi_get_buffer_contents(dev.get(), 0), -1);
  EXPECT_EQ(comedi_errno(), EINVAL);
  EXPECT_EQ(overflowed(fd), 0);
}

TEST_F(Standin, TheFireLineOfASeparateCardLoopsBackIntoTheAnalogData) {
  useRig("a2150s", {{"sim", {{"dma_chunk_scans", 64}}}});
  Device ai = open("/dev/comedi0");
  Device card = open("/dev/comedi1");
  ASSERT_TRUE(ai && card);
  ASSERT_EQ(comedi_dio_config(card.get(), 0, 0, COMEDI_OUTPUT), 0);
  ASSERT_EQ(comedi_dio_write(card.get(), 0, 0, 0), 1);

  const int fd = startScan(ai.get(), TRIG_COUNT, 2000);
  ASSERT_GE(fd, 0);
  constexpr std::size_t kScanBytes = 4 * 2;
  constexpr std::size_t kBeforeFire = 640;
  Received first = readStream(fd, kBeforeFire * kScanBytes);
  ASSERT_EQ(first.bytes.size(), kBeforeFire * kScanBytes);

  ASSERT_EQ(comedi_dio_write(card.get(), 0, 0, 1), 1);  // fire
  EXPECT_EQ(fireLineLevel(), 1);
  Received rest = readStream(fd);
  EXPECT_TRUE(rest.eof);
  std::vector<std::uint8_t> all = first.bytes;
  all.insert(all.end(), rest.bytes.begin(), rest.bytes.end());
  ASSERT_EQ(all.size(), 2000 * kScanBytes);

  // Channel 3 is the FIRE loop-back (threshold 1 V on ±2.828 V): find where it went high.
  const std::vector<std::uint32_t> values = samples(all, 2);
  const auto threshold = static_cast<std::uint32_t>((1.0 + 2.828) / 5.656 * 65535);
  std::size_t firstHigh = SIZE_MAX;
  for (std::size_t s = 0; s < 2000; ++s) {
    if (values[s * 4 + 3] > threshold) {
      firstHigh = s;
      break;
    }
  }
  ASSERT_NE(firstHigh, SIZE_MAX) << "the fire line never appeared in the data";
  // Nothing before the write; at most the block in flight (lock step: one DMA block ahead).
  EXPECT_GE(firstHigh, kBeforeFire);
  EXPECT_LE(firstHigh, kBeforeFire + 2 * 64);
  for (std::size_t s = firstHigh; s < 2000; ++s) {
    ASSERT_GT(values[s * 4 + 3], threshold) << "scan " << s;  // held while the line is high
  }
  ASSERT_EQ(comedi_dio_write(card.get(), 0, 0, 0), 1);
  EXPECT_EQ(fireLineLevel(), 0);
}

TEST_F(Standin, ALostDeviceEndsItsDataFailsWithEnodevAndDropsItsOutputs) {
  Device dev = openBoard("ni_m", {{"sim", {{"faults", {{"device_loss_at_scan", 300}}}}}});
  ASSERT_TRUE(dev);
  ASSERT_EQ(comedi_dio_config(dev.get(), 2, 0, COMEDI_OUTPUT), 0);
  ASSERT_EQ(comedi_dio_write(dev.get(), 2, 0, 1), 1);
  EXPECT_EQ(fireLineLevel(), 1);
  const int fd = startScan(dev.get(), TRIG_NONE, 0);
  ASSERT_GE(fd, 0);
  const Received r = readStream(fd);
  EXPECT_TRUE(r.eof);
  EXPECT_EQ(r.bytes.size(), 300u * 4 * 4);
  EXPECT_EQ(deviceLost(fd), 1);
  EXPECT_EQ(overflowed(fd), 0);
  EXPECT_EQ(fireLineLevel(), 0);  // an unpowered card drives nothing
  EXPECT_EQ(comedi_dio_write(dev.get(), 2, 0, 1), -1);
  EXPECT_EQ(errno, ENODEV);
  EXPECT_EQ(comedi_get_buffer_contents(dev.get(), 0), -1);
  EXPECT_EQ(comedi_errno(), ENODEV);
  comedi_cmd cmd = fourChannelScan(kScanPeriodNs, TRIG_NONE, 0);
  EXPECT_EQ(comedi_command_test(dev.get(), &cmd), -1);
  EXPECT_EQ(errno, ENODEV);
}

TEST_F(Standin, AnInternalTriggerStartsTheMSeriesScan) {
  Device dev = openBoard("ni_m");
  ASSERT_TRUE(dev);
  comedi_cmd cmd = fourChannelScan(kScanPeriodNs, TRIG_COUNT, 100);
  cmd.start_src = TRIG_INT;
  EXPECT_EQ(comedi_internal_trigger(dev.get(), 0, 0), -1);  // nothing armed
  EXPECT_EQ(errno, EAGAIN);
  ASSERT_EQ(comedi_command(dev.get(), &cmd), 0);
  const int fd = comedi_fileno(dev.get());
  pollfd p{fd, POLLIN, 0};
  EXPECT_EQ(::poll(&p, 1, 200), 0);                         // armed, not started: no data
  EXPECT_EQ(comedi_internal_trigger(dev.get(), 0, 1), -1);  // start_arg is 0
  EXPECT_EQ(errno, EINVAL);
  ASSERT_EQ(comedi_internal_trigger(dev.get(), 0, 0), 0);
  EXPECT_EQ(readStream(fd).bytes.size(), 100u * 4 * 4);
}

TEST_F(Standin, SoftCalibrationIsADistinctKnownPolynomial) {
  Device dev = openBoard("ni_m");
  ASSERT_TRUE(dev);
  EXPECT_TRUE(comedi_get_subdevice_flags(dev.get(), 0) & SDF_SOFT_CALIBRATED);

  ::unsetenv("ATS_COMEDI_STANDIN_CALIBRATION");
  char* path = comedi_get_default_calibration_path(dev.get());
  ASSERT_NE(path, nullptr);
  EXPECT_STREQ(path, "/var/lib/comedi/calibrations/ni_pcimio_pci-6221_comedi0");
  std::free(path);

  const auto file = std::filesystem::temp_directory_path() /
                    ("ats-standin-test-" + std::to_string(::getpid()) + ".calibration");
  std::filesystem::remove(file);
  ::setenv("ATS_COMEDI_STANDIN_CALIBRATION", file.c_str(), 1);
  path = comedi_get_default_calibration_path(dev.get());
  ASSERT_NE(path, nullptr);
  EXPECT_EQ(file.string(), path);
  errno = 0;
  EXPECT_EQ(comedi_parse_calibration_file(path), nullptr);
  EXPECT_EQ(errno, ENOENT);

  std::ofstream(file) << "calibration\n";
  comedi_calibration_t* calibration = comedi_parse_calibration_file(path);
  std::free(path);
  ASSERT_NE(calibration, nullptr);
  comedi_polynomial_t soft{};
  comedi_polynomial_t hard{};
  ASSERT_EQ(comedi_get_softcal_converter(0, 3, 0, COMEDI_TO_PHYSICAL, calibration, &soft), 0);
  ASSERT_EQ(comedi_get_hardcal_converter(dev.get(), 0, 3, 0, COMEDI_TO_PHYSICAL, &hard), 0);
  // ±10 V: gain 1.001 and an offset of 0.02 % of the 20 V span (README.md).
  const double hardMid = comedi_to_physical(32768, &hard);
  EXPECT_NEAR(comedi_to_physical(32768, &soft), 1.001 * hardMid + 0.004, 1e-9);
  EXPECT_NEAR(comedi_to_physical(60000, &soft), 1.001 * comedi_to_physical(60000, &hard) + 0.004,
              1e-9);
  EXPECT_NE(comedi_to_physical(60000, &soft), comedi_to_physical(60000, &hard));
  EXPECT_EQ(comedi_get_softcal_converter(1, 0, 0, COMEDI_TO_PHYSICAL, calibration, &soft), -1);
  comedi_cleanup_calibration(calibration);
  std::filesystem::remove(file);
  ::unsetenv("ATS_COMEDI_STANDIN_CALIBRATION");
}

TEST_F(Standin, ComediErrnoIsPerThread) {
  Device dev = openBoard("a2150c");
  ASSERT_TRUE(dev);
  EXPECT_EQ(comedi_get_n_channels(dev.get(), 5), -1);
  EXPECT_EQ(comedi_errno(), EINVAL_SUBD);
  int other = -1;
  std::thread([&] {
    other = comedi_errno();
    EXPECT_EQ(comedi_get_maxdata(dev.get(), 0, 9), 0u);
  }).join();
  EXPECT_EQ(other, 0);
  EXPECT_EQ(comedi_errno(), EINVAL_SUBD);  // the other thread's EINVAL_CHAN stayed there
}

}  // namespace
