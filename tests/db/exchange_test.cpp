// The exchanges (db/exchange.h): the CSV export (CLI.md), the ISO-MME export as a folder and as a
// .zip (STANDARDS.md §3.2), its import and the byte-identical round trip, and a foreign ISO-MME
// test written here by hand from the format description (cp1252 and UTF-8 with BOM, CR/LF, kPa
// and g, another lab's channel codes). Expected values come from the definitions: the scaling
// formula of run_record.h, t = (scan − T0 scan) / rate, 1 g = 9.80665 m/s².
#include "db/exchange.h"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "db/mme_text.h"
#include "db/zip_archive.h"
#include "model/error.h"
#include "tests/support/input_error.h"
#include "tests/support/tolerance.h"

namespace ats::db {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr double kStandardGravity = 9.80665;  // m/s² per g, exact by definition (CGPM 1901)
constexpr std::size_t kScans = 10;

// --- the run exported ------------------------------------------------------------------------
//
// Every channel: volts = 0.0005 V/count × (raw − 32768), counts around the mid-scale of a
// 16-bit ADC; P2 adds 1e-9 V/count² × (raw − 32768)² (polynomial order 2).
//   P1  (v − 0.2 V) / (1e-5 V/Pa)        raw 34768 → (1.0 − 0.2) / 1e-5 = 80000 Pa
//   P2  (v − 0) / (2e-5 V/Pa)            raw 34768 → (1.0 + 0.004) / 2e-5 = 50200 Pa
//   ACC −(v − 0) / (0.01 V per m/s²)     raw 34768 → −1.0 / 0.01 = −100 m/s²  (inverted)
//   FIRE v / (1 V/V)                     raw 42768 → 5 V
//   AUX v / (1 V/V), a spare channel
const std::vector<std::uint32_t> kP1Raw = {32768, 32768, 32768, 32768, 32768,
                                           32768, 34768, 36768, 35768, 33768};
const std::vector<std::uint32_t> kP2Raw = {32768, 32768, 32768, 32768, 30768,
                                           32768, 34768, 34768, 33768, 32768};
const std::vector<std::uint32_t> kAccRaw = {32768, 32768, 32768, 32768, 32768,
                                            32768, 32768, 34768, 36768, 32768};
const std::vector<std::uint32_t> kFireRaw = {32768, 32768, 32768, 32768, 42768,
                                             42768, 42768, 42768, 32768, 32768};

ChannelScaling scaling(double sensitivity, double offsetV, bool invert, double c2 = 0) {
  ChannelScaling s;
  s.maxdata = 65535;
  s.polynomial = {0, 0.0005, c2, 0};
  s.polynomialOrigin = 32768;
  s.polynomialOrder = c2 != 0 ? 2 : 1;
  s.sensitivityVPerSi = sensitivity;
  s.offsetV = offsetV;
  s.invert = invert;
  return s;
}

ChannelRecord rawChannel(const char* name, const char* role, const char* quantity, const char* unit,
                         const char* serial, ChannelScaling s, std::vector<std::uint32_t> raw) {
  ChannelRecord c;
  c.name = name;
  c.role = role;
  c.quantity = quantity;
  c.unit = unit;
  c.sensorSerial = serial;
  c.scaling = s;
  c.raw = std::move(raw);
  return c;
}

/// A shot as the rig records it: 10 scans at 5 kHz, the fire at scan 4 (the pre-trigger), T0 at
/// scan 6, raw channels only.
RunRecord shot() {
  RunRecord run;
  run.id = 42;
  run.header.uuid = "3f2b8c1e-9d4a-4b6e-8f00-1234567890ab";
  run.header.startedUtc = "2026-12-12T09:41:07.123Z";
  run.header.operatorName = "Kim Łukasiewicz";
  run.header.rig = {{"name", "ATS bench 1"},
                    {"sensors",
                     {{{"serial", "P1-0042"}, {"model", "PCB 113B24"}},
                      {{"serial", "ACC-7"}, {"model", "Endevco 7264C"}}}}};
  run.header.setup = {
      {"bag", {{"id", "DAB-7"}}},
      {"target", {{"name", "small"}, {"mass_kg", 28.6}, {"standoff_m", 0.1016}}},
      {"reservoir", {{"pressure_gauge_Pa", 310264.0}, {"orifice_diameter_m", 0.0889}}}};
  run.header.sampleRateHz = 5000;
  run.header.pretriggerScans = 4;
  run.header.notes = "first shot of the day\nbag folded by J. Doe: ok, 23 °C";
  run.header.tags = {"bag-a", "proximity, 4 in"};
  run.status = RunStatus::Complete;
  run.endedUtc = "2026-12-12T09:41:09.020Z";
  run.fireScan = 4;
  run.fireScanSource = "loopback";
  run.t0Scan = 6;
  run.channels = {
      rawChannel("P1", "reservoir_pressure", "pressure", "Pa", "P1-0042", scaling(1e-5, 0.2, false),
                 kP1Raw),
      rawChannel("P2", "bag_pressure", "pressure", "Pa", "P2-0007", scaling(2e-5, 0, false, 1e-9),
                 kP2Raw),
      rawChannel("ACC", "target_acceleration", "acceleration", "m/s^2", "ACC-7",
                 scaling(0.01, 0, true), kAccRaw),
      rawChannel("FIRE", "fire_loopback", "voltage", "V", "", scaling(1, 0, false), kFireRaw),
      rawChannel("AUX", "spare", "voltage", "V", "", scaling(1, 0, false), kFireRaw),
  };
  run.events = {{"2026-12-12T09:41:07.923Z", 4, "fire", "fire command"},
                {"2026-12-12T09:41:08.001Z", -1, "warning", "P2 saturated once"}};
  run.counters = {{"overruns", 0}, {"saturated.P2", 1}};
  run.checklist = json::array({{{"item", "bag mounted"}, {"done", true}}});
  return run;
}

// --- files -----------------------------------------------------------------------------------

std::string readBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  EXPECT_TRUE(in.good()) << "cannot open " << path;
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

void writeBytes(const fs::path& path, const std::string& bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary);
  out << bytes;
  ASSERT_TRUE(out.flush().good()) << "cannot write " << path;
}

