#pragma once

#include "sqlite.h"

namespace ats::db {

/// Brings the schema from its `PRAGMA user_version` up to `target`, one step per version, each
/// step in its own transaction with the version bump. Version 0 is an empty file.
/// Throws db::Error; a file newer than this program is refused (with what to do).
void migrate(Connection& connection, int target);

/// The schema version of the database on `connection`.
int schemaVersion(Connection& connection);

}  // namespace ats::db
