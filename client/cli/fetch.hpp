#pragma once
// Downloading a result payload (`demlab fetch`, and `demlab export JOB_ID`), plus the printing of
// a daemon's problem+json reply that every subcommand shares.
#include <nlohmann/json.hpp>
#include <string>

#include "cli/http_client.hpp"

namespace demlab::client {

/// One entry of a problem's `errors` as "pointer: detail", the pointer said once.
std::string problem_line(const nlohmann::json& error);

/// Prints a problem+json (or any error body) to stderr; returns exit code 1.
int report_error(const HttpResult& r);

/// Downloads job `id`'s payload to `out_path` (via `out_path.partial`, renamed once complete)
/// after checking its SHA-256 against the catalog. Returns 0, or the exit code after printing
/// why not (1: rejected or digest mismatch, 3: cannot write). Throws ConnectionError.
int fetch_payload(HttpClient& c, const std::string& id, const std::string& out_path);

/// Percent-encoding of a path segment.
std::string url_encode(const std::string& s);

}  // namespace demlab::client
