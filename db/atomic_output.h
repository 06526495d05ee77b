#pragma once

#include <fstream>
#include <string>
#include <string_view>

/// Export destinations written so that a reader never sees half of one: everything goes under a
/// temporary name beside the destination and is renamed into place by commit(); what was never
/// committed is removed. Failures are ats::Error naming the path and saying what to do.
namespace ats::db {

/// One file (a CSV).
class AtomicFile {
 public:
  /// Opens the temporary file; throws when the folder is missing or not writable.
  explicit AtomicFile(std::string path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  std::ostream& stream() { return out_; }
  /// Flushes and checks the stream (a full disk surfaces here), then renames over `path`.
  void commit();

 private:
  std::string path_;
  std::string temp_;
  std::ofstream out_;
  bool committed_ = false;
};

/// One folder of files (an ISO-MME test). The destination must not exist or be an empty folder,
/// so an export never mixes with the files of an older one.
class AtomicFolder {
 public:
  explicit AtomicFolder(std::string path);
  ~AtomicFolder();
  AtomicFolder(const AtomicFolder&) = delete;
  AtomicFolder& operator=(const AtomicFolder&) = delete;

  /// Writes `bytes` to `relative` (e.g. "Channel/ATS-000042.001"), creating subfolders.
  void write(const std::string& relative, std::string_view bytes);
  void commit();

 private:
  std::string path_;
  std::string temp_;
  bool committed_ = false;
};

/// Throws ats::Error saying so when the folder that would hold `path` does not exist.
void requireParentFolder(const std::string& path);

/// A file's whole content; throws ats::InputError naming `path` when it cannot be read.
std::string readWholeFile(const std::string& path);

}  // namespace ats::db
