#pragma once
// Versioned schema migrations, compiled in. Migration N moves the catalog from version N-1 to
// N; the applied version lives in the single-row table schema_version.

#include <string>
#include <vector>

namespace demlab::server::catalog {

class Db;

/// All migrations in order; index i holds the SQL that creates version i+1.
const std::vector<std::string>& migrations();

/// Current schema version of `db` (0 for an empty database).
int schema_version(Db& db);

/// Applies every pending migration, each in its own transaction. Refuses (throws) a database
/// whose version is newer than this binary knows. Returns the resulting version.
int migrate(Db& db);

}  // namespace demlab::server::catalog
