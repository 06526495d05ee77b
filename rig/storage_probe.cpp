#include <sys/statvfs.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <system_error>

#include "db/database.h"
#include "db/sqlite.h"
#include "rig/checklist.h"

namespace ats::rig {
namespace {

namespace fs = std::filesystem;

std::string withHint(const ats::Error& e) {
  return e.hint().empty() ? std::string(e.what()) : std::string(e.what()) + ": " + e.hint();
}

/// Free bytes on the file system of `folder`; false (with the problem) if it cannot be read.
bool readFreeSpace(const fs::path& folder, StorageStatus& status) {
  struct statvfs fileSystem {};
  if (::statvfs(folder.c_str(), &fileSystem) != 0) {
    status.problem = "the free space of " + folder.string() +
                     " cannot be read (statvfs: " + std::strerror(errno) +
                     "): check the disk, or point --db / ATS_DB elsewhere";
    return false;
  }
  status.freeBytes = static_cast<std::uint64_t>(fileSystem.f_bavail) *
                     static_cast<std::uint64_t>(fileSystem.f_frsize);
  return true;
}

/// Whether a shot could be stored: not fallen back to read-only, and the write lock can be
/// taken (nothing is written).
void checkWritable(db::Database& database, StorageStatus& status) {
  if (database.readOnly()) {
    status.problem = database.path() + " failed its consistency check (" +
                     database.report().quickCheckMessage +
                     ") and can only be read: restore a backup, or point --db / ATS_DB at "
                     "another database";
    return;
  }
  try {
    database.connection().execute("BEGIN IMMEDIATE; ROLLBACK;");
  } catch (const ats::Error& e) {
    status.problem = "the database cannot be written: " + withHint(e);
  }
}

fs::path folderOf(const std::string& databasePath) {
  const fs::path folder = fs::path(databasePath).parent_path();
  return folder.empty() ? fs::path(".") : folder;
}

}  // namespace

StorageStatus probeStorage(const std::string& databasePath) {
  StorageStatus status;
  const fs::path folder = folderOf(databasePath);
  std::error_code error;
  if (!fs::is_directory(folder, error)) {
    // As the CLI would: the database's folder is made on first use.
    fs::create_directories(folder, error);
    if (error || !fs::is_directory(folder)) {
      status.problem = "the database's folder " + folder.string() + " does not exist and cannot " +
                       "be created (" + (error ? error.message() : "not a directory") +
                       "): create it, or point --db / ATS_DB at a writable place";
      return status;
    }
  }
  if (!readFreeSpace(folder, status))
    return status;
  try {
    db::Database database = db::Database::open(databasePath, db::OpenMode::ReadWrite);
    checkWritable(database, status);
  } catch (const ats::Error& e) {
    status.problem = "the database cannot be written: " + withHint(e);
  }
  return status;
}

StorageStatus probeStorage(db::Database& database) {
  StorageStatus status;
  if (readFreeSpace(folderOf(database.path()), status))
    checkWritable(database, status);
  return status;
}

}  // namespace ats::rig
