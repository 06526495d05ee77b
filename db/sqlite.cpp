#include "sqlite.h"

#include <sqlite3.h>

#include <utility>

namespace ats::db {
namespace {

constexpr int kBusyTimeoutMs = 5000;

Error::Kind kindOf(int code) {
  switch (code & 0xff) {
    case SQLITE_FULL:
      return Error::Kind::DiskFull;
    case SQLITE_CORRUPT:
    case SQLITE_NOTADB:
      return Error::Kind::Corrupt;
    case SQLITE_READONLY:
    case SQLITE_CANTOPEN:
    case SQLITE_PERM:
      return Error::Kind::ReadOnly;
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
      return Error::Kind::Busy;
    case SQLITE_CONSTRAINT:
      return Error::Kind::Constraint;
    default:
      return Error::Kind::Other;
  }
}

std::string hintFor(Error::Kind kind, const std::string& file) {
  switch (kind) {
    case Error::Kind::DiskFull:
      return "the disk holding " + file +
             " is full: free space (or save the run elsewhere) and try again";
    case Error::Kind::Corrupt:
      return file +
             " is damaged or not an ATS database: restore a backup (ats db backup makes "
             "one) or point --db / ATS_DB at another file";
    case Error::Kind::ReadOnly:
      return "check that " + file + " and its folder are writable by this user";
    case Error::Kind::Busy:
      return "another program holds " + file + " locked: close it and try again";
    default:
      return "";
  }
}

std::string composeMessage(const std::string& sql, const std::string& message,
                           const std::string& file) {
  std::string text = sql.empty() ? message : "SQLite: " + message;
  if (!file.empty())
    text += " (" + file + ")";
  if (!sql.empty())
    text += " in: " + sql.substr(0, 120);
  return text;
}

}  // namespace

Error::Error(Kind kind, std::string sql, std::string sqliteMessage, std::string file,
             std::string hint)
    : ats::Error(composeMessage(sql, sqliteMessage, file), std::move(hint)),
      kind_(kind),
      sql_(std::move(sql)),
      file_(std::move(file)) {}

// --- Connection ------------------------------------------------------------------------------

Connection::Connection(const std::string& path, bool readOnly) : path_(path) {
  const int flags = readOnly ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE;
  const int code = sqlite3_open_v2(path.c_str(), &db_, flags | SQLITE_OPEN_NOMUTEX, nullptr);
  if (code != SQLITE_OK) {
    const std::string message = db_ != nullptr ? sqlite3_errmsg(db_) : sqlite3_errstr(code);
    sqlite3_close(db_);
    db_ = nullptr;
    const Error::Kind kind = kindOf(code);
    throw Error(kind, "sqlite3_open_v2", message, path,
                readOnly ? "check that " + path + " exists and is readable" : hintFor(kind, path));
  }
  sqlite3_extended_result_codes(db_, 1);
  sqlite3_busy_timeout(db_, kBusyTimeoutMs);
}

Connection::~Connection() {
  sqlite3_close_v2(db_);
}

void Connection::fail(int code, const std::string& sql) const {
  const Error::Kind kind = kindOf(code);
  throw Error(kind, sql, sqlite3_errmsg(db_), path_, hintFor(kind, path_));
}

void Connection::execute(const std::string& sql) {
  char* message = nullptr;
  const int code = sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &message);
  sqlite3_free(message);
  if (code != SQLITE_OK)
    fail(code, sql);
}

std::string Connection::scalarText(const std::string& sql) {
  Statement statement(*this, sql);
  return statement.step() ? statement.text(0) : std::string();
}

std::int64_t Connection::scalarInteger(const std::string& sql) {
  Statement statement(*this, sql);
  return statement.step() ? statement.integer(0) : 0;
}

std::int64_t Connection::lastInsertId() const {
  return sqlite3_last_insert_rowid(db_);
}

int Connection::changes() const {
  return sqlite3_changes(db_);
}

