#include "atomic_output.h"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "model/error.h"

namespace ats::db {
namespace {

namespace fs = std::filesystem;

/// `path` absolute, without a trailing separator ("out/" → "/work/out").
fs::path normalized(const std::string& path) {
  fs::path p = fs::absolute(path).lexically_normal();
  return p.has_filename() ? p : p.parent_path();
}

/// A name beside `path` that no other export (of this or another process) uses.
std::string temporaryBeside(const fs::path& path) {
  static std::atomic<unsigned> counter{0};
  return path.string() + "." + std::to_string(::getpid()) + "-" + std::to_string(counter++) +
         ".partial";
}

std::string reason(int error) {
  return error != 0 ? std::string(" (") + std::strerror(error) + ")" : std::string();
}

void requireParentOf(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_directory(path.parent_path(), ec)) {
    throw ats::Error("cannot write " + path.string() + ": the folder " +
                         path.parent_path().string() + " does not exist",
                     "create the folder or choose another path");
  }
}

[[noreturn]] void writeFailed(const std::string& path, int error) {
  throw ats::Error("writing " + path + " failed" + reason(error),
                   "check the free disk space and that the folder is writable, then export again");
}

void renameInto(const std::string& temp, const std::string& path) {
  std::error_code ec;
  fs::rename(temp, path, ec);
  if (ec) {
    throw ats::Error("cannot move the finished export to " + path + " (" + ec.message() + ")",
                     "check that the folder is writable and " + path + " is not in use");
  }
}

}  // namespace

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)) {
  const fs::path target = normalized(path_);
  requireParentOf(target);
  std::error_code ec;
  if (fs::is_directory(target, ec)) {
    throw ats::Error("cannot write " + path_ + ": it is a folder", "give the file's name");
  }
  temp_ = temporaryBeside(target);
  errno = 0;
  out_.open(temp_, std::ios::binary | std::ios::trunc);
  if (!out_) {
    throw ats::Error("cannot write " + path_ + reason(errno), "check that the folder is writable");
  }
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    out_.close();
    std::error_code ec;
    fs::remove(temp_, ec);
  }
}

void AtomicFile::commit() {
  errno = 0;
  if (!out_.flush()) {
    writeFailed(path_, errno);
  }
  out_.close();
  if (out_.fail()) {
    writeFailed(path_, errno);
  }
  renameInto(temp_, path_);
  committed_ = true;
}

AtomicFolder::AtomicFolder(std::string path) : path_(std::move(path)) {
  const fs::path target = normalized(path_);
  requireParentOf(target);
  std::error_code ec;
  if (fs::exists(target, ec) && !(fs::is_directory(target, ec) && fs::is_empty(target, ec))) {
    throw ats::Error("cannot export to " + path_ + ": it already exists",
                     "choose a new folder name, or delete the old export first");
  }
  temp_ = temporaryBeside(target);
  if (!fs::create_directory(temp_, ec)) {
    throw ats::Error("cannot create a folder beside " + path_ + " (" + ec.message() + ")",
                     "check that the folder is writable");
  }
  path_ = target.string();
}

AtomicFolder::~AtomicFolder() {
  if (!committed_) {
    std::error_code ec;
    fs::remove_all(temp_, ec);
  }
}

void AtomicFolder::write(const std::string& relative, std::string_view bytes) {
  const fs::path file = fs::path(temp_) / relative;
  std::error_code ec;
  fs::create_directories(file.parent_path(), ec);
  errno = 0;
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.flush();
  out.close();
  if (out.fail()) {
    writeFailed(path_ + "/" + relative, errno);
  }
}

void AtomicFolder::commit() {
  renameInto(temp_, path_);
  committed_ = true;
}

void requireParentFolder(const std::string& path) {
  requireParentOf(normalized(path));
}

std::string readWholeFile(const std::string& path) {
  errno = 0;
  std::ifstream in(path, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  if (!in) {
    throw ats::InputError(path, "cannot be read" + reason(errno),
                          "check the path and the file's permissions");
  }
  return bytes.str();
}

}  // namespace ats::db
