// Imported packings: read, refused when unusable, equilibrated at p0 with the spec's material
// (resumably, from a checkpoint), and cached under imported_assembly_key.
#include <algorithm>
#include <cmath>
#include <optional>

#include "assembly/io.hpp"
#include "run/assembly_cache.hpp"
#include "run/runner.hpp"
#include "spec/codes.hpp"
#include "spec/sha256.hpp"
#include "store/atomic_file.hpp"
#include "store/error.hpp"
#include "store/file_lock.hpp"

namespace demlab::run {
namespace detail {
namespace {

// Raised whenever the equilibration of an import makes other bits from the same file and material
// (its numerics, its stopping rule, the DEM state layout): a cached one of another recipe misses.
// The key names the time-step fraction (which, with the file and the law, gives the step), so
// that it is known from the spec alone.
constexpr int kImportRecipe = 2;

// The law an import is equilibrated and sheared with: the spec's material.
dem::ContactLaw import_law(const spec::ExperimentSpec& spec) {
    const double kn =
        spec.material.kn_over_p0.value_or(0.82 / spec.material.indentation.value_or(0.0011));
    return {kn, kn * spec.material.kt_over_kn, spec.material.friction, 0.0, false};
}

double import_time_step_fraction(const spec::ExperimentSpec& spec) {
    return spec.numerics.time_step_fraction.value_or(0.1);
}

// The imported file, read and checked: a file that cannot be read, with coincident centres or
// over the server's particle limit is refused before its equilibration, the costly part: an
// import counts against the limit as a generated packing does.
assembly::ImportedAssembly read_import(const spec::ExperimentSpec& spec,
                                       std::int64_t max_particles) {
    assembly::ImportedAssembly a;
    try {
        a = spec.assembly.import_format == spec::ImportFormat::xyr
                ? assembly::from_xyr(spec.assembly.import_content)
                : assembly::from_lammps_data(spec.assembly.import_content);
        assembly::refuse_coincident_centres(a);
    } catch (const std::invalid_argument& e) {
        throw RunError(std::string(spec::codes::import_unreadable),
                       std::string("/assembly/import/content: ") + e.what(), ErrorKind::user);
    }
    if (max_particles > 0 && static_cast<std::int64_t>(a.disks.size()) > max_particles)
        throw RunError(std::string(spec::codes::too_many_particles),
                       "/assembly/import/content: " + std::to_string(a.disks.size()) +
                           " disks exceed this server's limit of " + std::to_string(max_particles),
                       ErrorKind::user);
    return a;
}

// An import being equilibrated: from its checkpoint (<cache>/<key>.gen.ckpt, the complete DEM
// state, saved as a generation's is) when a kill, a drain or a cancel stopped an earlier one, else
// from the file, so that a stop loses at most one checkpoint interval (minutes at 10,020 disks).
class ImportEquilibration {
  public:
    ImportEquilibration(const std::filesystem::path& cache, const std::string& key, int threads,
                        const GenerationCheckpointing& checkpointing) {
        if (cache.empty()) return;
        ckpt_ = generation_checkpoint_path(cache, key);
        const std::string stamp = preparation_key(key);
        const auto state = stored_preparation(ckpt_, stamp, kEquilibrationCheckpointVersion);
        if (!state.empty()) {
            try {
                sim_.emplace(dem::Simulation::restore_state(state, threads));
                resumed_steps_ = sim_->steps();
            } catch (const std::exception&) {
                sim_.reset();  // of another layout: from zero
            }
        }
        saver_.emplace(ckpt_, stamp, kEquilibrationCheckpointVersion, checkpointing,
                       resumed_steps_);
    }

    // Equilibrates at p0, reporting to `progress` (which throws Cancelled on a cancel or drain:
    // the state is saved first) and saving whenever the checkpointing policy says.
    dem::Simulation run(const assembly::ImportedAssembly& a, const dem::ContactLaw& law,
                        const dem::Numerics& num, const assembly::GenerateProgress& progress) {
        if (!sim_) {
            sim_.emplace(a.disks, a.cell, law, num);
            dem::CellControl& c = sim_->control();
            c.mode11 = c.mode22 = dem::AxisMode::stress;
            c.shear_mode = dem::AxisMode::stress;
            c.target11 = c.target22 = -1.0;
            c.target21 = 0.0;
            c.max_rate = 5e-3;
        }
        const assembly::GenerateProgress saving = [&](const std::string& stage,
                                                      std::int64_t steps) {
            try {
                if (progress) progress(stage, steps);
            } catch (const Cancelled&) {
                try {
                    save(true);
                } catch (const store::Error&) {
                    // The stop wins: the next attempt goes on from the last checkpoint written.
                }
                throw;
            }
            save(false);
        };
        // A stop at the check that found it at rest saved a state at rest: relaxing it further
        // would end in other bits than an uninterrupted equilibration.
        constexpr double kMaxUnbalanced = 1e-4;
        if (resumed_steps_ > 0 && assembly::at_rest(*sim_, kMaxUnbalanced)) return std::move(*sim_);
        // The step budget is the whole equilibration's, resumed or not.
        constexpr std::int64_t kMaxSteps = 5'000'000;
        assembly::equilibrate(*sim_, kMaxUnbalanced,
                              std::max<std::int64_t>(0, kMaxSteps - sim_->steps()), saving,
                              "import");
        return std::move(*sim_);
    }

