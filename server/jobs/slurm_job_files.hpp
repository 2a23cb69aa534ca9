#pragma once
// Where a Slurm job of demlabd keeps its files, and the batch script that runs it. Everything
// is under the data directory, which the nodes mount at the same path:
//   DATA/slurm/<job>/spec.json            canonical spec (written by the daemon, read by the node)
//   DATA/slurm/<job>/attempt-<n>.sh       batch script of attempt n
//   DATA/slurm/<job>/attempt-<n>.out      its stdout + stderr (Slurm --output)
//   DATA/slurm/<job>/progress-<n>.json    progress, rewritten by `demlab run` while it runs
//   DATA/slurm/<job>/result-<n>.json      outcome written by `demlab run` (summary or error)
//   DATA/slurm/<job>/exit-<n>.json        exit status written by the batch script, durably
//   DATA/payloads/<job>.h5(.partial)      payload, as with the threads executor
//   DATA/checkpoints/<job>.ckpt           checkpoint; a resubmitted attempt resumes from it
// The exit file is what reconciliation trusts: Slurm forgets finished jobs after MinJobAge and
// a minimal cluster has no accounting database, but the file stays.

#include <cstdint>
#include <filesystem>
#include <string>

namespace demlab::server::jobs {

struct SlurmJobPaths {
    SlurmJobPaths(const std::filesystem::path& data_dir, const std::string& job_id);
    std::filesystem::path dir, spec, payload, checkpoint;
    std::filesystem::path script(int attempt) const;
    std::filesystem::path output(int attempt) const;
    std::filesystem::path progress(int attempt) const;
    std::filesystem::path result(int attempt) const;
    std::filesystem::path exit_status(int attempt) const;
};

struct BatchScriptOptions {
    std::filesystem::path demlab_binary;  ///< `demlab` as the nodes see it
    std::filesystem::path assembly_cache;
    std::int64_t max_steps = 0, max_particles = 0;
};

/// POSIX shell single-quoting ('it'\''s').
std::string shell_quote(const std::string& s);

/// The batch script of one attempt. Only daemon-side values (paths, limits, ids that demlabd
/// generated) appear in it; the spec travels as a file.
std::string batch_script(const SlurmJobPaths& p, const std::string& job_id, int attempt,
                         const BatchScriptOptions& o);

/// Slurm job name of an attempt: how a restarted daemon finds a job it submitted but had not
/// yet recorded.
std::string slurm_job_name(const std::string& job_id, int attempt);

}  // namespace demlab::server::jobs
