#include "exchange_common.h"

#include <algorithm>
#include <charconv>
#include <cmath>

#include "model/error.h"

namespace ats::db::exchange {
namespace {

std::string toText(const char* first, const char* last) {
  std::string text(first, last);
  std::replace(text.begin(), text.end(), 'e', 'E');
  return text;
}

bool isContinuation(unsigned char byte) {
  return (byte & 0xC0) == 0x80;
}

/// The length of the valid UTF-8 sequence starting at `at` (RFC 3629: no overlong forms, no
/// surrogates, nothing above U+10FFFF), 0 if the bytes there are not one.
std::size_t utf8Length(std::string_view s, std::size_t at) {
  const auto byte = [&](std::size_t k) {
    return at + k < s.size() ? static_cast<unsigned char>(s[at + k]) : 0;
  };
  const unsigned char b0 = byte(0);
  if (b0 < 0x80) {
    return 1;
  }
  unsigned char low = 0x80;
  unsigned char high = 0xBF;
  std::size_t length = 0;
  if (b0 >= 0xC2 && b0 <= 0xDF) {
    length = 2;
  } else if (b0 >= 0xE0 && b0 <= 0xEF) {
    length = 3;
    low = b0 == 0xE0 ? 0xA0 : 0x80;
    high = b0 == 0xED ? 0x9F : 0xBF;
  } else if (b0 >= 0xF0 && b0 <= 0xF4) {
    length = 4;
    low = b0 == 0xF0 ? 0x90 : 0x80;
    high = b0 == 0xF4 ? 0x8F : 0xBF;
  } else {
    return 0;
  }
  if (byte(1) < low || byte(1) > high) {
    return 0;
  }
  for (std::size_t k = 2; k < length; ++k) {
    if (!isContinuation(byte(k))) {
      return 0;
    }
  }
  return length;
}

/// A C0 or C1 control character (U+0000–U+001F, U+007F, U+0080–U+009F) at `at`.
bool isControl(std::string_view s, std::size_t at, std::size_t length) {
  const auto b0 = static_cast<unsigned char>(s[at]);
  if (length == 1) {
    return b0 < 0x20 || b0 == 0x7F;
  }
  return length == 2 && b0 == 0xC2 && static_cast<unsigned char>(s[at + 1]) < 0xA0;
}

std::string_view withoutPlus(std::string_view text) {
  if (text.size() > 1 && text[0] == '+' && text[1] != '-' && text[1] != '+') {
    text.remove_prefix(1);
  }
  return text;
}

const nlohmann::json* member(const nlohmann::json& setup, const char* object, const char* key) {
  if (!setup.is_object() || !setup.contains(object) || !setup[object].is_object() ||
      !setup[object].contains(key)) {
    return nullptr;
  }
  return &setup[object][key];
}

std::optional<double> numberAt(const nlohmann::json& setup, const char* object, const char* key) {
  const nlohmann::json* value = member(setup, object, key);
  if (value == nullptr || !value->is_number()) {
    return std::nullopt;
  }
  return value->get<double>();
}

std::string textAt(const nlohmann::json& setup, const char* object, const char* key) {
  const nlohmann::json* value = member(setup, object, key);
  return value != nullptr && value->is_string() ? value->get<std::string>() : std::string();
}

}  // namespace

std::string formatShortest(double value) {
  value = value == 0 ? 0 : value;  // no "-0"
  char buffer[64];
  const auto r = std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::general);
  return toText(buffer, r.ptr);
}

std::string formatRounded(double value, int decimals) {
  char buffer[400];
  const auto r =
      std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::fixed, decimals);
  std::string text(buffer, r.ptr);
  if (text.find('.') != std::string::npos) {
    text.erase(text.find_last_not_of('0') + 1);
    if (text.back() == '.') {
      text.pop_back();
    }
  }
  return text == "-0" ? "0" : text;
}

std::string formatScientific(double value) {
  value = value == 0 ? 0 : value;  // no "-0.000000000E+00"
  char buffer[64];
  const auto r =
      std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::scientific, 9);
  return toText(buffer, r.ptr);
}

std::optional<double> parseNumber(std::string_view text) {
  text = withoutPlus(trim(text));
  double value = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || r.ec != std::errc() || r.ptr != text.data() + text.size()) {
    return std::nullopt;
  }
  return value;
}

std::optional<std::int64_t> parseInteger(std::string_view text) {
  text = withoutPlus(trim(text));
  std::int64_t value = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || r.ec != std::errc() || r.ptr != text.data() + text.size()) {
    return std::nullopt;
  }
  return value;
}

std::string_view trim(std::string_view text) {
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos) {
    return {};
  }
  const auto last = text.find_last_not_of(" \t\r\n");
  return text.substr(first, last - first + 1);
}

bool isValidUtf8(std::string_view bytes) {
  for (std::size_t at = 0; at < bytes.size();) {
    const std::size_t length = utf8Length(bytes, at);
    if (length == 0) {
      return false;
    }
    at += length;
  }
  return true;
}

std::string singleLine(std::string_view text) {
  std::string line;
  line.reserve(text.size());
  for (std::size_t at = 0; at < text.size();) {
    const std::size_t length = utf8Length(text, at);
    if (length == 0) {
      line += "\xEF\xBF\xBD";  // U+FFFD REPLACEMENT CHARACTER
      ++at;
      continue;
    }
    if (isControl(text, at, length)) {
      line += ' ';
    } else {
      line.append(text.substr(at, length));
    }
    at += length;
  }
  return std::string(trim(line));
}

SetupFields setupFields(const nlohmann::json& setup) {
  SetupFields f;
  f.bag = textAt(setup, "bag", "id");
  f.target = textAt(setup, "target", "name");
  f.targetMassKg = numberAt(setup, "target", "mass_kg");
  f.standoffM = numberAt(setup, "target", "standoff_m");
  f.reservoirPressureGaugePa = numberAt(setup, "reservoir", "pressure_gauge_Pa");
  f.orificeDiameterM = numberAt(setup, "reservoir", "orifice_diameter_m");
  return f;
}

void checkExportable(const RunRecord& run, const std::string& path) {
  const double rate = run.header.sampleRateHz;
  if (!(rate > 0) || !std::isfinite(rate)) {
    throw ats::Error("cannot export run " + std::to_string(run.id) + " to " + path +
                         ": its sample rate is " + formatShortest(rate) +
                         " Hz, so its samples have no times",
                     "only a run that acquired data can be exported");
  }
  for (const ChannelRecord& c : run.channels) {
    if (c.size() != run.scanCount()) {
      throw ats::Error("cannot export run " + std::to_string(run.id) + " to " + path +
                           ": channel " + c.name + " has " + std::to_string(c.size()) +
                           " samples but " + run.channels.front().name + " has " +
                           std::to_string(run.scanCount()),
                       "export the run once it is finalized (every channel complete)");
    }
  }
}

}  // namespace ats::db::exchange
