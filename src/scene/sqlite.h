// A thin layer over SQLite's C API whose errors name the file: one connection with its prepared
// statements, and one use of a statement at a time (Query). The dataset store and the GeoPackage
// map reader (a GeoPackage is an SQLite file) share it.
#pragma once

#include <sqlite3.h>

#include <cstdint>
#include <string>
#include <string_view>
#include <unordered_map>

namespace sgdrive {

// `kind` names what the file is in errors: "dataset" -> "<path>: damaged dataset file (...)".
[[noreturn]] void sqlite_fail(sqlite3* db, int rc, const std::string& path, const std::string& kind);

// One connection and its prepared statements (reused: preparing costs more than a lookup).
class SqliteConnection {
 public:
  // `path` names the file in errors; `file` is what SQLite opens (the two differ while a writer
  // builds a file under a temporary name).
  SqliteConnection(const std::string& path, const std::string& file, int flags, std::string kind);
  ~SqliteConnection();
  SqliteConnection(const SqliteConnection&) = delete;
  SqliteConnection& operator=(const SqliteConnection&) = delete;

  const std::string& path() const { return path_; }
  const std::string& kind() const { return kind_; }
  sqlite3* db() const { return db_; }

  void exec(const std::string& sql);
  sqlite3_stmt* statement(const std::string& sql);
  bool has_table(const std::string& name);

 private:
  std::string path_, kind_;
  sqlite3* db_ = nullptr;
  std::unordered_map<std::string, sqlite3_stmt*> statements_;
};

// One use of a cached statement: bind, step, read columns; reset on scope exit.
class Query {
 public:
  Query(SqliteConnection& c, const std::string& sql) : c_(c), s_(c.statement(sql)) {}
  ~Query() {
    sqlite3_reset(s_);
    sqlite3_clear_bindings(s_);
  }
  Query(const Query&) = delete;
  Query& operator=(const Query&) = delete;

  Query& bind(int64_t v) { return check(sqlite3_bind_int64(s_, ++bound_, v)); }
  Query& bind(double v) { return check(sqlite3_bind_double(s_, ++bound_, v)); }
  Query& bind(const std::string& v) {
    return check(sqlite3_bind_text(s_, ++bound_, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT));
  }
  Query& bind_null() { return check(sqlite3_bind_null(s_, ++bound_)); }
  // Not copied: `v` must outlive the query.
  Query& bind_blob(std::string_view v) {
    return check(sqlite3_bind_blob64(s_, ++bound_, v.data(), v.size(), SQLITE_STATIC));
  }

  bool step();
  void run() { step(); }

  int columns() const { return sqlite3_column_count(s_); }
  std::string column_name(int col) const { return sqlite3_column_name(s_, col); }
  int type(int col) const { return sqlite3_column_type(s_, col); }  // SQLITE_INTEGER, ..., SQLITE_NULL
  bool is_null(int col) const { return type(col) == SQLITE_NULL; }
  int64_t i64(int col) const { return sqlite3_column_int64(s_, col); }
  double f64(int col) const { return sqlite3_column_double(s_, col); }
  std::string text(int col) const {
    const unsigned char* t = sqlite3_column_text(s_, col);
    return t ? std::string(reinterpret_cast<const char*>(t), sqlite3_column_bytes(s_, col)) : std::string();
  }
  std::string_view blob(int col) const {
    const void* b = sqlite3_column_blob(s_, col);
    return {static_cast<const char*>(b), static_cast<size_t>(sqlite3_column_bytes(s_, col))};
  }

 private:
  Query& check(int rc) {
    if (rc != SQLITE_OK) sqlite_fail(c_.db(), rc, c_.path(), c_.kind());
    return *this;
  }
  SqliteConnection& c_;
  sqlite3_stmt* s_;
  int bound_ = 0;
};

}  // namespace sgdrive
