#include "run/assembly_source.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>

#include "assembly/size_distribution.hpp"
#include "protocol/series.hpp"
#include "run/assembly_cache.hpp"
#include "run/runner.hpp"
#include "run/test_setup.hpp"
#include "spec/codes.hpp"
#include "spec/sha256.hpp"
#include "store/atomic_file.hpp"
#include "store/error.hpp"
#include "store/file_lock.hpp"

namespace demlab::run {

using detail::kGenerationCheckpointVersion;
using detail::load_from_cache;
using detail::preparation_key;
using detail::PreparationSaver;
using detail::store_in_cache;
using detail::stored_preparation;

namespace {
// Raised whenever the generator makes other bits from the same parameters, or the DEM state
// layout changes: a cache file of another recipe is another packing, so it must miss. The test
// GeneratedPackings.ThePackingsOfTheseIdsAreStillTheOnesStored fails when the packings change
// under an unchanged id.
constexpr int kAssemblyRecipe = 2;
// The same for the FIRE path alone, named in FIRE's ids only: its packings changed while local
// damping's did not (2, 2026-12-25: a too-loose FIRE attempt is placed again by FIRE before the
// generation falls back to local damping).
constexpr int kFireRecipe = 2;

nlohmann::json stats_json(const assembly::AssemblyStats& s) {
    return {{"particles", s.particles},
            {"l1", s.l1},
            {"l2", s.l2},
            {"void_ratio", s.void_ratio},
            {"coordination", s.coordination},
            {"coordination_no_rattlers", s.coordination_no_rattlers},
            {"rattlers", s.rattlers},
            {"mean_overlap", s.mean_overlap},
            {"kn_over_p0", s.kn_over_p0},
            {"sigma11", s.sigma11},
            {"sigma22", s.sigma22},
            {"sigma21", s.sigma21},
            {"unbalanced_force_ratio", s.unbalanced_force_ratio},
            {"compaction_friction", s.compaction_friction},
            {"steps", s.steps}};
}

assembly::GenerateParams generate_params(const spec::ExperimentSpec& spec, int threads) {
    const auto& g = spec.assembly.generate;
    assembly::GenerateParams p;
    p.particles = g.particles;
    p.d_min = g.d_min;
    p.d_max = g.d_max;
    p.aspect = g.aspect;
    p.target_void_ratio = g.target_void_ratio;
    p.compaction_friction = g.compaction_friction;
    p.max_unbalanced = g.max_unbalanced;
    p.relaxation =
        g.fire_relaxation ? assembly::Relaxation::fire : assembly::Relaxation::local_damping;
    p.sizes = g.paper_cell_height_sizes ? assembly::SizeLaw::paper_cell_height
                                        : assembly::SizeLaw::power_law;
    p.friction = spec.material.friction;
    p.kt_over_kn = spec.material.kt_over_kn;
    p.kn_over_p0 = spec.material.kn_over_p0.value_or(0.0);
    p.indentation = spec.material.indentation.value_or(0.0011);
    p.skin = spec.numerics.skin;
    p.threads = threads;
    p.seed = spec.seed;
    return p;
}

// Generates the packing, from its checkpoint in the cache when this build left one there.
assembly::Assembly generate_resumably(const assembly::GenerateParams& params,
                                      const std::filesystem::path& cache, const std::string& id,
                                      const assembly::GenerateProgress& progress,
                                      const GenerationCheckpointing& policy) {
    if (cache.empty()) return assembly::generate(params, progress);
    store::create_directories_durably(cache);
    const auto file = generation_checkpoint_path(cache, id);
    const std::string key = preparation_key(id);
    PreparationSaver saver(file, key, kGenerationCheckpointVersion, policy);
    const assembly::GenerationCheckpoint checkpoint = [&](const assembly::GenerationPause& at) {
        saver.save_if_due(at.steps_run, at.stopping, [&] { return at.state(); });
    };
    if (const auto resume = stored_preparation(file, key, kGenerationCheckpointVersion);
        !resume.empty()) {
        try {
            return assembly::generate(params, progress, checkpoint, resume);
        } catch (const assembly::StaleGenerationState&) {
            // of other parameters or unreadable (thrown before any step): from zero
        }
    }
    return assembly::generate(params, progress, checkpoint);
}

// A stored packing was made, and is at rest, with its own contact stiffness; the run would shear
// it with that stiffness whatever the spec says, and the payload would record a contact law that
// never ran. The spec's material must describe it (friction alone is the test's own choice).
void refuse_other_stiffness(const spec::ExperimentSpec& spec, const dem::ContactLaw& law,
                            const nlohmann::json& meta) {
    auto refuse = [](const std::string& what) {
        throw RunError(std::string(spec::codes::schema_violation),
                       what +
                           ": a stored assembly keeps the stiffness it was made with; omit the "
                           "field's value to use it, or generate a packing at the new one",
                       ErrorKind::user);
    };
    auto differs = [](double a, double b, double tol) {
        return std::abs(a - b) > tol * std::abs(b);
    };
    char buf[160];
    if (differs(spec.material.kt_over_kn, law.kt / law.kn, 1e-9)) {
        std::snprintf(buf, sizeof buf, "/material/kt_over_kn: %g, the stored assembly has %g",
                      spec.material.kt_over_kn, law.kt / law.kn);
        refuse(buf);
    }
    if (spec.material.kn_over_p0 && differs(*spec.material.kn_over_p0, law.kn, 1e-9)) {
        std::snprintf(buf, sizeof buf,
                      "/material/stiffness/kn_over_p0: %g, the stored assembly has %g",
                      *spec.material.kn_over_p0, law.kn);
        refuse(buf);
    }
    // An indentation is a target the generator calibrated kn to; the packing's own mean overlap
    // says what it reached (within a few percent).
    if (spec.material.indentation && meta.contains("mean_overlap") &&
        differs(meta.at("mean_overlap").get<double>(), *spec.material.indentation, 0.1)) {
        std::snprintf(buf, sizeof buf,
                      "/material/stiffness/indentation: %g, the stored assembly's mean overlap is "
                      "%g (kn_over_p0 %g)",
                      *spec.material.indentation, meta.at("mean_overlap").get<double>(), law.kn);
        refuse(buf);
    }
}

// Refuses, before any compaction, a packing whose cell would be too narrow for its largest disk
// under the planned shear (the runner checks the made packing exactly; this estimate saves making
// one that cannot run, e.g. the widest size ratio with few particles). The cell at the target void
// ratio: area = solid (1 + e), l1 = sqrt(area / aspect), l2 = aspect l1; c = d_max + skin.
void refuse_unfit_cell(const spec::ExperimentSpec& spec) {
    const auto& g = spec.assembly.generate;
    const auto d = assembly::sample_diameters(static_cast<std::size_t>(g.particles), g.d_min,
                                              g.d_max, spec.seed, generate_params(spec, 1).sizes);
    double solid = 0.0, d_big = 0.0;
    for (double x : d) {
        solid += M_PI * 0.25 * x * x;
        d_big = std::max(d_big, x);
    }
    const double l1 = std::sqrt(solid * (1.0 + g.target_void_ratio) / g.aspect), l2 = g.aspect * l1;
    const std::string problem = cell_fit_problem(spec, l1, l2, d_big + spec.numerics.skin);
    if (problem.empty()) return;
    throw RunError(std::string(spec::codes::cell_too_small),
                   "/assembly/generate/particles: " + std::to_string(g.particles) +
                       " disks (largest d = " + std::to_string(d_big) +
                       " D50) make a cell too small for the loading: " + problem,
                   ErrorKind::user);
}
}  // namespace

double planned_seam_offset(const spec::ExperimentSpec& spec, double l1, double l2) {
    // The rate does not change how far the cell shears.
    const protocol::LoadingParams p = loading_params(spec, 1.0);
    const double k = 2.0 * M_PI * p.n / l2;
    return std::min(0.5 * l1, protocol::series_plan(spec.series).largest_cell_shear(p, k) * l2);
}

std::string cell_fit_problem(const spec::ExperimentSpec& spec, double l1, double l2, double c) {
    const double margin_c = 1.05 * c;
    const double need1 = 2.0 * margin_c * (1.0 + planned_seam_offset(spec, l1, l2) / l2);
    const double need2 = 2.0 * margin_c;
    if (l1 >= need1 && l2 >= need2) return "";
    return "l1 = " + std::to_string(l1) + ", l2 = " + std::to_string(l2) +
           " D50 must be at least " + std::to_string(need1) + " and " + std::to_string(need2) +
           " (twice the pair cut-off, widened by the seam's offset): use more particles, a smaller "
           "d_max or an "
           "aspect closer to 1";
}

std::string generated_assembly_id(const spec::ExperimentSpec& spec) {
    const auto p = generate_params(spec, 1);
    nlohmann::json key = {{"recipe", kAssemblyRecipe},
                          {"particles", p.particles},
                          {"d_min", p.d_min},
                          {"d_max", p.d_max},
                          {"aspect", p.aspect},
                          {"target_void_ratio", p.target_void_ratio},
                          {"compaction_friction", p.compaction_friction},
                          {"max_unbalanced", p.max_unbalanced},
                          {"friction", p.friction},
                          {"kt_over_kn", p.kt_over_kn},
                          {"kn_over_p0", p.kn_over_p0},
                          {"indentation", p.indentation},
                          {"skin", p.skin},
                          {"seed", p.seed}};
    // Named only when not local damping (the default until 2026-12-25), so that the packings
    // made before the choice existed keep their ids (and their cache files).
    if (p.relaxation != assembly::Relaxation::local_damping) {
        key["relaxation"] = assembly::relaxation_name(p.relaxation);
        key["fire_recipe"] = kFireRecipe;
    }
    if (p.sizes != assembly::SizeLaw::power_law) key["sizes"] = assembly::size_law_name(p.sizes);
    return spec::sha256_hex(key.dump());
}

PreparedAssembly prepare_assembly(
    const spec::ExperimentSpec& spec, const std::filesystem::path& cache, int threads,
    const std::function<void(const std::string&, std::int64_t)>& progress,
    std::int64_t max_particles, const GenerationCheckpointing& checkpointing) {
    switch (spec.assembly.kind) {
        case spec::AssemblyKind::stored: {
            auto a = load_from_cache(cache, spec.assembly.stored_id, threads);
            if (!a)
                throw RunError(std::string(spec::codes::stored_assembly_unknown),
                               "/assembly/stored/id: no stored assembly " + spec.assembly.stored_id,
                               ErrorKind::user);
            refuse_other_stiffness(spec, a->sim.contact_law(), a->metadata);
            dem::ContactLaw law = a->sim.contact_law();
            law.friction = spec.material.friction;
            a->sim.set_contact_law(law);
            return std::move(*a);
        }
        case spec::AssemblyKind::imported:
            return detail::import_assembly(spec, cache, threads, max_particles, progress,
                                           checkpointing);
        case spec::AssemblyKind::generate:
            break;
    }
    refuse_unfit_cell(spec);
    const std::string id = generated_assembly_id(spec);
    std::error_code ec;
    if (auto a = load_from_cache(cache, id, threads)) {
        // Left by a generation killed after it stored the packing, before it removed this.
        std::filesystem::remove(generation_checkpoint_path(cache, id), ec);
        return std::move(*a);
    }
    // One generation of a packing at a time (two jobs of a campaign, Slurm nodes on a shared
    // cache): both made it, and the second one's store failed on the first one's open partial
    // (a system error, charged to the job). A job that finds it taken waits, polling `progress`
    // so that a cancel or a drain still ends the wait, then reads what the first stored, or goes
    // on from its generation checkpoint when the first stopped before the end.
    std::optional<store::FileLock> making;
    if (!cache.empty()) {
        store::create_directories_durably(cache);
        making.emplace(store::FileLock::acquire(packing_lock_path(cache, id), [&] {
            if (progress) progress("waiting for another job's generation", 0);
        }));
        if (auto a = load_from_cache(cache, id, threads)) {
            std::filesystem::remove(generation_checkpoint_path(cache, id), ec);
            return std::move(*a);
        }
    }
    std::optional<assembly::Assembly> made;
    try {
        made.emplace(
            generate_resumably(generate_params(spec, threads), cache, id, progress, checkpointing));
    } catch (const store::Error&) {
        throw;  // a checkpoint not written: the system's, not a compaction that failed
    } catch (const dem::CellTooSmall& e) {
        // The estimate above passed, but the compaction (denser on its way, its shear servo
        // offsetting the seam) still brought the images within reach: the same cause.
        throw RunError(std::string(spec::codes::cell_too_small),
                       "/assembly/generate/particles: " + std::string(e.what()), ErrorKind::user);
    } catch (const std::invalid_argument& e) {
        throw RunError(std::string(spec::codes::schema_violation), e.what(), ErrorKind::user);
    } catch (const Cancelled&) {
        // A cancel, drain or wall-time limit during generation (it is a runtime_error too): the
        // job ended as `failed` with "compaction did not converge" before.
        throw;
    } catch (const std::runtime_error& e) {
        throw RunError(std::string(spec::codes::compaction_failed), e.what(), ErrorKind::user);
    }
    nlohmann::json meta = stats_json(made->stats);
    meta["id"] = id;
    meta["seed"] = spec.seed;
    meta["source"] = "generate";
    if (!cache.empty()) {
        store_in_cache(cache, id, made->sim, meta);
        std::filesystem::remove(generation_checkpoint_path(cache, id), ec);
    }
    return {std::move(made->sim), id, meta, false, made->stats.steps - made->steps_run};
}

std::filesystem::path generation_checkpoint_path(const std::filesystem::path& cache,
                                                 const std::string& id) {
    return cache / (id + ".gen.ckpt");
}

std::filesystem::path packing_lock_path(const std::filesystem::path& cache, const std::string& id) {
    return cache / (id + ".lock");
}

bool remove_idle_generation_checkpoint(const std::filesystem::path& cache, const std::string& id) {
    const auto file = generation_checkpoint_path(cache, id);
    std::error_code ec;
    if (!std::filesystem::exists(file, ec)) return false;
    const auto idle = store::FileLock::try_acquire(packing_lock_path(cache, id));
    return idle && std::filesystem::remove(file, ec);
}

std::vector<std::filesystem::path> remove_idle_packing_leftovers(
    const std::filesystem::path& cache) {
    std::vector<std::filesystem::path> removed;
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(cache, ec)) {
        // <id>.lock, and <id>.h5.partial (with its .journal or .flushing) of a store that was
        // killed: both exist only while a generation holds the lock.
        const std::string name = e.path().filename().string();
        const auto dot = name.find('.');
        const std::string rest = dot == std::string::npos ? "" : name.substr(dot);
        if (rest != ".lock" && rest.rfind(".h5.partial", 0) != 0) continue;
        const std::string id = name.substr(0, dot);
        // A generated packing's id, or an equilibrated import's key ("import-" and a hash).
        const std::string hash = id.rfind("import-", 0) == 0 ? id.substr(7) : id;
        if (hash.size() != 64 || hash.find_first_not_of("0123456789abcdef") != std::string::npos)
            continue;
        const auto idle = store::FileLock::try_acquire(packing_lock_path(cache, id));
        if (!idle) continue;
        std::error_code rm;
        if (rest == ".lock" || std::filesystem::remove(e.path(), rm)) removed.push_back(e.path());
    }  // a lock file goes with the lock taken on it
    return removed;
}

}  // namespace demlab::run