/// Every file under `root`, by relative path.
std::map<std::string, std::string> tree(const fs::path& root) {
  std::map<std::string, std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    if (entry.is_regular_file()) {
      files[entry.path().lexically_relative(root).generic_string()] = readBytes(entry.path());
    }
  }
  return files;
}

std::map<std::string, std::string> zipTree(const fs::path& archive) {
  const ZipReader zip(archive.string());
  std::map<std::string, std::string> files;
  for (const std::string& name : zip.names()) {
    files[name] = zip.read(name);
  }
  return files;
}

std::vector<std::string> split(const std::string& text, const std::string& separator) {
  std::vector<std::string> parts;
  std::size_t at = 0;
  for (std::size_t next; (next = text.find(separator, at)) != std::string::npos;
       at = next + separator.size()) {
    parts.push_back(text.substr(at, next - at));
  }
  parts.push_back(text.substr(at));
  return parts;
}

/// The lines of a CR/LF file (the last line break is not followed by a line).
std::vector<std::string> crlfLines(const std::string& text) {
  EXPECT_GE(text.size(), 2u);
  EXPECT_EQ(text.substr(text.size() - 2), "\r\n") << "the last line ends in CR/LF";
  std::vector<std::string> lines = split(text.substr(0, text.size() - 2), "\r\n");
  for (const std::string& line : lines) {
    EXPECT_EQ(line.find_first_of("\r\n"), std::string::npos) << "a bare CR or LF in: " << line;
  }
  return lines;
}

/// The descriptors of a file as a reader of the format takes them (split at the first colon,
/// both sides trimmed), independent of the code under test.
std::multimap<std::string, std::string> descriptors(const std::string& text) {
  std::multimap<std::string, std::string> d;
  const auto trimmed = [](std::string s) {
    s.erase(0, s.find_first_not_of(' '));
    s.erase(s.find_last_not_of(' ') + 1);
    return s;
  };
  for (const std::string& line : crlfLines(text)) {
    const std::size_t colon = line.find(':');
    if (colon != std::string::npos) {
      d.emplace(trimmed(line.substr(0, colon)), trimmed(line.substr(colon + 1)));
    }
  }
  return d;
}

std::string one(const std::multimap<std::string, std::string>& d, const std::string& name) {
  EXPECT_EQ(d.count(name), 1u) << name;
  const auto found = d.find(name);
  return found == d.end() ? std::string() : found->second;
}

double number(const std::string& text) {
  std::size_t used = 0;
  const double value = std::stod(text, &used);
  EXPECT_EQ(used, text.size()) << "not a whole number: " << text;
  return value;
}

class ExchangeDir : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("ats_exchange_test_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  fs::path dir_;
};

// --- CSV -------------------------------------------------------------------------------------

class CsvExport : public ExchangeDir {
 protected:
  struct Csv {
    std::map<std::string, std::string> keys;
    std::vector<std::string> keyOrder;
    std::vector<std::string> columns;
    std::vector<std::vector<std::string>> rows;
  };

  Csv exportAndRead(const RunRecord& run) {
    exportCsv(run, path("run.csv"));
    Csv csv;
    std::vector<std::string> lines = split(readBytes(path("run.csv")), "\n");
    EXPECT_EQ(lines.back(), "") << "the last row ends in a line break";
    lines.pop_back();
    std::size_t i = 0;
    for (; i < lines.size() && lines[i].rfind("# ", 0) == 0; ++i) {
      const std::size_t colon = lines[i].find(':');
      EXPECT_NE(colon, std::string::npos) << lines[i];
      const std::string key = lines[i].substr(2, colon - 2);
      csv.keys[key] = colon + 2 <= lines[i].size() ? lines[i].substr(colon + 2) : "";
      csv.keyOrder.push_back(key);
    }
    EXPECT_LT(i, lines.size()) << "no header row";
    csv.columns = split(lines.at(i), ",");
    for (++i; i < lines.size(); ++i) {
      csv.rows.push_back(split(lines[i], ","));
    }
    return csv;
  }
};

TEST_F(CsvExport, HeaderBlockNamesTheRunTheSetupAndEachChannelsScaling) {
  const Csv csv = exportAndRead(shot());
  const std::map<std::string, std::string> expected = {
      {"run_id", "42"},
      {"uuid", "3f2b8c1e-9d4a-4b6e-8f00-1234567890ab"},
      {"started_utc", "2026-12-12T09:41:07.123Z"},
      {"operator", "Kim Łukasiewicz"},
      {"status", "complete"},
      {"sample_rate_Hz", "5000"},
      {"scans", "10"},
      {"pretrigger_scans", "4"},
      {"fire_scan", "4"},
      {"fire_scan_source", "loopback"},
      {"t0_scan", "6"},
      {"time_zero", "t0_scan"},
      {"bag", "DAB-7"},
      {"target", "small"},
      {"target_mass_kg", "28.6"},
      {"standoff_m", "0.1016"},
      {"reservoir_pressure_gauge_Pa", "310264"},
      {"orifice_diameter_m", "0.0889"},
      {"tags", R"(["bag-a","proximity, 4 in"])"},
      {"notes", "first shot of the day bag folded by J. Doe: ok, 23 °C"},
      {"channel.P1.unit", "Pa"},
      {"channel.P1.sensor_serial", "P1-0042"},
      {"channel.P1.record", "raw"},
      {"channel.P1.maxdata", "65535"},
      {"channel.P1.range_V", "-10 10"},
      {"channel.P1.polynomial_V", "0 0.0005 0 0"},
      {"channel.P1.polynomial_origin", "32768"},
      {"channel.P1.polynomial_order", "1"},
      {"channel.P1.sensitivity_V_per_SI", "1E-05"},
      {"channel.P1.offset_V", "0.2"},
      {"channel.P1.invert", "false"},
      {"channel.P2.polynomial_V", "0 0.0005 1E-09 0"},
      {"channel.P2.polynomial_order", "2"},
      {"channel.ACC.unit", "m/s^2"},
      {"channel.ACC.invert", "true"},
      {"channel.FIRE.role", "fire_loopback"},
      {"channel.FIRE.sensor_serial", ""},
  };
  for (const auto& [key, value] : expected) {
    ASSERT_EQ(csv.keys.count(key), 1u) << "no '# " << key << ":' line";
    EXPECT_EQ(csv.keys.at(key), value) << key;
  }
  EXPECT_EQ(csv.keyOrder.front(), "run_id");
  EXPECT_EQ(csv.columns, (std::vector<std::string>{"t_s", "P1_gauge_Pa", "P2_gauge_Pa", "ACC_m_s2",
                                                   "FIRE_V", "AUX_V"}));
  EXPECT_EQ(csv.rows.size(), kScans);
  for (const auto& row : csv.rows) {
    EXPECT_EQ(row.size(), 6u);
  }
}

