#include "mme_text.h"

#include <array>
#include <limits>

#include "exchange_common.h"
#include "model/error.h"

namespace ats::db::mme {
namespace {

using exchange::parseInteger;
using exchange::parseNumber;
using exchange::trim;

/// cp1252's 0x80–0x9F; 0 where cp1252 defines nothing (0x81, 0x8D, 0x8F, 0x90, 0x9D).
constexpr std::array<char32_t, 32> kCp1252High = {
    0x20AC, 0,      0x201A, 0x0192, 0x201E, 0x2026, 0x2020, 0x2021, 0x02C6, 0x2030, 0x0160,
    0x2039, 0x0152, 0,      0x017D, 0,      0,      0x2018, 0x2019, 0x201C, 0x201D, 0x2022,
    0x2013, 0x2014, 0x02DC, 0x2122, 0x0161, 0x203A, 0x0153, 0,      0x017E, 0x0178};

void appendUtf8(std::string& out, char32_t c) {
  if (c < 0x80) {
    out += static_cast<char>(c);
  } else if (c < 0x800) {
    out += static_cast<char>(0xC0 | (c >> 6));
    out += static_cast<char>(0x80 | (c & 0x3F));
  } else {
    out += static_cast<char>(0xE0 | (c >> 12));
    out += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (c & 0x3F));
  }
}

std::string fromCp1252(std::string_view bytes) {
  std::string text;
  text.reserve(bytes.size() + bytes.size() / 8);
  for (const char byte : bytes) {
    const auto b = static_cast<unsigned char>(byte);
    const char32_t mapped = b >= 0x80 && b <= 0x9F ? kCp1252High[b - 0x80] : 0;
    appendUtf8(text, mapped != 0 ? mapped : b);
  }
  return text;
}

bool startsWith(std::string_view text, std::string_view prefix) {
  return text.substr(0, prefix.size()) == prefix;
}

bool equalsIgnoringCase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) {
    return false;
  }
  for (std::size_t i = 0; i < a.size(); ++i) {
    const auto lower = [](char c) { return c >= 'A' && c <= 'Z' ? static_cast<char>(c + 32) : c; };
    if (lower(a[i]) != lower(b[i])) {
      return false;
    }
  }
  return true;
}

/// A line quoted in a message, shortened when long.
std::string shown(std::string_view line) {
  constexpr std::size_t kShown = 60;
  return "'" + std::string(line.substr(0, kShown)) + (line.size() > kShown ? "…'" : "'");
}

std::string lineRange(std::size_t first, std::size_t last) {
  return first == last ? "line " + std::to_string(first)
                       : "lines " + std::to_string(first) + "–" + std::to_string(last);
}

bool isNoValue(std::string_view text) {
  return equalsIgnoringCase(text, kNoValue);
}

}  // namespace

std::string decodeText(std::string_view bytes, const std::string& file) {
  if (startsWith(bytes, "\xFF\xFE") || startsWith(bytes, "\xFE\xFF")) {
    throw InputError(file + ":1", "is UTF-16 text, which ISO-MME readers do not take",
                     "save the file as UTF-8 or as Windows-1252 (cp1252)");
  }
  if (startsWith(bytes, "\xEF\xBB\xBF")) {
    bytes.remove_prefix(3);
  }
  return exchange::isValidUtf8(bytes) ? std::string(bytes) : fromCp1252(bytes);
}

std::vector<std::string> splitLines(std::string_view text) {
  std::vector<std::string> lines;
  while (!text.empty()) {
    const std::size_t end = text.find('\n');
    std::string_view line = text.substr(0, end);
    if (!line.empty() && line.back() == '\r') {
      line.remove_suffix(1);
    }
    lines.emplace_back(line);
    text.remove_prefix(end == std::string_view::npos ? text.size() : end + 1);
  }
  return lines;
}

std::optional<Descriptor> parseDescriptor(std::string_view line, std::size_t lineNumber) {
  const std::size_t colon = line.find(':');
  if (colon == std::string_view::npos) {
    return std::nullopt;
  }
  Descriptor d;
  d.name = std::string(trim(line.substr(0, colon)));
  const std::string_view value = trim(line.substr(colon + 1));
  if (!value.empty() && !isNoValue(value)) {
    d.value = std::string(value);
  }
  d.line = lineNumber;
  return d;
}

std::string descriptorLine(std::string_view name, std::string_view value) {
  std::string line(name);
  if (line.size() < kNameWidth) {
    line.append(kNameWidth - line.size(), ' ');
  }
  line += ':';
  line += value.empty() ? std::string_view(kNoValue) : value;
  line += "\r\n";
  return line;
}

DescriptorBlock::DescriptorBlock(std::string file, std::vector<Descriptor> descriptors,
                                 std::size_t endLine)
    : file_(std::move(file)), descriptors_(std::move(descriptors)), endLine_(endLine) {}

