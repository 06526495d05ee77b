// The ISO-MME export (STANDARDS.md §3.2): the test file, the channel list and one file per channel,
// as a folder or a .zip. Every line is a descriptor `{name:<28}:{value}` ending in CR/LF, text is
// UTF-8 without a BOM, and every value is a function of the run's fields alone (no clock, no
// locale), so exporting an import of an export gives the same bytes.
#include "exchange.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <optional>
#include <string>
#include <vector>

#include "atomic_output.h"
#include "exchange_common.h"
#include "mme_codes.h"
#include "mme_own_fields.h"
#include "mme_text.h"
#include "model/units.h"
#include "zip_archive.h"

namespace ats::db {
namespace {

using exchange::formatRounded;
using exchange::formatScientific;
using exchange::formatShortest;
using exchange::singleLine;
using mme::descriptorLine;

struct TreeFile {
  std::string path;  ///< relative to the test folder, '/'-separated
  std::string text;
};

/// Descriptor lines appended to one file's text.
class Lines {
 public:
  void add(std::string_view name, std::string_view value) { text_ += descriptorLine(name, value); }
  std::string take() { return std::move(text_); }

 private:
  std::string text_;
};

std::string optionalScan(const std::optional<std::int64_t>& scan) {
  return scan ? std::to_string(*scan) : std::string();
}

std::string oneLineJson(const nlohmann::json& value) {
  return value.dump(-1, ' ', true, nlohmann::json::error_handler_t::replace);
}

/// The test number, which names the files and is the Laboratory test ref. number: ATS-<run id>
/// with six digits or more (ATS-000042) for a stored run; ATS-<first 8 characters of the UUID> for
/// one that never reached the database; ATS-unstored without either.
std::string testNumber(const RunRecord& run) {
  if (run.id > 0) {
    const std::string digits = std::to_string(run.id);
    return "ATS-" + std::string(digits.size() < 6 ? 6 - digits.size() : 0, '0') + digits;
  }
  std::string uuid;
  for (const char c : run.header.uuid.substr(0, 8)) {
    if (std::isalnum(static_cast<unsigned char>(c)) != 0) {
      uuid += c;
    }
  }
  return uuid.empty() ? "ATS-unstored" : "ATS-" + uuid;
}

/// The calendar fields of an ISO 8601 date or time "YYYY-MM-DD[THH:MM:SS…]", if it starts like one.
struct Calendar {
  std::tm fields{};
  bool hasTime = false;
};

std::optional<Calendar> calendarTime(const std::string& iso) {
  const std::string pattern = "dddd-dd-ddXdd:dd:dd";
  const auto matches = [&](std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) {
      const bool digit = std::isdigit(static_cast<unsigned char>(iso[i])) != 0;
      if (pattern[i] == 'd' ? !digit : (pattern[i] != 'X' && iso[i] != pattern[i])) {
        return false;
      }
    }
    return true;
  };
  if (iso.size() < 10 || !matches(10)) {
    return std::nullopt;
  }
  Calendar c;
  const auto field = [&](std::size_t at, std::size_t n) { return std::stoi(iso.substr(at, n)); };
  c.fields.tm_year = field(0, 4) - 1900;
  c.fields.tm_mon = field(5, 2) - 1;
  c.fields.tm_mday = field(8, 2);
  c.hasTime = iso.size() >= pattern.size() && matches(pattern.size());
  if (c.hasTime) {
    c.fields.tm_hour = field(11, 2);
    c.fields.tm_min = field(14, 2);
    c.fields.tm_sec = field(17, 2);
  }
  return c;
}

std::string formatCalendar(const char* format, int a, int b, int c) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, format, a, b, c);
  return buffer;
}

std::string dateOfTest(const std::optional<Calendar>& c) {
  if (!c) {
    return {};
  }
  const std::tm& t = c->fields;
  return formatCalendar("%04d-%02d-%02d", t.tm_year + 1900, t.tm_mon + 1, t.tm_mday);
}

