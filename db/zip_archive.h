#pragma once

#include <ctime>
#include <deque>
#include <memory>
#include <string>
#include <utility>
#include <vector>

struct zip;  // libzip's zip_t

/// .zip archives through libzip, the handle in RAII; libzip's failures become ats::Error (writing)
/// or ats::InputError (reading) naming the archive and the entry.
namespace ats::db {

struct ZipDiscard {
  void operator()(zip* archive) const;
};

/// An archive read: its files and their bytes.
class ZipReader {
 public:
  /// Throws ats::InputError naming `path` when it is not a zip archive libzip can read.
  explicit ZipReader(std::string path);

  /// The files (folder entries left out), in archive order, as UTF-8 names.
  const std::vector<std::string>& names() const { return names_; }
  /// The bytes of one of names().
  std::string read(const std::string& name) const;

 private:
  std::string path_;
  std::unique_ptr<zip, ZipDiscard> archive_;
  std::vector<std::string> names_;
  std::vector<std::pair<std::string, unsigned long long>> indexes_;
};

/// An archive written from memory: nothing exists at `path` until commit(), which libzip does by
/// writing a temporary file beside it and renaming it over `path`. Discarded if not committed.
class ZipWriter {
 public:
  /// Throws ats::Error when the folder for `path` does not exist.
  explicit ZipWriter(std::string path);

  /// Adds a deflated file; `modified` becomes its (DOS, local-time) timestamp.
  void add(const std::string& name, std::string bytes, std::time_t modified);
  void commit();

 private:
  [[noreturn]] void fail(const std::string& what) const;

  std::string path_;
  std::unique_ptr<zip, ZipDiscard> archive_;
  std::deque<std::string> contents_;  ///< read by libzip only in commit()
};

}  // namespace ats::db
