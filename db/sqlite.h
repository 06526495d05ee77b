#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "model/error.h"

struct sqlite3;
struct sqlite3_stmt;

/// SQLite in RAII: a connection, prepared statements with bound parameters (all SQL of the
/// project goes through bound parameters, never string concatenation of values), transactions
/// that roll back unless committed. Every failing call becomes a `db::Error` carrying the
/// statement, SQLite's message and the file (ARCHITECTURE.md §5.3).
namespace ats::db {

class Error : public ats::Error {
 public:
  enum class Kind {
    DiskFull,  ///< SQLITE_FULL (or the file system is full): nothing more can be written
    Corrupt,   ///< SQLITE_CORRUPT / SQLITE_NOTADB
    ReadOnly,  ///< SQLITE_READONLY / SQLITE_CANTOPEN / permissions
    Busy,      ///< SQLITE_BUSY / SQLITE_LOCKED beyond the busy timeout
    Constraint,
    NotFound,  ///< a run, sensor, … that does not exist
    Other,
  };
  Error(Kind kind, std::string sql, std::string sqliteMessage, std::string file, std::string hint);
  Kind kind() const noexcept { return kind_; }
  const std::string& sql() const noexcept { return sql_; }
  const std::string& file() const noexcept { return file_; }

 private:
  Kind kind_;
  std::string sql_;
  std::string file_;
};

class Connection;

/// One prepared statement. Bind with 1-based indexes, step, read columns (0-based).
class Statement {
 public:
  Statement(Connection& connection, const std::string& sql);
  ~Statement();
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  Statement(Statement&&) noexcept;

  Statement& bind(int index, std::int64_t value);
  Statement& bind(int index, double value);
  Statement& bind(int index, const std::string& value);
  Statement& bind(int index, const char* value) { return bind(index, std::string(value)); }
  Statement& bindBlob(int index, const void* data, std::size_t bytes);
  Statement& bindNull(int index);
  template <typename T>
  Statement& bind(int index, const std::optional<T>& value) {
    return value ? bind(index, *value) : bindNull(index);
  }

  /// Runs one step: true while a row is available, false when done.
  bool step();
  /// Runs to the end (for statements without rows).
  void run();
  /// Rebinds from scratch for another execution.
  void reset();

  bool isNull(int column) const;
  std::int64_t integer(int column) const;
  double real(int column) const;
  std::string text(int column) const;
  std::vector<std::uint8_t> blob(int column) const;

 private:
  Connection* connection_;
  sqlite3_stmt* statement_ = nullptr;
  std::string sql_;
};

class Connection {
 public:
  /// Opens `path` (read-write and created, or read-only). Throws db::Error.
  Connection(const std::string& path, bool readOnly);
  ~Connection();
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  /// Runs SQL without parameters or results (schema, pragmas).
  void execute(const std::string& sql);
  /// The first column of the first row of a query without parameters.
  std::string scalarText(const std::string& sql);
  std::int64_t scalarInteger(const std::string& sql);
  std::int64_t lastInsertId() const;
  int changes() const;

  const std::string& path() const { return path_; }
  sqlite3* handle() { return db_; }
  /// Converts the connection's last error on `sql` into a db::Error and throws it.
  [[noreturn]] void fail(int code, const std::string& sql) const;

 private:
  sqlite3* db_ = nullptr;
  std::string path_;
};

/// BEGIN IMMEDIATE … COMMIT; rolls back if destroyed uncommitted (an exception unwinding).
class Transaction {
 public:
  explicit Transaction(Connection& connection);
  ~Transaction();
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  void commit();

 private:
  Connection& connection_;
  bool done_ = false;
};

}  // namespace ats::db
