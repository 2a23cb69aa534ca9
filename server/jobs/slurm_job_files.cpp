#include "jobs/slurm_job_files.hpp"

namespace demlab::server::jobs {

namespace fs = std::filesystem;

SlurmJobPaths::SlurmJobPaths(const fs::path& data_dir, const std::string& job_id)
    : dir(data_dir / "slurm" / job_id),
      spec(dir / "spec.json"),
      payload(data_dir / "payloads" / (job_id + ".h5")),
      checkpoint(data_dir / "checkpoints" / (job_id + ".ckpt")) {}

fs::path SlurmJobPaths::script(int n) const {
    return dir / ("attempt-" + std::to_string(n) + ".sh");
}
fs::path SlurmJobPaths::output(int n) const {
    return dir / ("attempt-" + std::to_string(n) + ".out");
}
fs::path SlurmJobPaths::progress(int n) const {
    return dir / ("progress-" + std::to_string(n) + ".json");
}
fs::path SlurmJobPaths::result(int n) const {
    return dir / ("result-" + std::to_string(n) + ".json");
}
fs::path SlurmJobPaths::exit_status(int n) const {
    return dir / ("exit-" + std::to_string(n) + ".json");
}

std::string shell_quote(const std::string& s) {
    std::string out = "'";
    for (char c : s) {
        if (c == '\'') {
            out += "'\\''";
        } else {
            out += c;
        }
    }
    return out + "'";
}

std::string slurm_job_name(const std::string& job_id, int attempt) {
    return "demlab-" + job_id + "-" + std::to_string(attempt);
}

std::string batch_script(const SlurmJobPaths& p, const std::string& job_id, int attempt,
                         const BatchScriptOptions& o) {
    auto q = [](const fs::path& x) { return shell_quote(x.string()); };
    std::string n = std::to_string(attempt);
    std::string s;
    s += "#!/bin/bash\n";
    s += "# demlab job " + job_id + ", attempt " + n + ": written by demlabd, run by Slurm.\n";
    s += "# The exit file below is the durable record the daemon reconciles from.\n";
    s += q(o.demlab_binary) + " run " + q(p.spec) + " -o " + q(p.payload);
    s += " --checkpoint " + q(p.checkpoint);
    if (!o.assembly_cache.empty()) s += " --assembly-cache " + q(o.assembly_cache);
    s += " --threads \"${SLURM_CPUS_PER_TASK:-1}\"";
    s += " --progress-file " + q(p.progress(attempt));
    s += " --result-file " + q(p.result(attempt));
    if (o.max_steps > 0) s += " --max-steps " + std::to_string(o.max_steps);
    if (o.max_particles > 0) s += " --max-particles " + std::to_string(o.max_particles);
    s += " </dev/null\n";
    s += "rc=$?\n";
    s += "exit_file=" + q(p.exit_status(attempt)) + "\n";
    s += "printf '{\"rc\": %d, \"slurm_job_id\": \"%s\", \"host\": \"%s\"}\\n' \"$rc\" "
         "\"${SLURM_JOB_ID:-}\" \"$(hostname -s)\" > \"$exit_file.tmp\"\n";
    // sync FILE flushes it before the rename makes it visible: a node that dies right after
    // leaves either no exit file or a complete one.
    s += "sync \"$exit_file.tmp\" 2>/dev/null; mv -f \"$exit_file.tmp\" \"$exit_file\"\n";
    s += "exit \"$rc\"\n";
    return s;
}

}  // namespace demlab::server::jobs
