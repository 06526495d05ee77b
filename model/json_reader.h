#pragma once

#include <cstdint>
#include <initializer_list>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace ats {

/// The word among `candidates` closest to `word` (edit distance ≤ 3), or "" if none is close:
/// the "did you mean" of messages about unknown keys and values.
std::string closestMatch(const std::string& word, const std::vector<std::string>& candidates);

/// The JSON document in the file at `path`. Throws ats::InputError on `path`: "cannot open the
/// <what>" with `hint`, or "is not valid JSON: …" with the parser's position.
nlohmann::json readJsonFile(const std::string& path, const std::string& what = "file",
                            const std::string& hint = "check the path and its permissions");

/// Reads one JSON object of a configuration file, key by key, with validation that names the key
/// by its full path (e.g. `channels[2].range`) and says what is allowed. Every read marks the key
/// as known; `finish()` then rejects any key that was never read (a typo must not be silently
/// ignored), suggesting the closest known key. Throws ats::InputError.
class JsonObjectReader {
 public:
  /// `path` is the object's own path ("" for the document root); `hint` ends messages about
  /// unknown keys (e.g. "see docs/rig-file.md").
  JsonObjectReader(const nlohmann::json& object, std::string path, std::string hint = {});

  bool has(const std::string& key) const;

  /// A number in [min, max] (`unit` for the message). Required unless a default is given.
  double number(const std::string& key, double min, double max, const char* unit) const;
  double number(const std::string& key, double min, double max, const char* unit,
                double defaultValue) const;
  /// A whole number in [min, max].
  std::int64_t integer(const std::string& key, std::int64_t min, std::int64_t max) const;
  std::int64_t integer(const std::string& key, std::int64_t min, std::int64_t max,
                       std::int64_t defaultValue) const;
  bool boolean(const std::string& key) const;
  bool boolean(const std::string& key, bool defaultValue) const;
  std::string text(const std::string& key) const;
  std::string text(const std::string& key, const std::string& defaultValue) const;
  /// One of `allowed`; returns its index.
  std::size_t choice(const std::string& key, const std::vector<std::string>& allowed) const;
  std::size_t choice(const std::string& key, const std::vector<std::string>& allowed,
                     std::size_t defaultIndex) const;
  /// A nested object (required); read it with its own reader.
  JsonObjectReader object(const std::string& key) const;
  /// An array (required, non-empty unless `allowEmpty`).
  const nlohmann::json& array(const std::string& key, bool allowEmpty = false) const;
  /// A value of any type, taken as it is (for sections another module validates).
  const nlohmann::json& raw(const std::string& key) const;

  /// The full path of a key of this object, for messages: `path.key`.
  std::string pathOf(const std::string& key) const;
  /// The path of element `index` of an array key: `path.key[index]`.
  std::string elementPath(const std::string& key, std::size_t index) const;

  /// Rejects every key not read so far.
  void finish() const;

 private:
  const nlohmann::json& required(const std::string& key) const;

  const nlohmann::json& object_;
  std::string path_;
  std::string hint_;
  mutable std::set<std::string> known_;
};

}  // namespace ats