/// "DD/MM/YYYY HH:MM:SS" (UTC), as in STANDARDS.md's example.
std::string timestamp(const std::optional<Calendar>& c) {
  if (!c || !c->hasTime) {
    return {};
  }
  const std::tm& t = c->fields;
  return formatCalendar("%02d/%02d/%04d", t.tm_mday, t.tm_mon + 1, t.tm_year + 1900) + " " +
         formatCalendar("%02d:%02d:%02d", t.tm_hour, t.tm_min, t.tm_sec);
}

std::string join(const std::vector<std::string>& parts, const std::string& separator) {
  std::string joined;
  for (const std::string& p : parts) {
    joined += (joined.empty() ? "" : separator) + p;
  }
  return joined;
}

/// "Bag DAB-7 / Target small / 150 mm standoff", from what the setup has.
std::string title(const exchange::SetupFields& s, const std::string& test) {
  std::vector<std::string> parts;
  if (!s.bag.empty()) {
    parts.push_back("Bag " + singleLine(s.bag));
  }
  if (!s.target.empty()) {
    parts.push_back("Target " + singleLine(s.target));
  } else if (s.targetMassKg) {
    parts.push_back(formatRounded(*s.targetMassKg, 3) + " kg target");
  }
  if (s.standoffM) {
    parts.push_back(formatRounded(*s.standoffM * 1000, 1) + " mm standoff");
  }
  return parts.empty() ? "ATS run " + test : join(parts, " / ");
}

/// For people reading the file: the operator, the reservoir and orifice (SI and the lab's
/// units), the notes one line each. The exact values are in the custom descriptors.
std::vector<std::string> comments(const RunRecord& run, const exchange::SetupFields& s) {
  std::vector<std::string> lines;
  if (!singleLine(run.header.operatorName).empty()) {
    lines.push_back("Operator: " + singleLine(run.header.operatorName));
  }
  std::vector<std::string> shot;
  if (s.reservoirPressureGaugePa) {
    const double pa = *s.reservoirPressureGaugePa;
    shot.push_back("Reservoir " + formatRounded(pa, 0) + " Pa gauge (" +
                   formatRounded(units::paToPsi(pa), 2) + " psig)");
  }
  if (s.orificeDiameterM) {
    shot.push_back("orifice " + formatRounded(*s.orificeDiameterM * 1000, 2) + " mm");
  }
  if (!shot.empty()) {
    lines.push_back(join(shot, ", "));
  }
  for (const std::string& note : mme::splitLines(run.header.notes)) {
    if (!singleLine(note).empty()) {
      lines.push_back(singleLine(note));
    }
  }
  return lines;
}

nlohmann::json eventsJson(const std::vector<EventRecord>& events) {
  nlohmann::json array = nlohmann::json::array();
  for (const EventRecord& e : events) {
    array.push_back({{"utc", e.utc}, {"scan", e.scan}, {"kind", e.kind}, {"message", e.message}});
  }
  return array;
}

void addOwnFields(Lines& l, const RunRecord& run) {
  namespace own = mme::own;
  const RunHeader& h = run.header;
  l.add(own::kRunUuid, singleLine(h.uuid));
  l.add(own::kRunId, std::to_string(run.id));
  l.add(own::kStatus, toString(run.status));
  l.add(own::kStartedUtc, singleLine(h.startedUtc));
  l.add(own::kEndedUtc, singleLine(run.endedUtc));
  l.add(own::kOperator, singleLine(h.operatorName));
  l.add(own::kSampleRate, formatShortest(h.sampleRateHz));
  l.add(own::kPretrigger, std::to_string(h.pretriggerScans));
  l.add(own::kFireScan, optionalScan(run.fireScan));
  l.add(own::kFireScanSource, singleLine(run.fireScanSource));
  l.add(own::kT0Scan, optionalScan(run.t0Scan));
  l.add(own::kTags, oneLineJson(h.tags));
  l.add(own::kNotes, oneLineJson(h.notes));
  l.add(own::kSetup, oneLineJson(h.setup));
  l.add(own::kRig, oneLineJson(h.rig));
  l.add(own::kCounters, oneLineJson(run.counters));
  l.add(own::kChecklist, oneLineJson(run.checklist));
  l.add(own::kEvents, oneLineJson(eventsJson(run.events)));
}

