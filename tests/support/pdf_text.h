#pragma once

// What a PDF says, read back with poppler's pdftotext and pdfinfo (poppler-utils, installed by
// scripts/setup): for tests of the printable report that check its content, not its bytes.

#include <cctype>
#include <cstdio>
#include <memory>
#include <string>

#include <gtest/gtest.h>

namespace ats::test {

/// What a shell command prints on stdout (a test failure if it does not exit 0).
inline std::string commandOutput(const std::string& command) {
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(::popen(command.c_str(), "r"), ::pclose);
  std::string out;
  if (!pipe) {
    ADD_FAILURE() << "cannot run " << command;
    return out;
  }
  char buffer[4096];
  for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, pipe.get())) > 0;)
    out.append(buffer, n);
  EXPECT_EQ(::pclose(pipe.release()), 0)
      << command << " failed: is poppler-utils installed (scripts/setup)?";
  return out;
}

/// `text` with every run of white space made one space (a wrapped table cell reads as its words).
inline std::string words(const std::string& text) {
  std::string out;
  for (const char c : text) {
    if (!std::isspace(static_cast<unsigned char>(c)))
      out += c;
    else if (!out.empty() && out.back() != ' ')
      out += ' ';
  }
  return out;
}

/// The text of the PDF at `path`, as words().
inline std::string pdfText(const std::string& path) {
  return words(commandOutput("pdftotext -enc UTF-8 '" + path + "' -"));
}

/// One line of pdfinfo's answer for the PDF at `path`, e.g. "Pages:" → "4"; empty if absent.
inline std::string pdfInfo(const std::string& path, const std::string& key) {
  const std::string info = "\n" + commandOutput("pdfinfo '" + path + "'");
  const auto at = info.find("\n" + key);
  if (at == std::string::npos)
    return {};
  const auto begin = info.find_first_not_of(' ', at + 1 + key.size());
  return info.substr(begin, info.find('\n', begin) - begin);
}

/// The bytes are one whole PDF: the header first and the end-of-file marker last.
inline ::testing::AssertionResult isWholePdf(const std::string& bytes) {
  if (bytes.rfind("%PDF-", 0) != 0)
    return ::testing::AssertionFailure() << "does not start with %PDF-: " << bytes.substr(0, 16);
  std::string tail = bytes;
  while (!tail.empty() && (tail.back() == '\n' || tail.back() == '\r'))
    tail.pop_back();
  if (tail.size() < 5 || tail.compare(tail.size() - 5, 5, "%%EOF") != 0)
    return ::testing::AssertionFailure() << "does not end with %%EOF";
  return ::testing::AssertionSuccess();
}

}  // namespace ats::test