TEST_F(CsvExport, TimeCountsFromT0ThenTheFireScanThenTheFirstScan) {
  RunRecord run = shot();
  for (const std::optional<std::int64_t> t0 :
       std::vector<std::optional<std::int64_t>>{6, std::nullopt}) {
    run.t0Scan = t0;
    const Csv csv = exportAndRead(run);
    const double zero = t0 ? 6 : 4;  // T0, else the fire scan
    for (std::size_t i = 0; i < kScans; ++i) {
      EXPECT_EQ(number(csv.rows[i][0]), (static_cast<double>(i) - zero) / 5000) << "scan " << i;
    }
    EXPECT_EQ(csv.rows[0][0], t0 ? "-0.0012" : "-0.0008");
  }
  run.fireScan.reset();
  const Csv csv = exportAndRead(run);
  EXPECT_EQ(csv.keys.at("time_zero"), "first_scan");
  EXPECT_EQ(csv.keys.at("t0_scan"), "");
  EXPECT_EQ(number(csv.rows[9][0]), 9.0 / 5000);
}

TEST_F(CsvExport, ValuesAreTheScaledCountsNeitherZeroedNorFiltered) {
  const Csv csv = exportAndRead(shot());
  // P1 = (0.0005 (raw − 32768) − 0.2) / 1e-5: −20000 Pa at mid-scale (the offset is not zeroed).
  EXPECT_REL_NEAR(number(csv.rows[0][1]), -20000, 1e-12);
  EXPECT_REL_NEAR(number(csv.rows[6][1]), 80000, 1e-12);
  EXPECT_REL_NEAR(number(csv.rows[7][1]), 180000, 1e-12);
  // P2 = (0.0005 d + 1e-9 d²) / 2e-5 with d = raw − 32768: d = 2000 → 50200, d = −2000 → −49800.
  EXPECT_REL_NEAR(number(csv.rows[6][2]), 50200, 1e-12);
  EXPECT_REL_NEAR(number(csv.rows[4][2]), -49800, 1e-12);
  EXPECT_REL_NEAR(number(csv.rows[8][2]), (0.5 + 1e-9 * 1e6) / 2e-5, 1e-12);
  // ACC, inverted: −0.0005 d / 0.01 → d = 2000 → −100, d = 4000 → −200 m/s².
  EXPECT_REL_NEAR(number(csv.rows[7][3]), -100, 1e-12);
  EXPECT_REL_NEAR(number(csv.rows[8][3]), -200, 1e-12);
  EXPECT_EQ(number(csv.rows[0][3]), 0);
  EXPECT_REL_NEAR(number(csv.rows[4][4]), 5, 1e-12);
  // Enough digits to read back the exact double.
  EXPECT_EQ(number(csv.rows[6][1]), shot().channels[0].engineering(6));
}

TEST_F(CsvExport, AMissingFolderIsAnErrorThatNamesItAndSaysWhatToDo) {
  const std::string target = path("no/such/folder/run.csv");
  try {
    exportCsv(shot(), target);
    FAIL() << "exported into a folder that does not exist";
  } catch (const ats::Error& e) {
    EXPECT_NE(std::string(e.what()).find(path("no/such/folder")), std::string::npos) << e.what();
    EXPECT_NE(e.hint().find("create"), std::string::npos) << e.hint();
  }
}

TEST_F(CsvExport, ReplacesAnOlderFileWholeAndLeavesNoTemporaryFile) {
  writeBytes(path("run.csv"), "an older export\n");
  exportCsv(shot(), path("run.csv"));
  EXPECT_EQ(readBytes(path("run.csv")).rfind("# run_id: 42\n", 0), 0u);
  EXPECT_EQ(tree(dir_).size(), 1u) << "only run.csv is left";
}

TEST_F(CsvExport, AFullDiskIsAnErrorAndLeavesNoFile) {
  RunRecord run = shot();
  for (ChannelRecord& c : run.channels) {
    c.raw.assign(20000, 34768);
  }
  // The file-size limit makes write() fail (EFBIG) as a full disk does (ENOSPC).
  const auto previousHandler = std::signal(SIGXFSZ, SIG_IGN);
  rlimit previous{};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &previous), 0);
  rlimit small = previous;
  small.rlim_cur = 64 * 1024;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  bool threw = false;
  std::string hint;
  try {
    exportCsv(run, path("run.csv"));
  } catch (const ats::Error& e) {
    threw = true;
    hint = e.hint();
    EXPECT_NE(std::string(e.what()).find(path("run.csv")), std::string::npos) << e.what();
  }
  ::setrlimit(RLIMIT_FSIZE, &previous);
  std::signal(SIGXFSZ, previousHandler);
  EXPECT_TRUE(threw) << "a short file was accepted";
  EXPECT_NE(hint.find("disk space"), std::string::npos) << hint;
  EXPECT_TRUE(tree(dir_).empty()) << "neither run.csv nor a temporary file is left";
}

