#include "json_reader.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>

#include "error.h"

namespace ats {
namespace {

using nlohmann::json;

std::size_t editDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j)
    row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

// The shortest text that reads back as `value` (1e+06, 0.01, 1000000.5): a value just past a
// limit must not print as the limit itself.
std::string formatNumber(double value) {
  std::array<char, 32> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  return std::string(buffer.data(), result.ptr);
}

std::string rangeText(double min, double max, const char* unit) {
  const std::string suffix = (unit != nullptr && *unit != '\0') ? std::string(" ") + unit : "";
  return formatNumber(min) + " <= value <= " + formatNumber(max) + suffix;
}

std::string joinQuoted(const std::vector<std::string>& words) {
  std::string out;
  for (const auto& w : words)
    out += (out.empty() ? "\"" : ", \"") + w + "\"";
  return out;
}

}  // namespace

std::string closestMatch(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t bestDistance = 4;
  for (const auto& candidate : candidates) {
    const std::size_t d = editDistance(word, candidate);
    if (d < bestDistance) {
      bestDistance = d;
      best = candidate;
    }
  }
  return best;
}

JsonObjectReader::JsonObjectReader(const json& object, std::string path, std::string hint)
    : object_(object), path_(std::move(path)), hint_(std::move(hint)) {
  if (!object_.is_object()) {
    throw InputError(path_.empty() ? "(document)" : path_,
                     "expected an object, got " + object_.dump());
  }
}

std::string JsonObjectReader::pathOf(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

std::string JsonObjectReader::elementPath(const std::string& key, std::size_t index) const {
  return pathOf(key) + "[" + std::to_string(index) + "]";
}

bool JsonObjectReader::has(const std::string& key) const {
  known_.insert(key);
  return object_.contains(key) && !object_.at(key).is_null();
}

const json& JsonObjectReader::required(const std::string& key) const {
  if (!has(key))
    throw InputError(pathOf(key), "missing: this key is required");
  return object_.at(key);
}

double JsonObjectReader::number(const std::string& key, double min, double max,
                                const char* unit) const {
  const json& value = required(key);
  if (!value.is_number()) {
    throw InputError(pathOf(key),
                     "expected a number (" + rangeText(min, max, unit) + "), got " + value.dump());
  }
  const double x = value.get<double>();
  if (!(x >= min && x <= max)) {
    throw InputError(pathOf(key),
                     formatNumber(x) + " is out of range: allowed " + rangeText(min, max, unit));
  }
  return x;
}

double JsonObjectReader::number(const std::string& key, double min, double max, const char* unit,
                                double defaultValue) const {
  return has(key) ? number(key, min, max, unit) : defaultValue;
}

std::int64_t JsonObjectReader::integer(const std::string& key, std::int64_t min,
                                       std::int64_t max) const {
  const json& value = required(key);
  const std::string allowed = std::to_string(min) + " <= value <= " + std::to_string(max);
  const bool whole = value.is_number_integer() ||
                     (value.is_number() && std::trunc(value.get<double>()) == value.get<double>());
  if (!whole) {
    throw InputError(pathOf(key), "expected a whole number (" + allowed + "), got " + value.dump());
  }
  // Integers are compared as integers: a detour through double loses digits beyond 2^53 and
  // turns 2^63 into undefined behaviour.
  constexpr double kTwoTo63 = 9223372036854775808.0;
  bool fits = true;
  std::int64_t n = 0;
  if (value.is_number_unsigned()) {
    const std::uint64_t u = value.get<std::uint64_t>();
    fits = u <= static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
    if (fits) {
      n = static_cast<std::int64_t>(u);
    }
  } else if (value.is_number_integer()) {
    n = value.get<std::int64_t>();
  } else {
    const double x = value.get<double>();
    fits = x >= -kTwoTo63 && x < kTwoTo63;
    if (fits) {
      n = static_cast<std::int64_t>(x);
    }
  }
  if (!fits || n < min || n > max) {
    throw InputError(pathOf(key), value.dump() + " is out of range: allowed " + allowed);
  }
  return n;
}

std::int64_t JsonObjectReader::integer(const std::string& key, std::int64_t min, std::int64_t max,
                                       std::int64_t defaultValue) const {
  return has(key) ? integer(key, min, max) : defaultValue;
}

bool JsonObjectReader::boolean(const std::string& key) const {
  const json& value = required(key);
  if (!value.is_boolean()) {
    throw InputError(pathOf(key), "expected true or false, got " + value.dump());
  }
  return value.get<bool>();
}

bool JsonObjectReader::boolean(const std::string& key, bool defaultValue) const {
  return has(key) ? boolean(key) : defaultValue;
}

std::string JsonObjectReader::text(const std::string& key) const {
  const json& value = required(key);
  if (!value.is_string()) {
    throw InputError(pathOf(key), "expected a string, got " + value.dump());
  }
  return value.get<std::string>();
}

std::string JsonObjectReader::text(const std::string& key, const std::string& defaultValue) const {
  return has(key) ? text(key) : defaultValue;
}

std::size_t JsonObjectReader::choice(const std::string& key,
                                     const std::vector<std::string>& allowed) const {
  const json& value = required(key);
  const std::string word = value.is_string() ? value.get<std::string>() : value.dump();
  const auto it = std::find(allowed.begin(), allowed.end(), word);
  if (!value.is_string() || it == allowed.end()) {
    const std::string near = closestMatch(word, allowed);
    throw InputError(pathOf(key),
                     "\"" + word + "\" is not allowed: use one of " + joinQuoted(allowed),
                     near.empty() ? std::string{} : "did you mean \"" + near + "\"?");
  }
  return static_cast<std::size_t>(it - allowed.begin());
}

std::size_t JsonObjectReader::choice(const std::string& key,
                                     const std::vector<std::string>& allowed,
                                     std::size_t defaultIndex) const {
  return has(key) ? choice(key, allowed) : defaultIndex;
}

JsonObjectReader JsonObjectReader::object(const std::string& key) const {
  return JsonObjectReader(required(key), pathOf(key), hint_);
}

const json& JsonObjectReader::array(const std::string& key, bool allowEmpty) const {
  const json& value = required(key);
  if (!value.is_array())
    throw InputError(pathOf(key), "expected an array, got " + value.dump());
  if (!allowEmpty && value.empty())
    throw InputError(pathOf(key), "must not be empty");
  return value;
}

const json& JsonObjectReader::raw(const std::string& key) const {
  return required(key);
}

void JsonObjectReader::finish() const {
  std::vector<std::string> known(known_.begin(), known_.end());
  for (const auto& [name, value] : object_.items()) {
    if (known_.count(name) != 0)
      continue;
    const std::string near = closestMatch(name, known);
    throw InputError(pathOf(name), "unknown key",
                     near.empty() ? hint_ : "did you mean '" + pathOf(near) + "'?");
  }
}

nlohmann::json readJsonFile(const std::string& path, const std::string& what,
                            const std::string& hint) {
  std::ifstream in(path);
  if (!in)
    throw InputError(path, "cannot open the " + what, hint);
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(path, std::string("is not valid JSON: ") + e.what());
  }
}

}  // namespace ats
