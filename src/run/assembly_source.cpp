#include "run/assembly_source.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>

#include "assembly/io.hpp"
#include "assembly/size_distribution.hpp"
#include "protocol/series.hpp"
#include "run/runner.hpp"
#include "run/test_setup.hpp"
#include "spec/codes.hpp"
#include "spec/sha256.hpp"
#include "store/atomic_file.hpp"
#include "store/checkpoint_file.hpp"
#include "store/error.hpp"
#include "store/file_lock.hpp"
#include "store/payload_reader.hpp"
#include "store/payload_writer.hpp"
#include "version/code_version.hpp"

namespace demlab::run {

namespace {
// Raised whenever the generator makes other bits from the same parameters, or the DEM state
// layout changes: a cache file of another recipe is another packing, so it must miss. The test
// GeneratedPackings.ThePackingsOfTheseIdsAreStillTheOnesStored fails when the packings change
// under an unchanged id.
constexpr int kAssemblyRecipe = 2;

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

void store_in_cache(const std::filesystem::path& cache, const std::string& id,
                    const dem::Simulation& sim, const nlohmann::json& meta) {
    std::filesystem::create_directories(cache);
    const auto h5 = cache / (id + ".h5");
    store::RootInfo info{
        meta.dump(),    id,         static_cast<std::int64_t>(meta.value("seed", 0)),
        code_version(), "assembly", ""};
    auto w = store::PayloadWriter::create(h5, info);
    const std::size_t n = sim.size();
    std::vector<double> x(n), y(n), r(n);
    for (std::size_t i = 0; i < n; ++i) {
        const auto id_i = static_cast<std::size_t>(sim.ids()[i]);
        const dem::Vec2 p = sim.position(i);
        x[id_i] = p.x;
        y[id_i] = p.y;
        r[id_i] = sim.radius(i);
    }
    w.write_array("/assembly/x", x, {n}, {"D50", "x1 of each disk centre, by particle id"});
    w.write_array("/assembly/y", y, {n}, {"D50", "x2 of each disk centre, by particle id"});
    w.write_array("/assembly/r", r, {n}, {"D50", "disk radius, by particle id"});
    const auto state = sim.save_state();
    w.write_blob("/assembly/dem_state", state, {"1", "complete DEM state (demlab checkpoint v1)"});
    w.finalize(0.0, meta.value("steps", std::int64_t{0}),
               {{"l1", sim.cell().l1()}, {"l2", sim.cell().l2()}});
    const std::string text = meta.dump(2);
    store::write_file_atomically(
        cache / (id + ".json"),
        std::span(reinterpret_cast<const std::byte*>(text.data()), text.size()));
}

// The frame's `version` for a generation state (the state itself carries the generator's own)
// and for an import's equilibration (a dem::Simulation state).
constexpr std::uint32_t kGenerationCheckpointVersion = 1;
constexpr std::uint32_t kEquilibrationCheckpointVersion = 1;

// A preparation checkpoint is resumed by the build that wrote it only: the packing's id names the
// parameters, not the code that makes it.
std::string preparation_key(const std::string& id) { return id + "@" + code_version(); }

std::vector<std::byte> stored_preparation(const std::filesystem::path& file, const std::string& key,
                                          std::uint32_t version) {
    try {
        auto f = store::load_checkpoint(file);
        if (f && f->version == version && f->spec_hash == key) return std::move(f->state);
    } catch (const store::Error&) {
        // torn, corrupt or unreadable: prepare from zero
    }
    return {};
}

// Saves a preparation's state (a generation's, an import's equilibration) whenever `policy` says
// it is due, and always when it is stopping.
class PreparationSaver {
  public:
    PreparationSaver(std::filesystem::path file, std::string key, std::uint32_t version,
                     GenerationCheckpointing policy, std::int64_t steps_at_start = 0)
        : file_(std::move(file)),
          key_(std::move(key)),
          version_(version),
          policy_(policy),
          saved_steps_(steps_at_start) {}
    void save_if_due(std::int64_t steps_run, bool stopping,
                     const std::function<std::vector<std::byte>()>& state) {
        const double since_s = std::chrono::duration<double>(Clock::now() - saved_time_).count();
        const bool due =
            stopping ||
            (policy_.every_steps > 0 && steps_run - saved_steps_ >= policy_.every_steps) ||
            (policy_.every_s > 0 && since_s >= policy_.every_s);
        if (!due) return;
        store::CheckpointFile f;
        f.version = version_;
        f.spec_hash = key_;
        f.state = state();
        store::save_checkpoint(file_, f);
        saved_steps_ = steps_run;
        saved_time_ = Clock::now();
    }