TEST_F(CsvExport, ARunWithoutSampleRateOrWithUnequalChannelsIsRefused) {
  RunRecord run = shot();
  run.header.sampleRateHz = 0;
  EXPECT_THROW(exportCsv(run, path("a.csv")), ats::Error);
  run = shot();
  run.channels[2].raw.pop_back();
  EXPECT_THROW(exportCsv(run, path("b.csv")), ats::Error);
  EXPECT_TRUE(tree(dir_).empty());
}

// --- ISO-MME export ----------------------------------------------------------------------------

class MmeExport : public ExchangeDir {
 protected:
  std::map<std::string, std::string> exportTree(const RunRecord& run) {
    exportMme(run, path("out"));
    return tree(dir_ / "out");
  }
};

TEST_F(MmeExport, WritesTheTestFileTheChannelListAndOneFilePerChannel) {
  const auto files = exportTree(shot());
  std::vector<std::string> names;
  for (const auto& [name, text] : files) {
    names.push_back(name);
  }
  EXPECT_EQ(names, (std::vector<std::string>{"ATS-000042.mme", "Channel/ATS-000042.001",
                                             "Channel/ATS-000042.002", "Channel/ATS-000042.003",
                                             "Channel/ATS-000042.004", "Channel/ATS-000042.005",
                                             "Channel/ATS-000042.chn"}));
}

TEST_F(MmeExport, EveryDescriptorHasItsColonAtColumn28AndEveryLineEndsInCrLf) {
  for (const auto& [name, text] : exportTree(shot())) {
    const std::vector<std::string> lines = crlfLines(text);
    std::size_t header = 0;
    while (header < lines.size() && lines[header].find(':') != std::string::npos) {
      ++header;
    }
    for (std::size_t i = 0; i < header; ++i) {
      ASSERT_GT(lines[i].size(), 28u) << name << ": " << lines[i];
      EXPECT_EQ(lines[i][28], ':') << name << ": " << lines[i];
      EXPECT_EQ(lines[i].substr(0, 28).find(':'), std::string::npos) << name << ": " << lines[i];
      EXPECT_NE(lines[i][0], ' ') << name << ": " << lines[i];
    }
    const bool channelFile = name.find(".0") != std::string::npos;
    EXPECT_EQ(lines.size() - header, channelFile ? kScans : 0u) << name;
    const std::regex sample(R"(-?[0-9]\.[0-9]{9}E[+-][0-9]{2,3})");
    for (std::size_t i = header; i < lines.size(); ++i) {
      EXPECT_TRUE(std::regex_match(lines[i], sample))
          << name << " line " << i + 1 << ": " << lines[i];
    }
  }
}

TEST_F(MmeExport, TestFileHasTheStandardDescriptorsAndTheRunsOwn) {
  const auto d = descriptors(exportTree(shot()).at("ATS-000042.mme"));
  EXPECT_EQ(one(d, "Data format edition number"), "1.6");
  EXPECT_EQ(one(d, "Laboratory name"), "ATS Control");
  EXPECT_EQ(one(d, "Laboratory test ref. number"), "ATS-000042");
  EXPECT_EQ(one(d, "Title"), "Bag DAB-7 / Target small / 101.6 mm standoff");
  EXPECT_EQ(one(d, "Type of the test"), "Component test rig");
  EXPECT_EQ(one(d, "Date of the test"), "2026-12-12");
  EXPECT_EQ(one(d, "Timestamp"), "12/12/2026 09:41:07");
  EXPECT_EQ(one(d, "Number of test objects"), "1");
  EXPECT_EQ(one(d, "Name of test object 1"), "ATS rig");
  EXPECT_EQ(one(d, "Mass test object 1"), "28.6");
  std::vector<std::string> comments;
  for (auto [it, end] = d.equal_range("Comments"); it != end; ++it) {
    comments.push_back(it->second);
  }
  // 310264 Pa = 44.99999 psi (1 psi = 6894.757 Pa); 0.0889 m = 88.9 mm.
  EXPECT_EQ(comments,
            (std::vector<std::string>{"Operator: Kim Łukasiewicz",
                                      "Reservoir 310264 Pa gauge (45 psig), orifice 88.9 mm",
                                      "first shot of the day", "bag folded by J. Doe: ok, 23 °C"}));
  EXPECT_EQ(one(d, ".Run UUID"), "3f2b8c1e-9d4a-4b6e-8f00-1234567890ab");
  EXPECT_EQ(one(d, ".Run status"), "complete");
  EXPECT_EQ(one(d, ".Operator"), "Kim Łukasiewicz");
  EXPECT_EQ(one(d, ".T0 scan"), "6");
  EXPECT_EQ(json::parse(one(d, ".Setup JSON")), shot().header.setup);
  EXPECT_EQ(json::parse(one(d, ".Tags JSON")), json(shot().header.tags));
}

TEST_F(MmeExport, ChannelCodesFollowTheRoles) {
  const auto files = exportTree(shot());
  const auto chn = crlfLines(files.at("Channel/ATS-000042.chn"));
  EXPECT_EQ(chn, (std::vector<std::string>{
                     "Instrumentation standard    :SAEJ211",
                     "Number of channels          :5",
                     "Name of channel 001         :T0GENR000000PR00 / P1",
                     "Name of channel 002         :T0AIRB000000PR00 / P2",
                     "Name of channel 003         :T0IMPA000000ACX0 / ACC",
                     "Name of channel 004         :T0TIRS000000VO00 / FIRE",
                     "Name of channel 005         :T0OTHR000005VO00 / AUX",
                 }));
  const std::vector<std::string> codes = {"T0GENR000000PR00", "T0AIRB000000PR00",
                                          "T0IMPA000000ACX0", "T0TIRS000000VO00",
                                          "T0OTHR000005VO00"};
  const std::vector<std::string> units = {"Pa", "Pa", "m/(s*s)", "V", "V"};
  for (std::size_t i = 0; i < codes.size(); ++i) {
    const auto d = descriptors(files.at("Channel/ATS-000042.00" + std::to_string(i + 1)));
    EXPECT_EQ(one(d, "Channel code"), codes[i]);
    EXPECT_EQ(one(d, "Dimension"), codes[i].substr(12, 2));
    EXPECT_EQ(one(d, "Unit"), units[i]);
  }
}

