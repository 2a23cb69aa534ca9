#pragma once
// The files through which a `demlab run` on a cluster node talks to demlabd: a progress file
// (rewritten every half second while it runs) and a result file (written once, at the end). Both
// live on storage shared by the server and the nodes; the node never touches the catalog. One
// definition of the formats serves both sides (client/cli writes, server/jobs/slurm_executor
// reads).

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "run/runner.hpp"

namespace demlab::job {

/// Replaces `path` with `text`: temporary file in the same directory, rename over the target.
/// With durable=true the file and its directory are fsynced (results, exit status). Throws
/// std::runtime_error naming the path.
void write_text_atomically(const std::filesystem::path& path, const std::string& text,
                           bool durable);

/// The whole file, or nullopt if it does not exist or is not a JSON object (still being written
/// by a writer that does not rename, or torn by a node crash).
std::optional<nlohmann::json> read_json_file(const std::filesystem::path& path);

nlohmann::json progress_to_json(const run::Progress& p);
run::Progress progress_from_json(const nlohmann::json& j);

/// Result file contents. outcome: "succeeded" (summary, steps, wall_time_s), "failed" (code,
/// kind = user|system, message) or "interrupted" (a SIGTERM was honoured with a checkpoint).
nlohmann::json result_succeeded(const run::Result& r);
nlohmann::json result_failed(const std::string& code, const std::string& kind,
                             const std::string& message);
nlohmann::json result_interrupted();

}  // namespace demlab::job