// --- Statement -------------------------------------------------------------------------------

Statement::Statement(Connection& connection, const std::string& sql)
    : connection_(&connection), sql_(sql) {
  const int code = sqlite3_prepare_v2(connection.handle(), sql.c_str(),
                                      static_cast<int>(sql.size()), &statement_, nullptr);
  if (code != SQLITE_OK)
    connection.fail(code, sql);
}

Statement::Statement(Statement&& other) noexcept
    : connection_(other.connection_),
      statement_(std::exchange(other.statement_, nullptr)),
      sql_(std::move(other.sql_)) {}

Statement::~Statement() {
  sqlite3_finalize(statement_);
}

Statement& Statement::bind(int index, std::int64_t value) {
  const int code = sqlite3_bind_int64(statement_, index, value);
  if (code != SQLITE_OK)
    connection_->fail(code, sql_);
  return *this;
}

Statement& Statement::bind(int index, double value) {
  const int code = sqlite3_bind_double(statement_, index, value);
  if (code != SQLITE_OK)
    connection_->fail(code, sql_);
  return *this;
}

Statement& Statement::bind(int index, const std::string& value) {
  const int code = sqlite3_bind_text(statement_, index, value.data(),
                                     static_cast<int>(value.size()), SQLITE_TRANSIENT);
  if (code != SQLITE_OK)
    connection_->fail(code, sql_);
  return *this;
}

Statement& Statement::bindBlob(int index, const void* data, std::size_t bytes) {
  // A zero-length blob is still a blob, not NULL: give SQLite a valid pointer.
  static const char empty = 0;
  const int code =
      sqlite3_bind_blob64(statement_, index, bytes > 0 ? data : &empty, bytes, SQLITE_TRANSIENT);
  if (code != SQLITE_OK)
    connection_->fail(code, sql_);
  return *this;
}

Statement& Statement::bindNull(int index) {
  const int code = sqlite3_bind_null(statement_, index);
  if (code != SQLITE_OK)
    connection_->fail(code, sql_);
  return *this;
}

bool Statement::step() {
  const int code = sqlite3_step(statement_);
  if (code == SQLITE_ROW)
    return true;
  if (code == SQLITE_DONE)
    return false;
  connection_->fail(code, sql_);
}

void Statement::run() {
  while (step()) {
  }
}

void Statement::reset() {
  sqlite3_reset(statement_);
  sqlite3_clear_bindings(statement_);
}

bool Statement::isNull(int column) const {
  return sqlite3_column_type(statement_, column) == SQLITE_NULL;
}

std::int64_t Statement::integer(int column) const {
  return sqlite3_column_int64(statement_, column);
}

double Statement::real(int column) const {
  return sqlite3_column_double(statement_, column);
}

std::string Statement::text(int column) const {
  const auto* text = sqlite3_column_text(statement_, column);
  const int bytes = sqlite3_column_bytes(statement_, column);
  return text != nullptr
             ? std::string(reinterpret_cast<const char*>(text), static_cast<std::size_t>(bytes))
             : std::string();
}

std::vector<std::uint8_t> Statement::blob(int column) const {
  const auto* data = static_cast<const std::uint8_t*>(sqlite3_column_blob(statement_, column));
  const int bytes = sqlite3_column_bytes(statement_, column);
  return data != nullptr ? std::vector<std::uint8_t>(data, data + bytes)
                         : std::vector<std::uint8_t>();
}

// --- Transaction -----------------------------------------------------------------------------

Transaction::Transaction(Connection& connection) : connection_(connection) {
  connection_.execute("BEGIN IMMEDIATE");
}

Transaction::~Transaction() {
  if (!done_)
    sqlite3_exec(connection_.handle(), "ROLLBACK", nullptr, nullptr, nullptr);
}

void Transaction::commit() {
  connection_.execute("COMMIT");
  done_ = true;
}

}  // namespace ats::db