TEST_F(MmeExport, ChannelFileHasTheTimeBaseTheSamplesAndTheirExtremes) {
  const auto files = exportTree(shot());
  const std::string text = files.at("Channel/ATS-000042.001");
  const auto d = descriptors(text);
  EXPECT_EQ(one(d, "Name of the channel"), "P1 reservoir pressure");
  EXPECT_EQ(one(d, "Laboratory channel code"), "P1");
  EXPECT_EQ(one(d, "Test object number"), "1");
  EXPECT_EQ(one(d, "Channel frequency class"), "NOVALUE");
  EXPECT_EQ(one(d, "Transducer type"), "PCB 113B24");
  EXPECT_EQ(one(d, "Transducer id"), "P1-0042");
  EXPECT_EQ(number(one(d, "Sampling interval")), 1.0 / 5000);
  EXPECT_EQ(one(d, "Bit resolution"), "16");
  // T0 at scan 6 of 5000 Hz: the first sample is 6 / 5000 s before it.
  EXPECT_EQ(number(one(d, "Time of first sample")), -6.0 / 5000);
  EXPECT_EQ(one(d, "Number of samples"), "10");
  EXPECT_EQ(one(d, "Reference channel"), "implicit");
  EXPECT_EQ(one(d, "Data source"), "transducer");
  EXPECT_EQ(one(d, "Data status"), "ok");
  EXPECT_EQ(one(d, "First global maximum value"), "1.800000000E+05");  // scan 7
  EXPECT_EQ(number(one(d, "Time of maximum value")), (7.0 - 6) / 5000);
  EXPECT_EQ(one(d, "First global minimum value"), "-2.000000000E+04");  // first at scan 0
  EXPECT_EQ(number(one(d, "Time of minimum value")), -6.0 / 5000);
  const auto lines = crlfLines(text);
  EXPECT_EQ(lines[lines.size() - kScans + 6], "8.000000000E+04");
  EXPECT_EQ(lines.back(), "3.000000000E+04");
  const auto acc = descriptors(files.at("Channel/ATS-000042.003"));
  EXPECT_EQ(one(acc, "Direction"), "X");
  EXPECT_EQ(one(acc, "First global minimum value"), "-2.000000000E+02");
}

TEST_F(MmeExport, TimeOfFirstSampleIsMinusThePretriggerWithoutT0) {
  RunRecord run = shot();
  run.t0Scan.reset();  // times from the fire scan, which ends the 4-scan pre-trigger
  const auto d = descriptors(exportTree(run).at("Channel/ATS-000042.002"));
  EXPECT_EQ(number(one(d, "Time of first sample")), -4.0 / 5000);
  EXPECT_EQ(one(d, "Time of first sample"), "-0.0008");
}

TEST_F(MmeExport, AnExistingExportIsNotOverwritten) {
  exportMme(shot(), path("out"));
  EXPECT_THROW(exportMme(shot(), path("out")), ats::Error);
  EXPECT_EQ(tree(dir_ / "out").size(), 7u);
  EXPECT_EQ(tree(dir_).size(), 7u) << "no temporary folder is left";
}

TEST_F(MmeExport, ZipHoldsTheSameTreeAsTheFolder) {
  exportMme(shot(), path("out"));
  exportMme(shot(), path("out.zip"));
  EXPECT_EQ(zipTree(path("out.zip")), tree(dir_ / "out"));
}

// --- the round trip ----------------------------------------------------------------------------

class MmeRoundTrip : public ExchangeDir {};

TEST_F(MmeRoundTrip, FolderExportOfTheImportIsByteIdentical) {
  exportMme(shot(), path("first"));
  exportMme(importMme(path("first")), path("second"));
  const auto first = tree(dir_ / "first");
  EXPECT_EQ(first.size(), 7u);
  EXPECT_EQ(tree(dir_ / "second"), first);
}

TEST_F(MmeRoundTrip, ZipExportOfTheImportIsByteIdenticalArchiveAndContents) {
  exportMme(shot(), path("first.zip"));
  exportMme(importMme(path("first.zip")), path("second.zip"));
  EXPECT_EQ(zipTree(path("second.zip")), zipTree(path("first.zip")));
  // File times come from the run's start, so the archive itself is the same bytes too.
  EXPECT_EQ(readBytes(path("second.zip")), readBytes(path("first.zip")));
}