std::string DescriptorBlock::where(std::size_t line) const {
  return file_ + ":" + std::to_string(line);
}

const Descriptor* DescriptorBlock::find(std::string_view name) const {
  for (const Descriptor& d : descriptors_) {
    if (equalsIgnoringCase(d.name, name)) {
      return &d;
    }
  }
  return nullptr;
}

std::optional<std::string> DescriptorBlock::text(std::string_view name) const {
  const Descriptor* d = find(name);
  return d != nullptr ? d->value : std::nullopt;
}

std::optional<double> DescriptorBlock::number(std::string_view name) const {
  const Descriptor* d = find(name);
  if (d == nullptr || !d->value) {
    return std::nullopt;
  }
  const std::optional<double> value = parseNumber(*d->value);
  if (!value) {
    throw InputError(where(d->line),
                     "'" + std::string(name) + "' is " + shown(*d->value) + ", not a number",
                     "write a number (e.g. 0.0001 or 1E-04) or NOVALUE");
  }
  return value;
}

std::optional<std::int64_t> DescriptorBlock::integer(std::string_view name) const {
  const Descriptor* d = find(name);
  if (d == nullptr || !d->value) {
    return std::nullopt;
  }
  const std::optional<std::int64_t> value = parseInteger(*d->value);
  if (!value) {
    throw InputError(where(d->line),
                     "'" + std::string(name) + "' is " + shown(*d->value) + ", not a whole number",
                     "write a whole number (e.g. 1250)");
  }
  return value;
}

double DescriptorBlock::requiredNumber(std::string_view name) const {
  const std::optional<double> value = number(name);
  if (!value) {
    missing(name);
  }
  return *value;
}

std::int64_t DescriptorBlock::requiredInteger(std::string_view name) const {
  const std::optional<std::int64_t> value = integer(name);
  if (!value) {
    missing(name);
  }
  return *value;
}

void DescriptorBlock::missing(std::string_view name) const {
  const Descriptor* d = find(name);
  if (d != nullptr) {
    throw InputError(where(d->line), "'" + std::string(name) + "' is NOVALUE or empty",
                     "the reader needs its value");
  }
  const std::string header =
      endLine_ > 1 ? "the header (" + lineRange(1, endLine_ - 1) + ")" : std::string("the file");
  throw InputError(where(endLine_), header + " has no '" + std::string(name) + "' descriptor",
                   "add a line \"" + std::string(name) + ":<value>\" to the header");
}

DescriptorBlock parseDescriptorFile(const std::string& file, std::string_view text) {
  const std::vector<std::string> lines = splitLines(text);
  std::vector<Descriptor> descriptors;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (trim(lines[i]).empty()) {
      continue;
    }
    std::optional<Descriptor> d = parseDescriptor(lines[i], i + 1);
    if (!d) {
      throw InputError(
          file + ":" + std::to_string(i + 1),
          shown(lines[i]) + " is not a descriptor line (name, ':', value)",
          "every line of this file is a descriptor such as \"Number of channels  :3\"");
    }
    descriptors.push_back(std::move(*d));
  }
  return DescriptorBlock(file, std::move(descriptors), lines.size() + 1);
}

ChannelFile parseChannelFile(const std::string& file, std::string_view text) {
  const std::vector<std::string> lines = splitLines(text);
  std::vector<Descriptor> descriptors;
  std::size_t i = 0;
  for (; i < lines.size(); ++i) {
    if (trim(lines[i]).empty()) {
      continue;
    }
    std::optional<Descriptor> d = parseDescriptor(lines[i], i + 1);
    if (!d) {
      break;
    }
    descriptors.push_back(std::move(*d));
  }
  ChannelFile channel{DescriptorBlock(file, std::move(descriptors), i + 1), {}};
  for (; i < lines.size(); ++i) {
    const std::string_view sample = trim(lines[i]);
    if (sample.empty()) {
      continue;
    }
    const std::optional<double> value =
        isNoValue(sample) ? std::numeric_limits<double>::quiet_NaN() : parseNumber(sample);
    if (!value) {
      throw InputError(file + ":" + std::to_string(i + 1),
                       "sample " + shown(sample) + " is not a number",
                       "each line after the header holds one sample: a number or NOVALUE");
    }
    channel.samples.push_back(*value);
  }
  const std::int64_t count = channel.header.requiredInteger("Number of samples");
  if (count < 0 || static_cast<std::size_t>(count) != channel.samples.size()) {
    throw InputError(channel.header.where(channel.header.find("Number of samples")->line),
                     "'Number of samples' is " + std::to_string(count) + " but " +
                         std::to_string(channel.samples.size()) + " samples follow the header",
                     "correct the count, or the samples (one per line after the header)");
  }
  return channel;
}

}  // namespace ats::db::mme
