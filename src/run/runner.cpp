#include "run/runner.hpp"

#include <chrono>
#include <cmath>
#include <functional>
#include <optional>

#include "protocol/body_force_controller.hpp"
#include "protocol/loading.hpp"
#include "run/assembly_source.hpp"
#include "run/checkpoint_state.hpp"
#include "run/recorder.hpp"
#include "run/series_iv_prefix.hpp"
#include "run/test_setup.hpp"
#include "spec/canonical.hpp"
#include "spec/codes.hpp"
#include "spec/experiment_spec.hpp"
#include "store/checkpoint_file.hpp"
#include "store/error.hpp"
#include "store/payload_writer.hpp"
#include "version/code_version.hpp"

namespace demlab::run {

namespace {
using Clock = std::chrono::steady_clock;
// Raised whenever the packed state, or what produces it, changes: a checkpoint or a stored Series
// IV prefix of another version is not resumed (it would not continue as an uninterrupted run of
// this build). What each version changed: docs/payload-format.md, "Checkpoint state versions".
constexpr std::uint32_t kStateVersion = 7;
constexpr int kPollInterval = 200;  // steps between progress reports / cancel polls

double now_s(Clock::time_point t0) {
    return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Where a run's time goes (model only what a scene needs): wall seconds per phase.
struct Phases {
    double assembly = 0, stepping = 0, controller = 0, measurement = 0, checkpoints = 0;

    /// The summary's time_breakdown_s. Stepping includes the neighbour search (`search` seconds)
    /// and the controller hook; they are reported apart.
    nlohmann::json breakdown(double wall, double search) const {
        return {
            {"assembly", assembly},
            {"forces_and_integration", stepping - search - controller},
            {"neighbour_search", search},
            {"body_force_controller", controller},
            {"measurement_and_output", measurement},
            {"checkpoints", checkpoints},
            {"other", wall - assembly - stepping - measurement - checkpoints},
        };
    }
};

// The initial packing, by particle id, and where it came from.
void write_initial_assembly(store::PayloadWriter& writer, const dem::Simulation& sim,
                            const std::string& id, const nlohmann::json& meta) {
    const std::size_t n = sim.size();
    std::vector<double> x(n), y(n), r(n);
    for (std::size_t i = 0; i < n; ++i) {
        const auto k = static_cast<std::size_t>(sim.ids()[i]);
        x[k] = sim.position(i).x;
        y[k] = sim.position(i).y;
        r[k] = sim.radius(i);
    }
    writer.write_array("/assembly/x", x, {n},
                       {"D50", "initial x1 of each disk centre, by particle id"});
    writer.write_array("/assembly/y", y, {n},
                       {"D50", "initial x2 of each disk centre, by particle id"});
    writer.write_array("/assembly/r", r, {n}, {"D50", "disk radius, by particle id"});
    writer.set_attribute("/assembly", "id", id);
    writer.set_attribute("/assembly", "metadata", meta.dump());
    writer.set_attribute("/assembly", "l1", sim.cell().l1());
    writer.set_attribute("/assembly", "l2", sim.cell().l2());
}

// Series IV's readings: the response after the increment, against the uniform stage's baseline.
void add_series_iv_summary(nlohmann::json& summary, const Recorder& recorder,
                           const protocol::Loading& loading) {
    const double after = recorder.last_reading_sigma21();
    summary["reading_sigma21_after"] = after;
    summary["increment_peak_strain"] = loading.increment_peak_strain();
    const double baseline = recorder.baseline_sigma21();
    if (std::isfinite(baseline)) {
        summary["reading_sigma21_baseline"] = baseline;
        summary["dsigma21"] = after - baseline;
    }
}
// Where a run starts: a checkpoint of this spec and build, a stored Series IV uniform stage that
// another condition of the same prefix made, or a packing (cached, generated or imported).
struct RunStart {
    std::optional<store::CheckpointFile> resume;  ///< set when the run continues a saved state
    bool prefix_reused = false;                   ///< resume is a stored Series IV prefix
    std::string prefix;                           ///< the Series IV prefix key ("" otherwise)
    SeriesIvPrefix stored_prefix;
    std::optional<dem::Simulation> sim;
    std::optional<store::PayloadWriter> writer;  ///< reopened partial when resuming
    UnpackedState state;                         ///< of resume
    std::string assembly_id;
    nlohmann::json assembly_meta;
};

RunStart find_start(const nlohmann::json& canonical_spec, const spec::ExperimentSpec& spec,
                    const std::string& hash, const Options& options,
                    const std::filesystem::path& ckpt_path, int threads, Control& control,
                    const std::function<void(const std::string&, std::int64_t)>& on_generation) {
    RunStart st;
    if (options.resume) {
        try {
            st.resume = store::load_checkpoint(ckpt_path);
            if (st.resume && (st.resume->spec_hash != hash || st.resume->version != kStateVersion))
                st.resume.reset();
        } catch (const store::Error&) {
            st.resume.reset();  // torn or corrupt: start again
        }
    }
    st.prefix = spec.series == spec::Series::IV ? series_iv_prefix_key(canonical_spec) : "";
    st.stored_prefix = series_iv_prefix(options.assembly_cache, st.prefix);
    if (!st.resume && !st.prefix.empty() && !options.assembly_cache.empty()) {
        st.resume = reuse_series_iv_prefix(st.stored_prefix, options.payload, kStateVersion);
        st.prefix_reused = st.resume.has_value();
    }
    if (st.resume) {
        try {
            st.writer.emplace(store::PayloadWriter::reopen(options.payload, st.resume->row_counts));
            st.state = unpack_state(st.resume->state);
            st.sim.emplace(dem::Simulation::restore_state(st.state.dem, threads));
        } catch (const std::exception& e) {
            control.on_notice(std::string("checkpoint not used, starting again: ") + e.what());
            // It described a partial that is now made again: it must not pair with the new one.
            std::error_code ec;
            std::filesystem::remove(ckpt_path, ec);
            st.writer.reset();
            st.sim.reset();
            st.resume.reset();
            st.prefix_reused = false;
        }
    }
    if (st.resume) return st;
    PreparedAssembly prepared = prepare_assembly(
        spec, options.assembly_cache, threads, on_generation, options.max_particles,
        {options.generation_checkpoint_s, options.generation_checkpoint_steps > 0
                                              ? options.generation_checkpoint_steps
                                              : spec.numerics.checkpoint_interval});
    if (prepared.generation_steps_resumed > 0)
        control.on_notice("assembly generation resumed from its checkpoint at step " +
                          std::to_string(prepared.generation_steps_resumed) + " of " +
                          std::to_string(prepared.metadata.value("steps", std::int64_t{0})));
    st.assembly_id = prepared.id;
    st.assembly_meta = prepared.metadata;
    st.sim.emplace(std::move(prepared.sim));
    return st;
}

// What only the packing and the loading can tell, refused (or noted) before the first step;
// returns the planned step count. Escaping the loop as an std::invalid_argument, a cell that is
// too small was filed by the daemon as an internal error and retried.
std::int64_t refuse_unrunnable(const spec::ExperimentSpec& spec, const dem::Simulation& sim,
                               const protocol::Loading& loading,
                               const std::optional<protocol::BodyForceController>& controller,
                               const Options& options, Control& control) {
    if (const std::string bad =
            cell_fit_problem(spec, sim.cell().l1(), sim.cell().l2(), sim.pair_cutoff());
        !bad.empty())
        throw RunError(std::string(spec::codes::cell_too_small),
                       "/assembly: the cell is too small for the loading: " + bad, ErrorKind::user);
    // With fewer than two nodes per period the nodes' hat means alias the target to another mode.
    if (controller && controller->nodes() < 2 * loading.params().n)
        control.on_notice(
            "/loading/n: " + std::to_string(loading.params().n) +
            " periods over l2 = " + std::to_string(sim.reference_cell().l2()) +
            " D50 need at least " + std::to_string(2 * loading.params().n) +
            " body-force nodes, the cell has " + std::to_string(controller->nodes()) +
            ": the imposed profile is aliased (lower n or numerics.body_force.node_spacing)");
    const std::int64_t planned =
        static_cast<std::int64_t>(std::ceil(loading.duration() / sim.dt()));
    if (options.max_steps > 0 && planned > options.max_steps)
        throw RunError(std::string(spec::codes::too_many_steps),
                       "/loading: the run needs about " + std::to_string(planned) +
                           " steps, above this server's limit of " +
                           std::to_string(options.max_steps),
                       ErrorKind::user);
    return planned;
}

// The summary's physics and provenance (the attempt's own counters are added by the caller).
nlohmann::json summary_of(const spec::ExperimentSpec& spec, const dem::Simulation& sim,
                          const protocol::Loading& loading, const Recorder& recorder, double a_ref,
                          std::int64_t experiment_start) {
    const dem::Stress& s = sim.contact_stress();
    return {
        {"series", std::string(spec::to_string(spec.series))},
        {"particles", sim.size()},
        {"steps", sim.steps() - experiment_start},
        {"dt", sim.dt()},
        {"kn_over_p0", sim.contact_law().kn},
        {"gamma_final", sim.cell().shear() - a_ref},
        {"lambda_final", loading.lambda()},
        {"sigma21_final", s.s21},
        {"sigma22_final", s.s22},
        {"peak_sigma21", recorder.peak_sigma21()},
        {"gamma_at_peak", recorder.gamma_at_peak()},
        {"volumetric_strain_final", std::log(sim.cell().area() / sim.reference_cell().area())},
        {"max_tracking_error", recorder.max_tracking_error()},
        {"final_tracking_error", recorder.last_tracking_error()},
        {"max_node_tracking_error", recorder.max_node_tracking_error()},
        {"final_node_tracking_error", recorder.last_node_tracking_error()},
        {"max_slab_residual", recorder.max_slab_residual()},
        {"code_version", code_version()},
    };
}

}  // namespace

double servo_gain_per_step(double servo_gain, double time_step_fraction) {
    return std::min(1.0, servo_gain * time_step_fraction / spec::kServoGainReferenceFraction);
}

Result execute(const nlohmann::json& canonical_spec, const Options& options, Control& control) {
    const auto t0 = Clock::now();
    spec::ExperimentSpec spec;
    try {
        spec = spec::parse_experiment(canonical_spec);
    } catch (const std::exception& e) {
        throw RunError(std::string(spec::codes::schema_violation), e.what(), ErrorKind::user);
    }
    const std::string hash = spec::spec_hash(canonical_spec);
    const int threads = std::max(1, options.threads > 0 ? options.threads : spec.numerics.threads);
    const std::filesystem::path payload = options.payload;
    const std::filesystem::path ckpt_path = options.checkpoint.empty()
                                                ? std::filesystem::path(payload.string() + ".ckpt")
                                                : options.checkpoint;
    if (options.max_particles > 0 && spec.assembly.kind == spec::AssemblyKind::generate &&
        spec.assembly.generate.particles > options.max_particles)
        throw RunError(
            std::string(spec::codes::too_many_particles),
            "/assembly/generate/particles: " + std::to_string(spec.assembly.generate.particles) +
                " exceeds this server's limit of " + std::to_string(options.max_particles),
            ErrorKind::user);

    auto report = [&](const std::string& stage, double fraction, double strain, std::int64_t step,
                      std::int64_t planned, double rate_ps) {
        Progress p;
        p.stage = stage;
        p.fraction = fraction;
        p.strain = strain;
        p.step = step;
        p.planned_steps = planned;
        const double elapsed = now_s(t0);
        p.eta_s = fraction > 1e-6 ? elapsed * (1.0 - fraction) / fraction : 0.0;
        p.particle_steps_per_s = rate_ps;
        control.on_progress(p);
    };

    const double assembly_start_s = now_s(t0);
    RunStart start = find_start(canonical_spec, spec, hash, options, ckpt_path, threads, control,
                                [&](const std::string& stage, std::int64_t steps) {
                                    if (steps % 2000 == 0)
                                        report("assembly: " + stage, 0.0, 0.0, steps, 0, 0.0);
                                    if (control.cancel_requested()) throw Cancelled();
                                });
    std::optional<store::CheckpointFile>& resume = start.resume;
    const bool prefix_reused = start.prefix_reused;
    const std::string& prefix = start.prefix;
    std::optional<store::PayloadWriter>& writer = start.writer;
    std::string& assembly_id = start.assembly_id;
    nlohmann::json& assembly_meta = start.assembly_meta;
    const UnpackedState& state = start.state;
    dem::Simulation& sim = *start.sim;
    Phases phases;
    phases.assembly = now_s(t0) - assembly_start_s;
    const double rebuild_s_at_start = sim.neighbour_search_seconds();
    const std::int64_t rebuilds_at_start = sim.neighbour_rebuilds();
    auto timed = [](double& into, auto&& fn) {
        const auto start = Clock::now();
        fn();
        into += now_s(start);
    };

    // ---- numerics and controls of the test ----
    const TestNumerics numerics = choose_test_numerics(spec, sim);
    const std::optional<AccuracyChoice>& accuracy = numerics.accuracy;
    if (!resume) apply_test_numerics(spec, numerics, sim);
    protocol::Loading loading(loading_params(spec, numerics.rate), sim.reference_cell().l2());
    std::optional<protocol::BodyForceController> controller =
        make_controller(spec, loading, numerics, sim);
    const std::vector<std::string> warnings = regime_warnings(numerics, sim);
    for (const std::string& w : warnings) control.on_notice(w);
    const std::int64_t planned =
        refuse_unrunnable(spec, sim, loading, controller, options, control);

    if (!writer) {
        store::RootInfo info{canonical_spec.dump(),
                             hash,
                             static_cast<std::int64_t>(spec.seed),
                             code_version(),
                             std::string(spec::to_string(spec.series)),
                             ""};
        writer.emplace(store::PayloadWriter::create(payload, info));
    } else if (prefix_reused) {
        writer->set_attribute("/", "spec", canonical_spec.dump());
        writer->set_attribute("/", "spec_hash", hash);
    }
    Recorder recorder(spec, *writer);
    recorder.create_tables();
    // Step count of the packing when the experiment began: summaries and progress count from it,
    // so a resumed run reports what an uninterrupted one does.
    std::int64_t experiment_start = sim.steps();
    if (resume) {
        if (state.parts.size() != 5 || state.parts[4].size() != 1)
            throw RunError(std::string(spec::codes::checkpoint_invalid),
                           "checkpoint state is malformed", ErrorKind::system);
        loading.restore(state.parts[0]);
        if (controller && !state.parts[1].empty()) controller->restore(state.parts[1]);
        recorder.restore(state.parts[2]);
        if (!state.parts[3].empty()) {
            assembly_meta =
                nlohmann::json::parse(std::string(state.parts[3].begin(), state.parts[3].end()));
            assembly_id = assembly_meta.value("id", "");
        }
        experiment_start = static_cast<std::int64_t>(state.parts[4][0]);
        if (prefix_reused) {
            // The stored uniform stage was saved by whichever condition ran first: its increment
            // and its reading levels are that condition's, not this one's.
            loading.restart_increment();
        }
    } else {
        write_initial_assembly(*writer, sim, assembly_id, assembly_meta);
    }
    const std::string meta_text = assembly_meta.dump();
    const std::vector<double> meta_part(meta_text.begin(), meta_text.end());

    const double a_ref = sim.reference_cell().shear();
    auto instant = [&] {
        Instant in;
        in.step = sim.steps();
        in.time = sim.time();
        in.gamma = sim.cell().shear() - a_ref;
        in.lambda = loading.lambda();
        in.stage = loading.stage();
        in.A = loading.A();
        in.B = loading.B();
        in.n = loading.params().n;
        in.phi = loading.params().phi;
        return in;
    };
    if (controller) {
        sim.set_pre_integration_hook([&](dem::Simulation& s) {
            timed(phases.controller, [&] { controller->apply(s, loading.B(), loading.B_rate()); });
        });
        // Series IV conditions read the response at particular levels (Table 1).
        if (spec.series == spec::Series::IV) {
            recorder.set_reading_levels(loading.increment().sin_theta,
                                        loading.params().condition == 1);
        }
    }
    // Flushes the partial and describes the state it is at.
    auto flushed_checkpoint = [&] {
        writer->flush();
        store::CheckpointFile f;
        f.version = kStateVersion;
        f.spec_hash = hash;
        f.row_counts = writer->row_counts();
        f.state =
            pack_state(sim.save_state(), {loading.save(),
                                          controller ? controller->save() : std::vector<double>{},
                                          recorder.save(),
                                          meta_part,
                                          {static_cast<double>(experiment_start)}});
        return f;
    };
    auto checkpoint_to = [&](const std::filesystem::path& where) {
        const auto start = Clock::now();
        store::save_checkpoint(where, flushed_checkpoint());
        phases.checkpoints += now_s(start);
    };

    if (prefix_reused) {
        Instant end0 = instant();
        end0.stage = 0;
        recorder.set_baseline_sigma21(recorder.measure_reading_sigma21(sim, end0));
    }
    // gamma_o = 0: the schedule starts inside the increment, so the loop below never sees the
    // uniform stage end and the summary had no baseline (no dsigma21). That stage's end is the
    // reference state: record it as stage 0 and take the baseline from it, as the loop does.
    if (!resume && spec.series == spec::Series::IV && loading.stage() == 1) {
        Instant end0 = instant();
        end0.stage = 0;
        recorder.write_profile(sim, end0, controller ? &*controller : nullptr);
        recorder.set_baseline_sigma21(recorder.last_reading_sigma21());
    }
    // A stored prefix was saved inside a step's iteration, before that step's outputs: record them
    // now, as the run that made the prefix did.
    recorder.set_lambda_end(loading.lambda_end());
    if (!resume || prefix_reused)
        recorder.record_due(sim, instant(), controller ? &*controller : nullptr);
    std::int64_t last_ckpt = sim.steps();
    int stage_before = loading.stage();
    auto last_report = Clock::now();
    std::int64_t last_report_step = sim.steps();
    const auto n_particles = static_cast<double>(sim.size());
    const std::int64_t ckpt_every = spec.numerics.checkpoint_interval;
    const double ke_limit = 1e3 * n_particles;  // p0 D50^2: far above any quasi-static state
    std::int64_t done_steps = 0;

    while (!loading.done()) {
        sim.control().shear_rate = loading.shear_rate();
        try {
            timed(phases.stepping, [&] { sim.step(); });
        } catch (const dem::CellTooSmall& e) {
            // The geometry check above leaves a margin; a cell that still closes on its periodic
            // images (a strongly compacting packing) is the user's, not an internal error.
            throw RunError(std::string(spec::codes::cell_too_small),
                           std::string("/assembly: ") + e.what(), ErrorKind::user);
        }
        ++done_steps;
        loading.advance(sim.dt(), sim.cell().l2());
        if (loading.stage() != stage_before) {
            // End of Series IV's uniform stage: the baseline profile, and a prefix for later
            // branches.
            Instant end0 = instant();
            end0.stage = 0;
            end0.lambda = loading.params().gamma_o;
            recorder.write_profile(sim, end0, controller ? &*controller : nullptr);
            recorder.set_baseline_sigma21(recorder.last_reading_sigma21());
            if (!prefix.empty() && !options.assembly_cache.empty() && !prefix_reused) {
                const auto began = Clock::now();
                store_series_iv_prefix(start.stored_prefix, writer->partial_path(),
                                       flushed_checkpoint());
                phases.checkpoints += now_s(began);
            }
            stage_before = loading.stage();
        }
        recorder.set_lambda_end(loading.lambda_end());
        timed(phases.measurement,
              [&] { recorder.record_due(sim, instant(), controller ? &*controller : nullptr); });
        if (sim.steps() % kPollInterval == 0) {
            const dem::Stress& s = sim.contact_stress();
            if (!std::isfinite(s.s21) || !std::isfinite(s.s22) || sim.kinetic_energy() > ke_limit)
                throw RunError(std::string(spec::codes::blow_up),
                               "the packing blew up at step " + std::to_string(sim.steps()) +
                                   " (kinetic energy " + std::to_string(sim.kinetic_energy()) +
                                   "): lower numerics.time_step_fraction or the loading rate",
                               ErrorKind::user);
            const double dt_wall =
                std::chrono::duration<double>(Clock::now() - last_report).count();
            const double rate_ps =
                dt_wall > 0
                    ? n_particles * static_cast<double>(sim.steps() - last_report_step) / dt_wall
                    : 0.0;
            last_report = Clock::now();
            last_report_step = sim.steps();
            report(loading.stage() == 0 ? "shear" : "increment", loading.fraction(),
                   loading.lambda(), sim.steps() - experiment_start, planned, rate_ps);
            if (control.cancel_requested()) {
                checkpoint_to(ckpt_path);
                throw Cancelled();
            }
        }
        if (ckpt_every > 0 && sim.steps() - last_ckpt >= ckpt_every) {
            checkpoint_to(ckpt_path);
            last_ckpt = sim.steps();
        }
    }
    // The final state is always recorded.
    recorder.write_profile(sim, instant(), controller ? &*controller : nullptr);
    recorder.finish(sim, instant());

    const double wall = now_s(t0);
    const double search = sim.neighbour_search_seconds() - rebuild_s_at_start;
    const nlohmann::json time_breakdown = phases.breakdown(wall, search);
    nlohmann::json summary = summary_of(spec, sim, loading, recorder, a_ref, experiment_start);
    summary["steps_this_attempt"] = done_steps;
    summary["wall_time_s"] = wall;
    summary["time_breakdown_s"] = time_breakdown;
    summary["neighbour_rebuilds_this_attempt"] = sim.neighbour_rebuilds() - rebuilds_at_start;
    summary["assembly_id"] = assembly_id;
    summary["assembly"] = assembly_meta;
    summary["resumed"] = resume.has_value() && !prefix_reused;
    summary["series_iv_prefix_reused"] = prefix_reused;
    summary["spec_hash"] = hash;
    summary["warnings"] = warnings;
    if (accuracy) summary["accuracy"] = accuracy->to_json();  // also in the payload's summary
    if (spec.series == spec::Series::IV) add_series_iv_summary(summary, recorder, loading);
    writer->finalize(wall, sim.steps(), {{"summary", summary.dump()}});
    std::error_code ec;
    std::filesystem::remove(ckpt_path, ec);
    Result r;
    r.summary = summary;
    r.payload = payload;
    r.steps = sim.steps();
    r.wall_time_s = wall;
    return r;
}

}  // namespace demlab::run