    std::int64_t resumed_steps() const { return resumed_steps_; }
    // Once the packing is stored (or could not be: the next job equilibrates again).
    void remove_checkpoint() const {
        std::error_code ec;
        if (!ckpt_.empty()) std::filesystem::remove(ckpt_, ec);
    }

  private:
    void save(bool stopping) {
        if (saver_)
            saver_->save_if_due(sim_->steps(), stopping, [&] { return sim_->save_state(); });
    }

    std::filesystem::path ckpt_;
    std::optional<dem::Simulation> sim_;
    std::optional<PreparationSaver> saver_;
    std::int64_t resumed_steps_ = 0;
};

}  // namespace

// Imported packings are equilibrated at p0 with the spec's material before the test starts. The
// equilibration reports to `progress`, so that its up to 5e6 steps are seen and a cancel ends
// them. Its result is cached under imported_assembly_key, so that the other jobs of a campaign
// on one imported file, and a job restarted before its first checkpoint, do not equilibrate it
// again; one equilibration of a key runs at a time.
PreparedAssembly import_assembly(const spec::ExperimentSpec& spec,
                                 const std::filesystem::path& cache, int threads,
                                 std::int64_t max_particles,
                                 const assembly::GenerateProgress& progress,
                                 const GenerationCheckpointing& checkpointing) {
    const assembly::ImportedAssembly a = read_import(spec, max_particles);
    double r_min = 1e300;
    for (const auto& d : a.disks) r_min = std::min(r_min, d.r);
    const dem::ContactLaw law = import_law(spec);
    dem::Numerics num;
    num.dt = import_time_step_fraction(spec) * law.contact_time(M_PI * r_min * r_min);
    num.local_damping = 0.7;
    num.skin = spec.numerics.skin;
    num.threads = threads;
    const std::string id = spec::sha256_hex(spec.assembly.import_content);
    const std::string key = imported_assembly_key(spec);
    auto from_cache = [&]() -> std::optional<PreparedAssembly> {
        auto c = load_from_cache(cache, key, threads);
        if (!c) return c;
        c->id = id;  // the payload names the file it came from
        // Left by an equilibration killed after it stored the packing, before it removed this.
        std::error_code ec;
        std::filesystem::remove(generation_checkpoint_path(cache, key), ec);
        return c;
    };
    if (auto c = from_cache()) return std::move(*c);
    std::optional<store::FileLock> equilibrating;
    if (!cache.empty()) {
        store::create_directories_durably(cache);
        equilibrating.emplace(store::FileLock::acquire(packing_lock_path(cache, key), [&] {
            if (progress) progress("waiting for another job's equilibration", 0);
        }));
        if (auto c = from_cache()) return std::move(*c);
    }
    ImportEquilibration equilibration(cache, key, threads, checkpointing);
    std::optional<dem::Simulation> made;
    // An imported packing that cannot be equilibrated is the user's error, not an internal one
    // for the daemon to retry.
    try {
        made.emplace(equilibration.run(a, law, num, progress));
    } catch (const store::Error&) {
        throw;  // a checkpoint not written: the system's, not an equilibration that failed
    } catch (const dem::CellTooSmall& e) {
        throw RunError(std::string(spec::codes::cell_too_small),
                       std::string("/assembly/import/content: ") + e.what(), ErrorKind::user);
    } catch (const std::invalid_argument& e) {
        throw RunError(std::string(spec::codes::import_unreadable),
                       std::string("/assembly/import/content: ") + e.what(), ErrorKind::user);
    } catch (const Cancelled&) {
        throw;  // a cancel, drain or wall-time limit, not a failed equilibration
    } catch (const std::runtime_error& e) {
        throw RunError(std::string(spec::codes::compaction_failed),
                       std::string("/assembly/import/content: ") + e.what(), ErrorKind::user);
    }
    dem::Simulation& sim = *made;
    sim.zero_velocities();
    sim.set_reference();
    nlohmann::json meta = {{"source", "import"},
                           {"particles", sim.size()},
                           {"void_ratio", assembly::void_ratio(sim)},
                           {"kn_over_p0", law.kn}};
    if (!cache.empty()) {
        // The cache only saves the next job this equilibration: a cache that cannot take it
        // (full, read-only) must not fail a job whose packing is ready.
        try {
            store_in_cache(cache, key, sim, meta);
        } catch (const std::exception&) {
            std::error_code ec;
            std::filesystem::remove(cache / (key + ".h5.partial"), ec);
        }
        equilibration.remove_checkpoint();
    }
    return {std::move(sim), id, meta, false, equilibration.resumed_steps()};
}

}  // namespace detail

std::string imported_assembly_key(const spec::ExperimentSpec& spec) {
    const dem::ContactLaw law = detail::import_law(spec);
    const nlohmann::json key = {
        {"recipe", detail::kImportRecipe},
        {"format", spec.assembly.import_format == spec::ImportFormat::xyr ? "xyr" : "lammps_data"},
        {"content_sha256", spec::sha256_hex(spec.assembly.import_content)},
        {"kn", law.kn},
        {"kt", law.kt},
        {"friction", law.friction},
        {"time_step_fraction", detail::import_time_step_fraction(spec)},
        {"skin", spec.numerics.skin}};
    return "import-" + spec::sha256_hex(key.dump());
}

}  // namespace demlab::run