std::string testFile(const RunRecord& run, const std::string& test) {
  const exchange::SetupFields s = exchange::setupFields(run.header.setup);
  const std::optional<Calendar> started = calendarTime(run.header.startedUtc);
  Lines l;
  l.add("Data format edition number", "1.6");
  l.add("Laboratory name", "ATS Control");
  l.add("Laboratory test ref. number", test);
  l.add("Title", title(s, test));
  l.add("Type of the test", "Component test rig");
  l.add("Date of the test", dateOfTest(started));
  l.add("Timestamp", timestamp(started));
  l.add("Number of test objects", "1");
  l.add("Name of test object 1", "ATS rig");
  l.add("Mass test object 1", s.targetMassKg ? formatShortest(*s.targetMassKg) : "");
  for (const std::string& comment : comments(run, s)) {
    l.add("Comments", comment);
  }
  addOwnFields(l, run);
  return l.take();
}

std::string channelNumber(std::size_t index) {
  char buffer[24];
  std::snprintf(buffer, sizeof buffer, "%03zu", index + 1);
  return buffer;
}

std::string channelList(const RunRecord& run) {
  Lines l;
  l.add("Instrumentation standard", "SAEJ211");
  l.add("Number of channels", std::to_string(run.channels.size()));
  for (std::size_t i = 0; i < run.channels.size(); ++i) {
    l.add("Name of channel " + channelNumber(i),
          mme::channelCode(run.channels[i], i + 1) + " / " + singleLine(run.channels[i].name));
  }
  return l.take();
}

/// The samples as written, and as a reader gets them back (the text parsed), so the extremes are
/// found among exactly the values an import will hold.
struct SampleText {
  std::string lines;
  std::vector<double> values;
};

SampleText sampleText(const ChannelRecord& channel) {
  SampleText s;
  s.values.reserve(channel.size());
  for (std::size_t scan = 0; scan < channel.size(); ++scan) {
    const double value = channel.engineering(scan);
    const std::string text = std::isfinite(value) ? formatScientific(value) : mme::kNoValue;
    s.lines += text + "\r\n";
    s.values.push_back(exchange::parseNumber(text).value_or(std::nan("")));
  }
  return s;
}

/// The first scan holding the largest (or, with `lower`, the smallest) value; none if all NaN.
std::optional<std::size_t> firstExtreme(const std::vector<double>& values, bool lower) {
  std::optional<std::size_t> at;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isnan(values[i]) &&
        (!at || (lower ? values[i] < values[*at] : values[i] > values[*at]))) {
      at = i;
    }
  }
  return at;
}

void addExtreme(Lines& l, const RunRecord& run, const SampleText& s, bool lower) {
  const std::optional<std::size_t> at = firstExtreme(s.values, lower);
  l.add(lower ? "First global minimum value" : "First global maximum value",
        at ? formatScientific(s.values[*at]) : "");
  l.add(lower ? "Time of minimum value" : "Time of maximum value",
        at ? formatShortest(run.timeOfScanS(*at)) : "");
}

/// The model of the transducer with that serial in the rig file's `sensors[]`, if listed.
std::string transducerType(const nlohmann::json& rig, const std::string& serial) {
  if (serial.empty() || !rig.is_object() || !rig.contains("sensors") ||
      !rig["sensors"].is_array()) {
    return {};
  }
  for (const nlohmann::json& sensor : rig["sensors"]) {
    if (sensor.is_object() && sensor.value("serial", nlohmann::json()) == serial &&
        sensor.contains("model") && sensor["model"].is_string()) {
      return singleLine(sensor["model"].get<std::string>());
    }
  }
  return {};
}

