// The ISO-MME import (STANDARDS.md §3.2): a test folder or a .zip of one, written by exportMme or
// by another lab. The standard descriptors give the channels and their time base; the custom
// ones exportMme writes (mme_own_fields.h), when present, restore the run's own fields exactly.
#include "exchange.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "atomic_output.h"
#include "exchange_common.h"
#include "mme_codes.h"
#include "mme_own_fields.h"
#include "mme_text.h"
#include "model/error.h"
#include "zip_archive.h"

namespace ats::db {
namespace {

namespace fs = std::filesystem;
using mme::DescriptorBlock;

std::string lower(std::string text) {
  for (char& c : text) {
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  return text;
}

bool endsWith(const std::string& text, const std::string& suffix) {
  return text.size() >= suffix.size() &&
         text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string withoutTrailingSlash(std::string path) {
  while (path.size() > 1 && path.back() == '/') {
    path.pop_back();
  }
  return path;
}

/// The files of one test, from a folder or a .zip, by '/'-separated paths inside it.
class TestFiles {
 public:
  explicit TestFiles(const std::string& path) : path_(withoutTrailingSlash(path)) {
    std::error_code ec;
    if (fs::is_directory(path, ec)) {
      listFolder();
    } else if (fs::is_regular_file(path, ec)) {
      zip_ = std::make_unique<ZipReader>(path);
      names_ = zip_->names();
    } else {
      throw InputError(path, "does not exist",
                       "give an ISO-MME test folder (<TestNo>.mme and Channel/) or a .zip of one");
    }
  }

  const std::vector<std::string>& names() const { return names_; }
  /// The stored name equal to `wanted` but for ASCII case (writers on Windows differ), if any.
  std::optional<std::string> find(const std::string& wanted) const {
    for (const std::string& name : names_) {
      if (lower(name) == lower(wanted)) {
        return name;
      }
    }
    return std::nullopt;
  }
  std::string where(const std::string& name) const { return path_ + "/" + name; }
  /// A file's text as UTF-8 (mme::decodeText).
  std::string text(const std::string& name) const {
    const std::string bytes =
        zip_ ? zip_->read(name) : readWholeFile((fs::path(path_) / name).string());
    return mme::decodeText(bytes, where(name));
  }

 private:
  void listFolder() {
    for (const auto& entry :
         fs::recursive_directory_iterator(path_, fs::directory_options::skip_permission_denied)) {
      if (entry.is_regular_file()) {
        names_.push_back(entry.path().lexically_relative(path_).generic_string());
      }
    }
    std::sort(names_.begin(), names_.end());
  }

  std::string path_;
  std::unique_ptr<ZipReader> zip_;
  std::vector<std::string> names_;
};

/// Where a test's files are: `<root><TestNo>.mme`, `<root>Channel/<name>.chn`, and the channel
/// files `<root>Channel/<name>.001` …; `<root>` is empty or one folder (a .zip of the folder).
struct Layout {
  std::string testFile;
  std::string channelList;
  std::string channelStem;  ///< the channel list's path without ".chn"
};

std::string folderOf(const std::string& name) {
  const std::size_t slash = name.rfind('/');
  return slash == std::string::npos ? std::string() : name.substr(0, slash + 1);
}

std::string stemOf(const std::string& name) {
  const std::string file = name.substr(folderOf(name).size());
  return file.substr(0, file.rfind('.'));
}

std::string listed(const std::vector<std::string>& names) {
  std::string text;
  for (const std::string& n : names) {
    text += (text.empty() ? "" : ", ") + n;
  }
  return text;
}

std::string findTestFile(const TestFiles& files, const std::string& path) {
  std::vector<std::string> found;
  for (const std::string& name : files.names()) {
    const bool appleDouble = name.substr(folderOf(name).size()).rfind("._", 0) == 0;
    if (endsWith(lower(name), ".mme") && std::count(name.begin(), name.end(), '/') <= 1 &&
        !appleDouble) {
      found.push_back(name);
    }
  }
  if (found.size() != 1) {
    throw InputError(path,
                     found.empty() ? "holds no ISO-MME test file (<TestNo>.mme)"
                                   : "holds several test files (" + listed(found) + ")",
                     "give one ISO-MME test: a folder with <TestNo>.mme and Channel/<TestNo>.chn");
  }
  return found.front();
}

std::string findChannelList(const TestFiles& files, const std::string& testFile) {
  const std::string folder = folderOf(testFile) + "Channel/";
  if (auto same = files.find(folder + stemOf(testFile) + ".chn")) {
    return *same;
  }
  std::vector<std::string> found;
  for (const std::string& name : files.names()) {
    if (lower(folderOf(name)) == lower(folder) && endsWith(lower(name), ".chn")) {
      found.push_back(name);
    }
  }
  if (found.size() != 1) {
    throw InputError(files.where(testFile),
                     "has " + std::string(found.empty() ? "no" : "more than one") +
                         " channel list (.chn) in " + folder + " beside it",
                     "an ISO-MME test keeps its channel list in Channel/<TestNo>.chn");
  }
  return found.front();
}

Layout locate(const TestFiles& files, const std::string& path) {
  Layout layout;
  layout.testFile = findTestFile(files, path);
  layout.channelList = findChannelList(files, layout.testFile);
  layout.channelStem = layout.channelList.substr(0, layout.channelList.size() - 4);
  return layout;
}

std::string channelNumber(std::int64_t number) {
  char buffer[24];
  std::snprintf(buffer, sizeof buffer, "%03lld", static_cast<long long>(number));
  return buffer;
}

// --- the test file ----------------------------------------------------------------------------

/// Another writer's test file, kept whole in the setup as `iso_mme` (names → values, null for
/// NOVALUE, `Comments` as a list), its target mass as `target.mass_kg`.
nlohmann::json setupFromTestFile(const DescriptorBlock& test) {
  nlohmann::json fields = nlohmann::json::object();
  nlohmann::json comments = nlohmann::json::array();
  for (const mme::Descriptor& d : test.descriptors()) {
    const nlohmann::json value = d.value ? nlohmann::json(*d.value) : nlohmann::json();
    if (lower(d.name) == "comments") {
      comments.push_back(value);
    } else if (!d.name.empty() && d.name.front() != '.' && !fields.contains(d.name)) {
      fields[d.name] = value;
    }
  }
  fields["Comments"] = comments;
  nlohmann::json setup = {{"iso_mme", fields}};
  const std::optional<std::string> mass = test.text("Mass test object 1");
  if (const auto kg = mass ? exchange::parseNumber(*mass) : std::nullopt) {
    setup["target"]["mass_kg"] = *kg;
  }
  return setup;
}

/// The fields every ISO-MME test file gives: notes from the Comments (in order, one per line),
/// the start from `Date of the test` when it is ISO 8601 (YYYY-MM-DD; otherwise it is kept only
/// in the setup, as written).
void readTestFile(const DescriptorBlock& test, RunRecord& run) {
  run.status = RunStatus::Complete;
  run.fireScanSource = "none";
  run.header.setup = setupFromTestFile(test);
  for (const mme::Descriptor& d : test.descriptors()) {
    if (lower(d.name) == "comments" && d.value) {
      run.header.notes += (run.header.notes.empty() ? "" : "\n") + *d.value;
    }
  }
  const std::string date = test.text("Date of the test").value_or("");
  const auto digits = [&](std::size_t at, std::size_t n) {
    return std::all_of(date.begin() + at, date.begin() + at + n,
                       [](char c) { return std::isdigit(static_cast<unsigned char>(c)) != 0; });
  };
  const bool iso = date.size() >= 10 && digits(0, 4) && date[4] == '-' && digits(5, 2) &&
                   date[7] == '-' && digits(8, 2);
  run.header.startedUtc = iso ? date.substr(0, 10) : std::string();
}

// --- the channels -----------------------------------------------------------------------------

/// A channel's time base: `Sampling interval` (s, required, > 0) and `Time of first sample` (s
/// from T0; 0 when absent), with the lines they are on for errors.
struct TimeBase {
  double intervalS = 0;
  double firstSampleS = 0;
  std::size_t intervalLine = 0;
  std::size_t firstSampleLine = 0;
};

TimeBase timeBase(const DescriptorBlock& header) {
  TimeBase t;
  t.intervalS = header.requiredNumber("Sampling interval");
  t.intervalLine = header.find("Sampling interval")->line;
  if (!(t.intervalS > 0) || !std::isfinite(t.intervalS)) {
    throw InputError(
        header.where(t.intervalLine),
        "'Sampling interval' is " + exchange::formatShortest(t.intervalS) + " s: it must be > 0",
        "write the time between samples in seconds, e.g. 1E-04 for 10 kHz");
  }
  t.firstSampleS = header.number("Time of first sample").value_or(0);
  const mme::Descriptor* first = header.find("Time of first sample");
  t.firstSampleLine = first != nullptr ? first->line : t.intervalLine;
  return t;
}

/// Channels of one run share one time base and length: a channel that differs is refused.
void requireSameTimeBase(const TimeBase& first, const TimeBase& t, const mme::ChannelFile& file,
                         std::size_t samples) {
  const DescriptorBlock& h = file.header;
  if (std::fabs(t.intervalS - first.intervalS) > 1e-9 * first.intervalS) {
    throw InputError(h.where(t.intervalLine),
                     "'Sampling interval' is " + exchange::formatShortest(t.intervalS) +
                         " s but channel 001 has " + exchange::formatShortest(first.intervalS) +
                         " s",
                     "an ATS run holds channels sampled together: export them at one rate");
  }
  if (std::fabs(t.firstSampleS - first.firstSampleS) > first.intervalS / 2) {
    throw InputError(h.where(t.firstSampleLine),
                     "'Time of first sample' is " + exchange::formatShortest(t.firstSampleS) +
                         " s but channel 001 starts at " +
                         exchange::formatShortest(first.firstSampleS) + " s",
                     "an ATS run holds channels sampled together: export them over one window");
  }
  if (file.samples.size() != samples) {
    throw InputError(h.where(h.find("Number of samples")->line),
                     "has " + std::to_string(file.samples.size()) +
                         " samples but channel 001 has " + std::to_string(samples),
                     "an ATS run holds channels sampled together: export them over one window");
  }
}

/// The code and name the channel list gives channel `number`: "T0GENR000000PR00 / P1".
std::pair<std::string, std::string> listEntry(const DescriptorBlock& list, std::int64_t number) {
  const std::string entry = list.text("Name of channel " + channelNumber(number)).value_or("");
  const std::size_t slash = entry.find(" / ");
  if (slash == std::string::npos) {
    return {std::string(exchange::trim(entry)), {}};
  }
  return {std::string(exchange::trim(entry.substr(0, slash))),
          std::string(exchange::trim(entry.substr(slash + 3)))};
}

/// The channel's values in our unit (mme::readUnit); an event says what was converted.
void readValues(const mme::ChannelFile& file, ChannelRecord& c,
                std::vector<EventRecord>& conversions, const std::string& label) {
  const std::string unit = file.header.text("Unit").value_or("");
  const std::optional<mme::UnitReading> reading = mme::readUnit(unit);
  c.quantity = reading ? reading->quantity : (unit.empty() ? "" : "other");
  c.unit = reading ? reading->unit : unit;
  const double factor = reading ? reading->toSi : 1;
  c.values = file.samples;
  for (double& v : c.values) {
    v *= factor;
  }
  if (factor != 1) {
    conversions.push_back({utcNow(), -1, "import",
                           label + ": values converted from " + unit + " to " + c.unit + " (× " +
                               exchange::formatShortest(factor) + ")"});
  } else if (!reading && !unit.empty()) {
    conversions.push_back(
        {utcNow(), -1, "import",
         label + ": unit " + unit + " kept as it is (not a quantity ATS records)"});
  }
}

ChannelRecord readChannel(const mme::ChannelFile& file, const DescriptorBlock& list,
                          std::int64_t number, std::vector<EventRecord>& conversions) {
  const DescriptorBlock& h = file.header;
  const auto [listedCode, listedName] = listEntry(list, number);
  const std::string code = h.text("Channel code").value_or(listedCode);
  ChannelRecord c;
  c.name = h.text("Laboratory channel code")
               .value_or(!listedName.empty() ? listedName
                                             : h.text("Name of the channel").value_or(code));
  if (c.name.empty()) {
    c.name = "CH" + channelNumber(number);
  }
  c.role = h.find(mme::own::kRole) ? h.text(mme::own::kRole).value_or("") : mme::roleFromCode(code);
  c.sensorSerial = h.text("Transducer id").value_or("");
  const std::optional<std::int64_t> bits = h.integer("Bit resolution");
  if (bits && *bits >= 0 && *bits <= 32) {
    c.scaling.maxdata = static_cast<std::uint32_t>((std::uint64_t{1} << *bits) - 1);
  }
  readValues(file, c, conversions,
             "channel " + channelNumber(number) + " (" + code + ", " + c.name + ")");
  if (h.find(mme::own::kQuantity)) {
    c.quantity = h.text(mme::own::kQuantity).value_or("");
  }
  return c;
}

/// The run's time base from channel 001: sample rate 1/interval; when the first sample is at or
/// before T0, T0 is scan round(−first/interval) (the nearest scan) and the samples before it are
/// the pre-trigger. Data that start after T0 have no T0 scan: their times count from the first
/// sample, and an event says so.
void applyTimeBase(const TimeBase& t, RunRecord& run, std::vector<EventRecord>& conversions) {
  run.header.sampleRateHz = 1 / t.intervalS;
  if (t.firstSampleS <= 0) {
    run.t0Scan = std::llround(-t.firstSampleS / t.intervalS);
    run.header.pretriggerScans = *run.t0Scan;
  } else {
    conversions.push_back({utcNow(), -1, "import",
                           "the first sample is " + exchange::formatShortest(t.firstSampleS) +
                               " s after T0: times count from the first sample"});
  }
}

std::vector<EventRecord> readChannels(const TestFiles& files, const Layout& layout,
                                      const DescriptorBlock& list, RunRecord& run) {
  const std::int64_t count = list.requiredInteger("Number of channels");
  if (count < 0 || count > 999) {
    throw InputError(list.where(list.find("Number of channels")->line),
                     "'Number of channels' is " + std::to_string(count) + ": allowed 0–999",
                     "give the number of channel files (.001 …)");
  }
  std::vector<EventRecord> conversions;
  std::optional<TimeBase> first;
  for (std::int64_t k = 1; k <= count; ++k) {
    const std::string wanted = layout.channelStem + "." + channelNumber(k);
    const std::optional<std::string> name = files.find(wanted);
    if (!name) {
      throw InputError(files.where(layout.channelList),
                       "lists " + std::to_string(count) + " channels but " + wanted + " is missing",
                       "put every channel file beside the channel list, or correct the count");
    }
    const mme::ChannelFile file = mme::parseChannelFile(files.where(*name), files.text(*name));
    const TimeBase t = timeBase(file.header);
    if (first) {
      requireSameTimeBase(*first, t, file, run.channels.front().size());
    } else {
      first = t;
      applyTimeBase(t, run, conversions);
    }
    run.channels.push_back(readChannel(file, list, k, conversions));
  }
  return conversions;
}

// --- the fields exportMme keeps in custom descriptors --------------------------------------------

/// The JSON in a custom descriptor, converted to T; throws naming its line when it is not.
template <typename T>
std::optional<T> ownJson(const DescriptorBlock& test, const char* name) {
  const mme::Descriptor* d = test.find(name);
  if (d == nullptr || !d->value) {
    return std::nullopt;
  }
  try {
    return nlohmann::json::parse(*d->value).get<T>();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(
        test.where(d->line),
        "'" + std::string(name) + "' does not hold the JSON it should (" + e.what() + ")",
        "the file was changed after the export: restore it from the export");
  }
}

std::vector<EventRecord> eventsFrom(const DescriptorBlock& test) {
  std::vector<EventRecord> events;
  const auto array = ownJson<nlohmann::json>(test, mme::own::kEvents);
  if (!array) {
    return events;
  }
  try {
    for (const nlohmann::json& e : array->get<std::vector<nlohmann::json>>()) {
      events.push_back({e.at("utc").get<std::string>(), e.at("scan").get<std::int64_t>(),
                        e.at("kind").get<std::string>(), e.at("message").get<std::string>()});
    }
  } catch (const nlohmann::json::exception& e) {
    throw InputError(test.where(test.find(mme::own::kEvents)->line),
                     std::string("'") + mme::own::kEvents + "' has an event without utc, scan, " +
                         "kind and message (" + e.what() + ")",
                     "the file was changed after the export: restore it from the export");
  }
  return events;
}

/// A text field's value if the descriptor is there (NOVALUE → empty).
void ownText(const DescriptorBlock& test, const char* name, std::string& field) {
  if (const mme::Descriptor* d = test.find(name)) {
    field = d->value.value_or("");
  }
}

/// A scan's value if the descriptor is there (NOVALUE → none).
void ownScan(const DescriptorBlock& test, const char* name, std::optional<std::int64_t>& field) {
  if (test.find(name) != nullptr) {
    field = test.integer(name);
  }
}

void readOwnScalars(const DescriptorBlock& test, RunRecord& run) {
  namespace own = mme::own;
  ownText(test, own::kRunUuid, run.header.uuid);
  run.id = test.integer(own::kRunId).value_or(run.id);
  if (const std::optional<std::string> status = test.text(own::kStatus)) {
    run.status = runStatusFrom(*status, test.where(test.find(own::kStatus)->line));
  }
  ownText(test, own::kStartedUtc, run.header.startedUtc);
  ownText(test, own::kEndedUtc, run.endedUtc);
  ownText(test, own::kOperator, run.header.operatorName);
  if (const std::optional<double> rate = test.number(own::kSampleRate)) {
    if (!(*rate > 0) || !std::isfinite(*rate)) {
      throw InputError(test.where(test.find(own::kSampleRate)->line),
                       "'" + std::string(own::kSampleRate) + "' is " +
                           exchange::formatShortest(*rate) + ": it must be > 0",
                       "the file was changed after the export: restore it from the export");
    }
    run.header.sampleRateHz = *rate;
  }
  run.header.pretriggerScans = test.integer(own::kPretrigger).value_or(run.header.pretriggerScans);
  ownScan(test, own::kFireScan, run.fireScan);
  ownText(test, own::kFireScanSource, run.fireScanSource);
  ownScan(test, own::kT0Scan, run.t0Scan);
}

void readOwnStructures(const DescriptorBlock& test, RunRecord& run) {
  namespace own = mme::own;
  using Counters = std::map<std::string, std::int64_t>;
  run.header.tags = ownJson<std::vector<std::string>>(test, own::kTags).value_or(run.header.tags);
  run.header.notes = ownJson<std::string>(test, own::kNotes).value_or(run.header.notes);
  run.header.setup = ownJson<nlohmann::json>(test, own::kSetup).value_or(run.header.setup);
  run.header.rig = ownJson<nlohmann::json>(test, own::kRig).value_or(run.header.rig);
  run.counters = ownJson<Counters>(test, own::kCounters).value_or(run.counters);
  run.checklist = ownJson<nlohmann::json>(test, own::kChecklist).value_or(run.checklist);
  run.events = eventsFrom(test);
}

}  // namespace

RunRecord importMme(const std::string& path) {
  const TestFiles files(path);
  const Layout layout = locate(files, path);
  const DescriptorBlock test =
      mme::parseDescriptorFile(files.where(layout.testFile), files.text(layout.testFile));
  const DescriptorBlock list =
      mme::parseDescriptorFile(files.where(layout.channelList), files.text(layout.channelList));
  RunRecord run;
  readTestFile(test, run);
  const std::vector<EventRecord> conversions = readChannels(files, layout, list, run);
  readOwnScalars(test, run);
  readOwnStructures(test, run);
  run.events.insert(run.events.end(), conversions.begin(), conversions.end());
  return run;
}

}  // namespace ats::db