TEST_F(MmeRoundTrip, ImportRestoresTheRunsFields) {
  const RunRecord run = shot();
  exportMme(run, path("out"));
  const RunRecord back = importMme(path("out"));
  EXPECT_EQ(back.id, 42);
  EXPECT_EQ(back.header.uuid, run.header.uuid);
  EXPECT_EQ(back.header.startedUtc, run.header.startedUtc);
  EXPECT_EQ(back.endedUtc, run.endedUtc);
  EXPECT_EQ(back.header.operatorName, run.header.operatorName);
  EXPECT_EQ(back.header.setup, run.header.setup);
  EXPECT_EQ(back.header.rig, run.header.rig);
  EXPECT_EQ(back.header.notes, run.header.notes);
  EXPECT_EQ(back.header.tags, run.header.tags);
  EXPECT_EQ(back.header.sampleRateHz, 5000);
  EXPECT_EQ(back.header.pretriggerScans, 4);
  EXPECT_EQ(back.status, RunStatus::Complete);
  EXPECT_EQ(back.fireScan, std::optional<std::int64_t>(4));
  EXPECT_EQ(back.fireScanSource, "loopback");
  EXPECT_EQ(back.t0Scan, std::optional<std::int64_t>(6));
  EXPECT_EQ(back.counters, run.counters);
  EXPECT_EQ(back.checklist, run.checklist);
  ASSERT_EQ(back.events.size(), 2u);
  EXPECT_EQ(back.events[0].scan, 4);
  EXPECT_EQ(back.events[1].message, "P2 saturated once");
  ASSERT_EQ(back.channels.size(), run.channels.size());
  for (std::size_t i = 0; i < run.channels.size(); ++i) {
    const ChannelRecord& c = back.channels[i];
    EXPECT_EQ(c.name, run.channels[i].name);
    EXPECT_EQ(c.role, run.channels[i].role);
    EXPECT_EQ(c.quantity, run.channels[i].quantity);
    EXPECT_EQ(c.unit, run.channels[i].unit);
    EXPECT_EQ(c.sensorSerial, run.channels[i].sensorSerial);
    EXPECT_TRUE(c.raw.empty()) << "an import holds values";
    ASSERT_EQ(c.values.size(), kScans);
    for (std::size_t s = 0; s < kScans; ++s) {
      EXPECT_TRUE(test::isNear(c.values[s], run.channels[i].engineering(s), 1e-9, 1e-12))
          << c.name << " scan " << s;
    }
  }
  EXPECT_REL_NEAR(back.channels[0].values[6], 80000, 1e-9);
}

TEST_F(MmeRoundTrip, ARunWithoutT0FireOrSetupAtAnOddRateStillRoundTrips) {
  RunRecord run = shot();
  run.t0Scan.reset();
  run.fireScan.reset();
  run.fireScanSource = "none";
  run.header.setup = json::object();
  run.header.notes.clear();
  run.header.operatorName.clear();
  run.channels[0].raw[3] = 0;           // a saturated count among the others
  run.header.sampleRateHz = 5797.9565;  // a rate r with 1 / (1 / r) != r in doubles
  exportMme(run, path("first"));
  const RunRecord back = importMme(path("first"));
  EXPECT_FALSE(back.t0Scan);
  EXPECT_FALSE(back.fireScan);
  EXPECT_EQ(back.header.sampleRateHz, run.header.sampleRateHz) << "the exact granted rate";
  exportMme(back, path("second"));
  EXPECT_EQ(tree(dir_ / "second"), tree(dir_ / "first"));
}

// --- a foreign test ------------------------------------------------------------------------------

/// The bytes that differ between the encodings the fixture is written in.
struct Encoding {
  std::string bom;
  std::string degree;    // °
  std::string ellipsis;  // …
  std::string uUmlaut;   // ü
};
const Encoding kCp1252 = {"", "\xB0", "\x85", "\xFC"};
const Encoding kUtf8Bom = {"\xEF\xBB\xBF", "\xC2\xB0", "\xE2\x80\xA6", "\xC3\xBC"};

/// `name` padded to 28 columns, ':', the value: the line syntax of STANDARDS.md §3.2.
std::string line(const std::string& name, const std::string& value) {
  return name + std::string(28 - name.size(), ' ') + ":" + value;
}

std::string crlf(const std::vector<std::string>& lines) {
  std::string text;
  for (const std::string& l : lines) {
    text += l + "\r\n";
  }
  return text;
}

/// Another lab's test LAB-2024-117: 1000 samples at 10 kHz from −50 ms, bag pressure in kPa,
/// impactor acceleration in g, a sled velocity; a sample is NOVALUE.
class ForeignTest {
 public:
  static constexpr std::size_t kSamples = 1000;

  explicit ForeignTest(const Encoding& e) : e_(e) {
    channels_.push_back({channelHeader("Bag pressure", "NOVALUE", "S0AIRB000000PR0P", "kPa"),
                         samples("1.5", "0.25")});
    channels_.push_back({channelHeader("Impactor acceleration X", "ACC-X", "S0IMPA000000ACXA", "g"),
                         samples("2", "-0.5")});
    channels_.push_back({channelHeader("Sled velocity", "NOVALUE", "S0SLED000000VEX0", "m/s"),
                         samples("7.25E+00", "0")});
  }

  std::vector<std::string>& header(std::size_t channel) { return channels_[channel].header; }
  std::vector<std::string>& samplesOf(std::size_t channel) { return channels_[channel].samples; }

  /// The files by path inside the test folder.
  std::map<std::string, std::string> files() const {
    std::map<std::string, std::string> f;
    f["LAB-2024-117.mme"] = e_.bom + crlf(testFile());
    f["Channel/LAB-2024-117.chn"] = e_.bom + crlf(channelList());
    for (std::size_t i = 0; i < channels_.size(); ++i) {
      std::vector<std::string> lines = channels_[i].header;
      lines.insert(lines.end(), channels_[i].samples.begin(), channels_[i].samples.end());
      f["Channel/LAB-2024-117.00" + std::to_string(i + 1)] = e_.bom + crlf(lines);
    }
    return f;
  }

  void writeFolder(const fs::path& root) const {
    for (const auto& [name, bytes] : files()) {
      writeBytes(root / name, bytes);
    }
  }

  std::string comment() const {
    return "Cabin 23" + e_.degree + "C " + e_.ellipsis + " humidity 45 %";
  }

 private:
  struct Channel {
    std::vector<std::string> header;
    std::vector<std::string> samples;
  };

  std::vector<std::string> testFile() const {
    return {line("Data format edition number", "1.6"),
            line("Laboratory name", "Crash Lab S" + e_.uUmlaut + "d"),
            line("Laboratory test ref. number", "LAB-2024-117"),
            line("Title", "Airbag static deployment"),
            line("Date of the test", "2024-05-14"),
            line("Timestamp", "14/05/2024 10:32:45"),
            line("Number of test objects", "1"),
            line("Name of test object 1", "Steering wheel module"),
            line("Mass test object 1", "NOVALUE"),
            line("Comments", comment()),
            line("Comments", "second comment")};
  }