  private:
    using Clock = std::chrono::steady_clock;
    std::filesystem::path file_;
    std::string key_;
    std::uint32_t version_;
    GenerationCheckpointing policy_;
    std::int64_t saved_steps_;
    Clock::time_point saved_time_ = Clock::now();
};

// Generates the packing, from its checkpoint in the cache when this build left one there.
assembly::Assembly generate_resumably(const assembly::GenerateParams& params,
                                      const std::filesystem::path& cache, const std::string& id,
                                      const assembly::GenerateProgress& progress,
                                      const GenerationCheckpointing& policy) {
    if (cache.empty()) return assembly::generate(params, progress);
    std::filesystem::create_directories(cache);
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

std::optional<PreparedAssembly> load_from_cache(const std::filesystem::path& cache,
                                                const std::string& id, int threads) {
    const auto h5 = cache / (id + ".h5");
    if (cache.empty() || !std::filesystem::exists(h5)) return std::nullopt;
    try {
        auto reader = store::PayloadReader::open(h5);
        const auto blob = reader.read_blob("/assembly/dem_state");
        nlohmann::json meta = nlohmann::json::parse(reader.string_attribute("/", "spec"));
        return PreparedAssembly{dem::Simulation::restore_state(blob, threads), id, meta, true};
    } catch (const std::exception&) {
        return std::nullopt;  // unreadable or older recipe: make it again
    }
}

// Raised whenever the equilibration of an import makes other bits from the same file and material
// (its numerics, its stopping rule, the DEM state layout): a cached one of another recipe misses.
// 2: the key names the time-step fraction (which, with the file and the law, gives the step), so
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
// over the server's particle limit is refused before its equilibration, the costly part (an
// import bypassed the limit, which only generated packings were held to).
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
// from the file. It restarted from zero before, and a 10,020-disk import lost minutes to each.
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
                save(true);
                throw;
            }
            save(false);
        };
        // The step budget is the whole equilibration's, resumed or not.
        constexpr std::int64_t kMaxSteps = 5'000'000;
        assembly::equilibrate(*sim_, 1e-4, std::max<std::int64_t>(0, kMaxSteps - sim_->steps()),
                              saving, "import");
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

// Imported packings are equilibrated at p0 with the spec's material before the test starts. The
// equilibration reports to `progress`: it used to run its up to 5e6 steps unseen, deaf to a
// cancel. Its result is cached under imported_assembly_key, so that the other jobs of a campaign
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
        if (c) c->id = id;  // the payload names the file it came from
        return c;
    };
    if (auto c = from_cache()) return std::move(*c);
    std::optional<store::FileLock> equilibrating;
    if (!cache.empty()) {
        std::filesystem::create_directories(cache);
        equilibrating.emplace(store::FileLock::acquire(packing_lock_path(cache, key), [&] {
            if (progress) progress("waiting for another job's equilibration", 0);
        }));
        if (auto c = from_cache()) return std::move(*c);
    }
    ImportEquilibration equilibration(cache, key, threads, checkpointing);
    std::optional<dem::Simulation> made;
    // An imported packing that cannot be equilibrated is the user's: these escaped as internal
    // errors (retried by the daemon) before.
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
    // Named only when not the default, so that the packings made before the choice existed keep
    // their ids (and their cache files).
    if (p.relaxation != assembly::Relaxation::local_damping)
        key["relaxation"] = assembly::relaxation_name(p.relaxation);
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
            return import_assembly(spec, cache, threads, max_particles, progress, checkpointing);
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
        std::filesystem::create_directories(cache);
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

std::string imported_assembly_key(const spec::ExperimentSpec& spec) {
    const dem::ContactLaw law = import_law(spec);
    const nlohmann::json key = {
        {"recipe", kImportRecipe},
        {"format", spec.assembly.import_format == spec::ImportFormat::xyr ? "xyr" : "lammps_data"},
        {"content_sha256", spec::sha256_hex(spec.assembly.import_content)},
        {"kn", law.kn},
        {"kt", law.kt},
        {"friction", law.friction},
        {"time_step_fraction", import_time_step_fraction(spec)},
        {"skin", spec.numerics.skin}};
    return "import-" + spec::sha256_hex(key.dump());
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