/// Bits of an ADC whose largest count is `maxdata` (65535 → 16).
int bitResolution(std::uint32_t maxdata) {
  int bits = 0;
  while (bits < 32 && ((std::uint64_t{1} << bits) - 1) < maxdata) {
    ++bits;
  }
  return bits;
}

std::string channelDescription(const ChannelRecord& c) {
  std::string role = singleLine(c.role);
  std::replace(role.begin(), role.end(), '_', ' ');
  return singleLine(c.name + " " + role);
}

std::string channelFile(const RunRecord& run, std::size_t index) {
  const ChannelRecord& c = run.channels[index];
  const std::string code = mme::channelCode(c, index + 1);
  const SampleText samples = sampleText(c);
  Lines l;
  l.add("Test object number", "1");
  l.add("Name of the channel", channelDescription(c));
  l.add("Laboratory channel code", singleLine(c.name));
  l.add("Channel code", code);
  l.add("Dimension", code.substr(12, 2));
  l.add("Direction", code[14] == 'X' ? "X" : "");
  l.add("Channel frequency class", "");  // unfiltered
  l.add("Unit", mme::mmeUnit(singleLine(c.unit)));
  l.add("Transducer type", transducerType(run.header.rig, c.sensorSerial));
  l.add("Transducer id", singleLine(c.sensorSerial));
  l.add("Sampling interval", formatShortest(1 / run.header.sampleRateHz));
  l.add("Bit resolution", std::to_string(bitResolution(c.scaling.maxdata)));
  l.add("Time of first sample", formatShortest(run.timeOfScanS(0)));
  l.add("Number of samples", std::to_string(c.size()));
  l.add("Reference channel", "implicit");
  l.add("Data source", c.role == "velocity" ? "calculation" : "transducer");
  l.add("Data status", "ok");
  addExtreme(l, run, samples, false);
  addExtreme(l, run, samples, true);
  l.add(mme::own::kRole, singleLine(c.role));
  l.add(mme::own::kQuantity, singleLine(c.quantity));
  return l.take() + samples.lines;
}

std::vector<TreeFile> testTree(const RunRecord& run) {
  const std::string test = testNumber(run);
  std::vector<TreeFile> files;
  files.push_back({test + ".mme", testFile(run, test)});
  files.push_back({"Channel/" + test + ".chn", channelList(run)});
  for (std::size_t i = 0; i < run.channels.size(); ++i) {
    files.push_back({"Channel/" + test + "." + channelNumber(i), channelFile(run, i)});
  }
  return files;
}

bool isZipPath(const std::string& path) {
  if (path.size() < 4) {
    return false;
  }
  std::string extension = path.substr(path.size() - 4);
  for (char& c : extension) {
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  return extension == ".zip";
}

/// The archive's file times: the run's start (to the DOS format's 2 s), whose calendar fields
/// are stored as they are in whatever time zone the export runs, so that the same run always
/// gives the same archive. 1980-01-01 (the DOS epoch) for a run without a start time.
std::time_t archiveTime(const RunRecord& run) {
  const std::optional<Calendar> started = calendarTime(run.header.startedUtc);
  std::tm t = started ? started->fields : std::tm{};
  if (t.tm_year < 80) {
    t = std::tm{};
    t.tm_year = 80;
    t.tm_mday = 1;
  }
  t.tm_isdst = -1;
  return std::mktime(&t);  // libzip stores localtime() of it: the same calendar fields
}

}  // namespace

void exportMme(const RunRecord& run, const std::string& path) {
  exchange::checkExportable(run, path);
  const std::vector<TreeFile> files = testTree(run);
  if (isZipPath(path)) {
    ZipWriter zip(path);
    const std::time_t modified = archiveTime(run);
    for (const TreeFile& f : files) {
      zip.add(f.path, f.text, modified);
    }
    zip.commit();
    return;
  }
  AtomicFolder folder(path);
  for (const TreeFile& f : files) {
    folder.write(f.path, f.text);
  }
  folder.commit();
}

}  // namespace ats::db