  static std::vector<std::string> channelList() {
    return {line("Instrumentation standard", "SAEJ211"), line("Number of channels", "3"),
            line("Name of channel 001", "S0AIRB000000PR0P / Bag pressure"),
            line("Name of channel 002", "S0IMPA000000ACXA / Impactor acceleration X"),
            line("Name of channel 003", "S0SLED000000VEX0 / Sled velocity")};
  }

  static std::vector<std::string> channelHeader(const std::string& name, const std::string& lab,
                                                const std::string& code, const std::string& unit) {
    return {line("Test object number", "1"),
            line("Name of the channel", name),
            line("Laboratory channel code", lab),
            line("Channel code", code),
            line("Channel frequency class", "1000"),
            line("Unit", unit),
            line("Transducer id", "SN " + code.substr(2, 4)),
            line("Sampling interval", "1E-04"),
            line("Bit resolution", "12"),
            line("Time of first sample", "-0.05"),
            line("Number of samples", std::to_string(kSamples)),
            line("Reference channel", "implicit"),
            line("Data status", "ok")};
  }

  /// `atT0` at sample 500 (T0), `other` elsewhere, NOVALUE at sample 3, and one sample with
  /// blanks around it and, when positive, a '+' sign (sample 10).
  static std::vector<std::string> samples(const std::string& atT0, const std::string& other) {
    std::vector<std::string> s(kSamples, other);
    s[3] = "NOVALUE";
    s[10] = (other[0] == '-' ? "  " : "  +") + other + "  ";
    s[500] = atT0;
    return s;
  }

  Encoding e_;
  std::vector<Channel> channels_;
};

class MmeImport : public ExchangeDir {
 protected:
  /// The checks a correct reading of ForeignTest passes.
  static void expectForeignRun(const RunRecord& run) {
    EXPECT_REL_NEAR(run.header.sampleRateHz, 10000, 1e-12);   // 1 / 1E-04 s
    EXPECT_EQ(run.t0Scan, std::optional<std::int64_t>(500));  // 0.05 s / 1E-04 s
    EXPECT_EQ(run.header.pretriggerScans, 500);
    EXPECT_FALSE(run.fireScan);
    EXPECT_EQ(run.status, RunStatus::Complete);
    EXPECT_EQ(run.header.startedUtc, "2024-05-14");
    // cp1252 0xB0 is °, 0x85 is … (not a line break); the comments in order, one per line.
    EXPECT_EQ(run.header.notes,
              "Cabin 23\xC2\xB0"
              "C \xE2\x80\xA6 humidity 45 %\nsecond comment");
    const json& mme = run.header.setup.at("iso_mme");
    EXPECT_EQ(mme.at("Timestamp"), "14/05/2024 10:32:45") << "split at the first colon only";
    EXPECT_EQ(mme.at("Laboratory name"),
              "Crash Lab S\xC3\xBC"
              "d");
    EXPECT_EQ(mme.at("Laboratory test ref. number"), "LAB-2024-117");
    EXPECT_TRUE(mme.at("Mass test object 1").is_null()) << "NOVALUE is none";
    EXPECT_EQ(mme.at("Comments").size(), 2u);
    ASSERT_EQ(run.channels.size(), 3u);

    const ChannelRecord& p = run.channels[0];
    EXPECT_EQ(p.name, "Bag pressure") << "the channel list's name: no laboratory code";
    EXPECT_EQ(p.role, "bag_pressure");
    EXPECT_EQ(p.quantity, "pressure");
    EXPECT_EQ(p.unit, "Pa");
    EXPECT_EQ(p.sensorSerial, "SN AIRB");
    EXPECT_EQ(p.scaling.maxdata, 4095u);  // 12 bits
    ASSERT_EQ(p.values.size(), ForeignTest::kSamples);
    EXPECT_REL_NEAR(p.values[500], 1500, 1e-12);  // 1.5 kPa
    EXPECT_REL_NEAR(p.values[0], 250, 1e-12);
    EXPECT_REL_NEAR(p.values[10], 250, 1e-12);
    EXPECT_TRUE(std::isnan(p.values[3])) << "NOVALUE is NaN";

    const ChannelRecord& a = run.channels[1];
    EXPECT_EQ(a.name, "ACC-X");
    EXPECT_EQ(a.role, "target_acceleration");
    EXPECT_EQ(a.unit, "m/s^2");
    EXPECT_REL_NEAR(a.values[500], 2 * kStandardGravity, 1e-12);
    EXPECT_REL_NEAR(a.values[0], -0.5 * kStandardGravity, 1e-12);

    const ChannelRecord& v = run.channels[2];
    EXPECT_EQ(v.role, "spare") << "a sled is not the ATS target";
    EXPECT_EQ(v.quantity, "velocity");
    EXPECT_EQ(v.values[500], 7.25);

    int conversions = 0;
    for (const EventRecord& e : run.events) {
      conversions += e.kind == "import";
    }
    EXPECT_EQ(conversions, 2) << "kPa → Pa and g → m/s² are recorded with the run";
  }

  fs::path foreign(const Encoding& e) {
    ForeignTest(e).writeFolder(dir_ / "foreign");
    return dir_ / "foreign";
  }
};

TEST_F(MmeImport, AForeignCp1252TestWithCrLfReadsWithItsUnitsTimeBaseAndText) {
  expectForeignRun(importMme(foreign(kCp1252).string()));
}

TEST_F(MmeImport, TheSameTestInUtf8WithBomReadsTheSame) {
  expectForeignRun(importMme(foreign(kUtf8Bom).string()));
}

TEST_F(MmeImport, AZipOfTheTestFolderReadsTheSame) {
  {
    ZipWriter zip(path("foreign.zip"));
    for (const auto& [name, bytes] : ForeignTest(kCp1252).files()) {
      zip.add("LAB-2024-117/" + name, bytes, 0);
    }
    zip.commit();
  }
  expectForeignRun(importMme(path("foreign.zip")));
}

