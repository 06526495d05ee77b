#include "database.h"

#include <fcntl.h>
#include <sqlite3.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "model/log.h"
#include "schema.h"

namespace ats::db {
namespace {

namespace fs = std::filesystem;

constexpr mode_t kFileMode = 0660;  // owner and group (the lab's group), nobody else

/// Start time of process `pid` in clock ticks since boot (field 22 of /proc/<pid>/stat), or -1.
std::int64_t startTicksOf(std::int64_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto close = text.rfind(')');  // the command name may contain spaces and parentheses
  if (close == std::string::npos)
    return -1;
  std::istringstream fields(text.substr(close + 2));
  std::string field;
  for (int i = 3; i <= 22 && fields >> field; ++i) {
    if (i == 22)
      return std::stoll(field);
  }
  return -1;
}

/// Creates `path` (and its folder) with owner/group permissions if it does not exist yet, so that
/// SQLite — which gives its -wal and -shm files the database file's mode — never creates a
/// world-readable record.
void createPrivately(const std::string& path) {
  const fs::path folder = fs::path(path).parent_path();
  std::error_code ignored;
  if (!folder.empty())
    fs::create_directories(folder, ignored);
  const int fd = ::open(path.c_str(), O_CREAT | O_EXCL | O_WRONLY | O_CLOEXEC, kFileMode);
  if (fd < 0)
    return;                 // exists already (or cannot be made: opening will say why)
  ::fchmod(fd, kFileMode);  // the umask may have taken the group bits
  ::close(fd);
}

void markInterrupted(Connection& connection, OpenReport& report) {
  Statement acquiring(connection,
                      "SELECT id, writer_pid, writer_started FROM runs WHERE status = 'acquiring'");
  std::vector<std::int64_t> orphans;
  while (acquiring.step()) {
    const WriterIdentity writer{acquiring.integer(1), acquiring.integer(2)};
    if (!writer.alive())
      orphans.push_back(acquiring.integer(0));
  }
  for (const std::int64_t run : orphans) {
    Transaction transaction(connection);
    Statement(connection, "UPDATE runs SET status = 'interrupted' WHERE id = ?").bind(1, run).run();
    Statement(connection,
              "INSERT INTO events (run_id, utc, scan, kind, message) VALUES (?, "
              "strftime('%Y-%m-%dT%H:%M:%fZ', 'now'), -1, 'interrupted', ?)")
        .bind(1, run)
        .bind(2,
              "the program writing this run ended before finishing it; every journaled "
              "scan is kept")
        .run();
    transaction.commit();
    log::get("db")->warn(
        "{}: run {} was left acquiring by a program that has ended; it is "
        "marked interrupted with its journaled scans kept",
        connection.path(), run);
  }
  report.interruptedRuns = static_cast<int>(orphans.size());
}

// An SQLite file with the schema of ATS Control; anything else is refused before it is touched.
void requireDatabase(Connection& connection) {
  try {
    connection.scalarInteger("PRAGMA schema_version");
  } catch (const Error&) {
    throw Error(Error::Kind::Corrupt, "PRAGMA schema_version",
                "not an SQLite database, or damaged beyond reading", connection.path(),
                "point --db or ATS_DB at an ATS Control database, or restore a backup");
  }
}

}  // namespace

WriterIdentity WriterIdentity::self() {
  return {static_cast<std::int64_t>(::getpid()), startTicksOf(::getpid())};
}

bool WriterIdentity::alive() const {
  return pid > 0 && startTicksOf(pid) == startTicks;
}

Database::Database(std::string path, std::unique_ptr<Connection> connection, bool readOnly)
    : path_(std::move(path)), connection_(std::move(connection)), readOnly_(readOnly) {}

Database Database::open(const std::string& path, OpenMode mode) {
  if (mode == OpenMode::Writer)
    return openWriter(path);
  bool readOnly = mode == OpenMode::ReadOnly;
  if (!readOnly)
    createPrivately(path);
  auto connection = std::make_unique<Connection>(path, readOnly);
  requireDatabase(*connection);
  OpenReport report;
  report.quickCheckMessage = connection->scalarText("PRAGMA quick_check");
  report.quickCheckPassed = report.quickCheckMessage == "ok";
  if (!report.quickCheckPassed && !readOnly) {
    log::get("db")->error(
        "{} failed its consistency check ({}); opened read-only: export what "
        "you need, then restore a backup",
        path, report.quickCheckMessage);
    connection = std::make_unique<Connection>(path, true);
    readOnly = true;
    report.fellBackToReadOnly = true;
  }
  connection->execute("PRAGMA foreign_keys = ON");
  report.schemaVersionBefore = schemaVersion(*connection);
  if (!readOnly) {
    connection->execute("PRAGMA journal_mode = WAL");
    connection->execute("PRAGMA synchronous = NORMAL");
    migrate(*connection, kSchemaVersion);
    markInterrupted(*connection, report);
  } else if (report.schemaVersionBefore == 0) {
    throw Error(Error::Kind::NotFound, "PRAGMA user_version", "no ATS Control schema", path,
                "this file holds no runs; check --db / ATS_DB");
  }
  report.schemaVersion = schemaVersion(*connection);
  Database database(path, std::move(connection), readOnly);
  database.report_ = report;
  return database;
}

Database Database::openWriter(const std::string& path) {
  if (!fs::exists(path)) {  // never create one here: the file is the one the shot began in
    throw Error(Error::Kind::NotFound, "", "the database file is gone", path,
                "the shot's data are kept in memory; save the run elsewhere");
  }
  auto connection = std::make_unique<Connection>(path, false);
  requireDatabase(*connection);
  if (schemaVersion(*connection) == 0) {
    throw Error(Error::Kind::NotFound, "PRAGMA user_version", "no ATS Control schema", path,
                "the journal writes only into a database a shot has begun in");
  }
  connection->execute("PRAGMA foreign_keys = ON");
  connection->execute("PRAGMA synchronous = NORMAL");
  Database database(path, std::move(connection), false);
  database.report_.schemaVersion = database.report_.schemaVersionBefore =
      schemaVersion(database.connection());
  return database;
}

std::string Database::defaultPath() {
  if (const char* explicitPath = std::getenv("ATS_DB"); explicitPath && *explicitPath) {
    return explicitPath;
  }
  if (const char* data = std::getenv("XDG_DATA_HOME"); data && *data) {
    return (fs::path(data) / "ats" / "runs.sqlite").string();
  }
  const char* home = std::getenv("HOME");
  return (fs::path(home != nullptr ? home : ".") / ".local" / "share" / "ats" / "runs.sqlite")
      .string();
}

void Database::backupTo(const std::string& destination) {
  if (fs::exists(destination)) {
    throw Error(Error::Kind::Other, "backup", "the destination exists", destination,
                "choose a new file name; a backup never overwrites");
  }
  createPrivately(destination);
  Connection target(destination, false);
  sqlite3_backup* backup =
      sqlite3_backup_init(target.handle(), "main", connection_->handle(), "main");
  if (backup == nullptr)
    target.fail(sqlite3_errcode(target.handle()), "sqlite3_backup_init");
  const int stepped = sqlite3_backup_step(backup, -1);
  const int finished = sqlite3_backup_finish(backup);
  if (stepped != SQLITE_DONE || finished != SQLITE_OK) {
    std::error_code ignored;
    fs::remove(destination, ignored);  // no half copy to be taken for a backup later
    target.fail(stepped != SQLITE_DONE ? stepped : finished, "sqlite3_backup_step");
  }
}

std::string Database::integrityCheck() {
  Statement check(*connection_, "PRAGMA integrity_check");
  std::string result;
  while (check.step())
    result += (result.empty() ? "" : "\n") + check.text(0);
  return result;
}

}  // namespace ats::db
