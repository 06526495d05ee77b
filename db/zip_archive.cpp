#include "zip_archive.h"

#include <zip.h>

#include <algorithm>

#include "atomic_output.h"
#include "model/error.h"

namespace ats::db {
namespace {

/// Larger entries are refused rather than allocated: an ISO-MME channel file of a shot is MBs.
constexpr zip_uint64_t kMaxEntryBytes = zip_uint64_t{1} << 30;

std::string openError(int code) {
  zip_error_t error;
  zip_error_init_with_code(&error, code);
  std::string message = zip_error_strerror(&error);
  zip_error_fini(&error);
  return message;
}

}  // namespace

void ZipDiscard::operator()(zip* archive) const {
  zip_discard(archive);
}

ZipReader::ZipReader(std::string path) : path_(std::move(path)) {
  int code = 0;
  archive_.reset(zip_open(path_.c_str(), ZIP_RDONLY, &code));
  if (!archive_) {
    throw InputError(path_, "is not a zip archive that can be read (" + openError(code) + ")",
                     "give an ISO-MME test folder, or a .zip of one");
  }
  const zip_int64_t count = zip_get_num_entries(archive_.get(), 0);
  for (zip_int64_t i = 0; i < count; ++i) {
    const char* name = zip_get_name(archive_.get(), static_cast<zip_uint64_t>(i), 0);
    if (name != nullptr && *name != '\0' && std::string(name).back() != '/') {
      names_.emplace_back(name);
      indexes_.emplace_back(name, static_cast<zip_uint64_t>(i));
    }
  }
}

std::string ZipReader::read(const std::string& name) const {
  const std::string where = path_ + "/" + name;
  const auto entry = std::find_if(indexes_.begin(), indexes_.end(),
                                  [&](const auto& e) { return e.first == name; });
  zip_stat_t stat;
  zip_stat_init(&stat);
  if (entry == indexes_.end() || zip_stat_index(archive_.get(), entry->second, 0, &stat) < 0 ||
      !(stat.valid & ZIP_STAT_SIZE) || stat.size > kMaxEntryBytes) {
    throw InputError(where, "cannot be read from the archive (missing, or larger than 1 GiB)",
                     "check the archive with an unzip tool");
  }
  std::unique_ptr<zip_file_t, int (*)(zip_file_t*)> file(
      zip_fopen_index(archive_.get(), entry->second, 0), zip_fclose);
  std::string bytes(stat.size, '\0');
  zip_uint64_t done = 0;
  while (file && done < stat.size) {
    const zip_int64_t n = zip_fread(file.get(), bytes.data() + done, stat.size - done);
    if (n <= 0) {
      break;
    }
    done += static_cast<zip_uint64_t>(n);
  }
  if (!file || done != stat.size) {
    throw InputError(
        where,
        std::string("cannot be read from the archive (") + zip_strerror(archive_.get()) + ")",
        "check the archive with an unzip tool");
  }
  return bytes;
}

ZipWriter::ZipWriter(std::string path) : path_(std::move(path)) {
  requireParentFolder(path_);
  int code = 0;
  archive_.reset(zip_open(path_.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &code));
  if (!archive_) {
    throw ats::Error("cannot write " + path_ + " (" + openError(code) + ")",
                     "check that the folder is writable");
  }
}

void ZipWriter::add(const std::string& name, std::string bytes, std::time_t modified) {
  const std::string& data = contents_.emplace_back(std::move(bytes));
  zip_source_t* source = zip_source_buffer(archive_.get(), data.data(), data.size(), 0);
  if (source == nullptr) {
    fail("cannot add " + name);
  }
  const zip_int64_t index =
      zip_file_add(archive_.get(), name.c_str(), source, ZIP_FL_ENC_UTF_8 | ZIP_FL_OVERWRITE);
  if (index < 0) {
    zip_source_free(source);
    fail("cannot add " + name);
  }
  if (zip_file_set_mtime(archive_.get(), static_cast<zip_uint64_t>(index), modified, 0) < 0) {
    fail("cannot set the time of " + name);
  }
}

void ZipWriter::commit() {
  if (zip_close(archive_.get()) < 0) {
    fail("writing failed");
  }
  archive_.release();
}

void ZipWriter::fail(const std::string& what) const {
  throw ats::Error(path_ + ": " + what + " (" + zip_strerror(archive_.get()) + ")",
                   "check the free disk space and that the folder is writable, then export again");
}

}  // namespace ats::db
