#include "jobs/cache_hygiene.hpp"

#include <set>

#include "common/log.hpp"
#include "run/assembly_source.hpp"
#include "run/series_iv_prefix.hpp"
#include "spec/experiment_spec.hpp"
#include "store/atomic_file.hpp"

namespace demlab::server::jobs {

namespace {

// The packings the jobs that will still run generate, but for `except` (a job ending now).
std::set<std::string> packings_to_run(catalog::Catalog& cat, const std::string& except) {
    std::set<std::string> out;
    for (const auto& [id, spec] : cat.specs_to_run()) {
        if (id == except) continue;
        if (std::string p = packing_of(spec); !p.empty()) out.insert(std::move(p));
    }
    return out;
}

constexpr std::string_view kGenerationSuffix = ".gen.ckpt";

}  // namespace

std::string packing_of(const std::string& canonical_spec) {
    try {
        const auto spec = spec::parse_experiment(nlohmann::json::parse(canonical_spec));
        switch (spec.assembly.kind) {
            case spec::AssemblyKind::generate:
                return run::generated_assembly_id(spec);
            case spec::AssemblyKind::imported:
                return run::imported_assembly_key(spec);
            case spec::AssemblyKind::stored:
                return "";
        }
        return "";
    } catch (const std::exception&) {
        return "";  // not a spec this build reads: it generates nothing here
    }
}

bool discard_generation_checkpoint(catalog::Catalog& cat, const std::filesystem::path& cache,
                                   const std::string& job_id, const std::string& canonical_spec) {
    if (cache.empty()) return false;
    const std::string packing = packing_of(canonical_spec);
    std::error_code ec;
    // Most ended jobs left none: the catalog is read only when there is a file to judge.
    if (packing.empty() ||
        !std::filesystem::exists(run::generation_checkpoint_path(cache, packing), ec))
        return false;
    if (packings_to_run(cat, job_id).count(packing)) return false;
    return run::remove_idle_generation_checkpoint(cache, packing);
}

std::vector<std::filesystem::path> sweep_assembly_cache(catalog::Catalog& cat,
                                                        const std::filesystem::path& cache,
                                                        bool checkpoints) {
    std::vector<std::filesystem::path> removed;
    if (cache.empty()) return removed;
    std::vector<std::string> checkpointed;
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(cache, ec)) {
        const std::string name = e.path().filename().string();
        if (checkpoints && name.size() > kGenerationSuffix.size() &&
            name.ends_with(kGenerationSuffix))
            checkpointed.push_back(name.substr(0, name.size() - kGenerationSuffix.size()));
    }
    if (!checkpointed.empty()) {
        const std::set<std::string> needed = packings_to_run(cat, "");
        for (const auto& packing : checkpointed)
            if (!needed.count(packing) && run::remove_idle_generation_checkpoint(cache, packing))
                removed.push_back(run::generation_checkpoint_path(cache, packing));
    }
    for (auto& p : run::remove_idle_packing_leftovers(cache)) removed.push_back(std::move(p));
    return removed;
}

std::vector<std::filesystem::path> trim_stage_cache(
    const std::filesystem::path& cache, std::uint64_t max_bytes,
    std::filesystem::file_time_type orphaned_before) {
    if (cache.empty() || max_bytes == 0) return {};
    try {
        auto removed = run::trim_series_iv_stages(cache, max_bytes, orphaned_before);
        if (!removed.empty()) {
            nlohmann::json names = nlohmann::json::array();
            for (const auto& p : removed) names.push_back(p.filename().string());
            log::info("cache.trimmed",
                      "removed the least recently used stored Series IV stages beyond the "
                      "stage cache's bound",
                      {}, {}, {{"files", names}, {"max_bytes", max_bytes}});
        }
        return removed;
    } catch (const std::exception& e) {
        log::warn("cache.trimmed", std::string("stage cache not trimmed: ") + e.what());
        return {};
    }
}

std::vector<std::filesystem::path> sweep_stale_temporaries(
    const std::vector<std::filesystem::path>& dirs, std::filesystem::file_time_type before) {
    std::vector<std::filesystem::path> removed;
    for (const auto& dir : dirs)
        for (auto& p : store::remove_stale_temporaries(dir, before))
            removed.push_back(std::move(p));
    return removed;
}

}  // namespace demlab::server::jobs