TEST_F(MmeImport, AForeignTestExportsAndReadsBack) {
  const RunRecord run = importMme(foreign(kCp1252).string());
  exportMme(run, path("again"));
  const RunRecord back = importMme(path("again"));
  EXPECT_EQ(back.t0Scan, std::optional<std::int64_t>(500));
  ASSERT_EQ(back.channels.size(), 3u);
  EXPECT_EQ(back.channels[0].unit, "Pa");
  EXPECT_EQ(back.channels[0].values[500], 1500);
  EXPECT_TRUE(std::isnan(back.channels[0].values[3]));
  EXPECT_EQ(back.header.notes, run.header.notes);
}

TEST_F(MmeImport, AMissingNumberOfSamplesNamesTheFileAndLine) {
  ForeignTest test(kCp1252);
  auto& header = test.header(0);
  header.erase(
      std::remove_if(header.begin(), header.end(),
                     [](const std::string& l) { return l.rfind("Number of samples", 0) == 0; }),
      header.end());
  test.writeFolder(dir_ / "foreign");
  const InputError e = test::inputErrorFrom([&] { importMme(path("foreign")); });
  // The header ends where the samples begin: the line after its last descriptor.
  EXPECT_EQ(e.field(),
            path("foreign") + "/Channel/LAB-2024-117.001:" + std::to_string(header.size() + 1));
  EXPECT_NE(e.detail().find("Number of samples"), std::string::npos) << e.detail();
}

TEST_F(MmeImport, ANonNumericSampleNamesTheFileAndLine) {
  ForeignTest test(kCp1252);
  test.samplesOf(1)[7] = "1,25";  // a decimal comma
  test.writeFolder(dir_ / "foreign");
  const InputError e = test::inputErrorFrom([&] { importMme(path("foreign")); });
  EXPECT_EQ(e.field(), path("foreign") + "/Channel/LAB-2024-117.002:" +
                           std::to_string(test.header(1).size() + 8));
  EXPECT_NE(e.detail().find("'1,25'"), std::string::npos) << e.detail();
}

TEST_F(MmeImport, ACountThatDiffersFromTheSamplesNamesTheNumberOfSamplesLine) {
  ForeignTest test(kCp1252);
  test.samplesOf(2).pop_back();
  test.writeFolder(dir_ / "foreign");
  const InputError e = test::inputErrorFrom([&] { importMme(path("foreign")); });
  EXPECT_EQ(e.field(), path("foreign") + "/Channel/LAB-2024-117.003:11");
  EXPECT_NE(e.detail().find("999"), std::string::npos) << e.detail();
}

TEST_F(MmeImport, ChannelsAtDifferentRatesAreRefused) {
  ForeignTest test(kCp1252);
  test.header(1)[7] = line("Sampling interval", "2E-04");
  test.writeFolder(dir_ / "foreign");
  const InputError e = test::inputErrorFrom([&] { importMme(path("foreign")); });
  EXPECT_EQ(e.field(), path("foreign") + "/Channel/LAB-2024-117.002:8");
}

TEST_F(MmeImport, AMissingPathOrChannelFileIsAnInputError) {
  EXPECT_EQ(test::inputErrorFrom([&] { importMme(path("nothing")); }).field(), path("nothing"));
  foreign(kCp1252);
  fs::remove(dir_ / "foreign/Channel/LAB-2024-117.003");
  const InputError e = test::inputErrorFrom([&] { importMme(path("foreign")); });
  EXPECT_EQ(e.field(), path("foreign") + "/Channel/LAB-2024-117.chn");
  EXPECT_NE(e.detail().find("LAB-2024-117.003"), std::string::npos) << e.detail();
}

// --- text ----------------------------------------------------------------------------------------

TEST(MmeText, Cp1252MapsItsPrintableHighBytesAndLatin1TheUndefinedOnes) {
  // 0x80 €, 0x85 …, 0x92 ’, 0x9F Ÿ (cp1252); 0x81 undefined → U+0081; 0xE9 é (both).
  EXPECT_EQ(mme::decodeText("\x80\x85\x92\x9F\x81\xE9", "f"),
            "\xE2\x82\xAC\xE2\x80\xA6\xE2\x80\x99\xC5\xB8\xC2\x81\xC3\xA9");
  EXPECT_EQ(mme::decodeText("\xEF\xBB\xBF"
                            "caf\xC3\xA9",
                            "f"),
            "caf\xC3\xA9")
      << "BOM removed";
  EXPECT_EQ(mme::decodeText("caf\xC3\xA9", "f"), "caf\xC3\xA9") << "valid UTF-8 kept";
  EXPECT_EQ(test::inputErrorFrom([] {
              mme::decodeText(
                  "\xFF\xFE"
                  "A\0",
                  "x.mme");
            }).field(),
            "x.mme:1");
}

TEST(MmeText, LinesSplitAtLineFeedsOnlyAndDescriptorsAtTheFirstColon) {
  const auto lines =
      mme::splitLines(mme::decodeText("a\x85"
                                      "b\r\nTimestamp :10:32:45\r\n",
                                      "f"));
  EXPECT_EQ(lines, (std::vector<std::string>{"a\xE2\x80\xA6"
                                             "b",
                                             "Timestamp :10:32:45"}));
  const auto d = mme::parseDescriptor(lines[1], 2);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->name, "Timestamp");
  EXPECT_EQ(d->value, std::optional<std::string>("10:32:45"));
  EXPECT_FALSE(mme::parseDescriptor("Unit    : NOVALUE ", 1)->value);
  EXPECT_FALSE(mme::parseDescriptor("Comments:", 1)->value);
  EXPECT_FALSE(mme::parseDescriptor("1.5E+00", 1));
  EXPECT_EQ(mme::descriptorLine("Unit", "Pa"), "Unit                        :Pa\r\n");
  EXPECT_EQ(mme::descriptorLine("Transducer id", ""), "Transducer id               :NOVALUE\r\n");
}

}  // namespace
}  // namespace ats::db
