#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

/// ISO-MME text files (STANDARDS.md §3.2): their encodings, their lines and their descriptor
/// lines `{name:<28}:{value}`, written and read.
namespace ats::db::mme {

inline constexpr std::size_t kNameWidth = 28;
inline constexpr const char* kNoValue = "NOVALUE";

/// A text file's bytes as UTF-8: as they are (a BOM removed) when they are valid UTF-8, else
/// read as cp1252, whose 0x80–0x9F are printable characters (0x85 is "…", not the NEL line
/// break Latin-1 would make of it); the five bytes cp1252 leaves undefined read as Latin-1.
/// Throws ats::InputError naming `file` for UTF-16, which neither covers.
std::string decodeText(std::string_view bytes, const std::string& file);

/// Lines split at '\n' only (never at U+0085 or U+2028), each without a trailing '\r'. A final
/// line break does not start another line.
std::vector<std::string> splitLines(std::string_view text);

/// One descriptor line, e.g. "Time of first sample        :-0.05".
struct Descriptor {
  std::string name;                  ///< trimmed
  std::optional<std::string> value;  ///< trimmed; none for NOVALUE or an empty value
  std::size_t line = 0;              ///< 1-based line in its file
};

/// Splits at the first colon (values hold colons: "10:32:45"); none for a line without one.
std::optional<Descriptor> parseDescriptor(std::string_view line, std::size_t lineNumber);
/// `name` padded to 28 columns, ':', the value (NOVALUE when empty), CR/LF.
std::string descriptorLine(std::string_view name, std::string_view value);

/// The descriptors of one file, in order, looked up by name without regard to ASCII case (writers
/// differ: "Time of First Sample"). Lookups that fail throw ats::InputError with the field
/// "<file>:<line>".
class DescriptorBlock {
 public:
  DescriptorBlock(std::string file, std::vector<Descriptor> descriptors, std::size_t endLine);

  const std::string& file() const { return file_; }
  const std::vector<Descriptor>& descriptors() const { return descriptors_; }
  /// "<file>:<line>", the field of an InputError.
  std::string where(std::size_t line) const;

  /// The first descriptor of that name, nullptr if there is none.
  const Descriptor* find(std::string_view name) const;
  /// Its value; none when it is missing or NOVALUE.
  std::optional<std::string> text(std::string_view name) const;
  /// Its value as a number; none when missing or NOVALUE; throws when it is something else.
  std::optional<double> number(std::string_view name) const;
  std::optional<std::int64_t> integer(std::string_view name) const;
  /// As number()/integer(), but a missing value throws, naming the end of the descriptor block.
  double requiredNumber(std::string_view name) const;
  std::int64_t requiredInteger(std::string_view name) const;

 private:
  [[noreturn]] void missing(std::string_view name) const;

  std::string file_;
  std::vector<Descriptor> descriptors_;
  std::size_t endLine_;
};

/// A file that is only descriptor lines (the .mme test file, the .chn channel list); blank lines
/// are skipped, any other line without a colon throws.
DescriptorBlock parseDescriptorFile(const std::string& file, std::string_view text);

/// A channel file: its descriptor block, then one sample per line (NOVALUE → NaN).
struct ChannelFile {
  DescriptorBlock header;
  std::vector<double> samples;
};

/// The header is the lines from the top that contain a colon; the samples are the lines after
/// it, blank lines skipped. A sample that is not a number or NOVALUE, or a count that differs
/// from `Number of samples` (required), throws naming the line.
ChannelFile parseChannelFile(const std::string& file, std::string_view text);

}  // namespace ats::db::mme
