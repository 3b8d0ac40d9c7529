#include "scene/sqlite.h"

#include "common/error.h"

namespace sgdrive {

void sqlite_fail(sqlite3* db, int rc, const std::string& path, const std::string& kind) {
  const char* message = db ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
  int primary = rc & 0xFF;
  if (primary == SQLITE_CORRUPT || primary == SQLITE_NOTADB) fail("{}: damaged {} file ({})", path, kind, message);
  fail("{}: SQLite error ({})", path, message);
}

SqliteConnection::SqliteConnection(const std::string& path, const std::string& file, int flags, std::string kind)
    : path_(path), kind_(std::move(kind)) {
  int rc = sqlite3_open_v2(file.c_str(), &db_, flags, nullptr);
  if (rc != SQLITE_OK) {
    std::string message = db_ ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
    sqlite3_close_v2(db_);
    fail("{}: cannot open {} ({})", path, kind_, message);
  }
}

SqliteConnection::~SqliteConnection() {
  for (auto& [sql, statement] : statements_) sqlite3_finalize(statement);
  sqlite3_close_v2(db_);
}

void SqliteConnection::exec(const std::string& sql) {
  int rc = sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, nullptr);
  if (rc != SQLITE_OK) sqlite_fail(db_, rc, path_, kind_);
}

sqlite3_stmt* SqliteConnection::statement(const std::string& sql) {
  auto it = statements_.find(sql);
  if (it != statements_.end()) return it->second;
  sqlite3_stmt* s = nullptr;
  int rc = sqlite3_prepare_v3(db_, sql.c_str(), -1, SQLITE_PREPARE_PERSISTENT, &s, nullptr);
  if (rc != SQLITE_OK) sqlite_fail(db_, rc, path_, kind_);
  statements_.emplace(sql, s);
  return s;
}

bool SqliteConnection::has_table(const std::string& name) {
  Query q(*this, "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = ?");
  q.bind(name).step();
  return q.i64(0) > 0;
}

bool Query::step() {
  int rc = sqlite3_step(s_);
  if (rc == SQLITE_ROW) return true;
  if (rc != SQLITE_DONE) sqlite_fail(c_.db(), rc, c_.path(), c_.kind());
  return false;
}

}  // namespace sgdrive
