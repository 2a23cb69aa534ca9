#include "run/experiment_run.hpp"

#include <cmath>

#include "run/assembly_source.hpp"
#include "spec/canonical.hpp"
#include "spec/codes.hpp"
#include "store/checkpoint_file.hpp"
#include "version/code_version.hpp"

namespace demlab::run {

namespace {
using Clock = ExperimentRun::Clock;
constexpr int kPollInterval = 200;  // steps between progress reports / cancel polls

double seconds_since(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

template <class Fn>
void timed(double& into, Fn&& fn) {
    const auto began = Clock::now();
    fn();
    into += seconds_since(began);
}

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
}  // namespace

ExperimentRun::ExperimentRun(const nlohmann::json& canonical_spec, spec::ExperimentSpec spec,
                             const Options& options, Control& control, Clock::time_point t0)
    : canonical_spec_(canonical_spec),
      spec_(std::move(spec)),
      options_(options),
      control_(control),
      t0_(t0),
      hash_(spec::spec_hash(canonical_spec)),
      threads_(std::max(1, options.threads > 0 ? options.threads : spec_.numerics.threads)),
      ckpt_path_(checkpoint_path(options)),
      start_began_(Clock::now()),
      start_(find_start(
          canonical_spec, spec_, hash_, options, ckpt_path_, threads_, control,
          [this, reported = std::string()](const std::string& stage, std::int64_t steps) mutable {
              // Every 2,000 steps, and once as a stage begins: a wait for another job's
              // generation polls at step 0 every 50 ms.
              if (stage != reported || (steps > 0 && steps % 2000 == 0)) {
                  report_assembly(stage, steps);
                  reported = stage;
              }
              if (control_.cancel_requested()) throw Cancelled();
          })),
      sim_(*start_.sim) {
    phases_.assembly = seconds_since(start_began_);
    rebuild_s_at_start_ = sim_.neighbour_search_seconds();
    rebuilds_at_start_ = sim_.neighbour_rebuilds();

    // The numerics and controls of the test.
    numerics_ = choose_test_numerics(spec_, sim_);
    if (!start_.resume) apply_test_numerics(spec_, numerics_, sim_);
    loading_.emplace(loading_params(spec_, numerics_.rate), sim_.reference_cell().l2());
    controller_ = make_controller(spec_, *loading_, numerics_, sim_);
    warnings_ = regime_warnings(numerics_, sim_);
    for (const std::string& w : warnings_) control_.on_notice(w);
    planned_ = refuse_unrunnable(spec_, sim_, *loading_, controller_, options_, control_);

    open_payload();
    experiment_start_ = sim_.steps();
    restore_or_write_initial_assembly();
    const std::string meta_text = start_.assembly_meta.dump();
    meta_part_.assign(meta_text.begin(), meta_text.end());
    a_ref_ = sim_.reference_cell().shear();
    install_controller();
    record_start();
}

void ExperimentRun::report_assembly(const std::string& stage, std::int64_t steps) {
    Progress p;
    p.stage = "assembly: " + stage;
    p.step = steps;
    control_.on_progress(p);
}

void ExperimentRun::report_experiment(double rate_ps) {
    Progress p;
    p.stage = loading_->stage() == 0 ? "shear" : "increment";
    p.fraction = loading_->fraction();
    p.strain = loading_->lambda();
    p.step = sim_.steps() - experiment_start_;
    p.planned_steps = planned_;
    p.eta_s = estimate_eta_s(seconds_since(loop_began_), p.fraction, fraction_at_loop_start_);
    p.particle_steps_per_s = rate_ps;
    p.gamma = instant().gamma;
    p.sigma21 = sim_.contact_stress().s21;
    control_.on_progress(p);
}

// A new payload, or the reopened partial (a stored Series IV stage is retagged as this run's).
void ExperimentRun::open_payload() {
    std::optional<store::PayloadWriter>& writer = start_.writer;
    if (!writer) {
        store::RootInfo info{canonical_spec_.dump(),
                             hash_,
                             static_cast<std::int64_t>(spec_.seed),
                             code_version(),
                             std::string(spec::to_string(spec_.series)),
                             ""};
        writer.emplace(store::PayloadWriter::create(options_.payload, info));
    } else if (start_.continues_stored_stage()) {
        writer->set_attribute("/", "spec", canonical_spec_.dump());
        writer->set_attribute("/", "spec_hash", hash_);
    }
    recorder_.emplace(spec_, *writer);
    recorder_->create_tables();
}

// A resumed run takes the loading, controller, recorder and packing back from its state; a new
// one writes the packing it starts from.
void ExperimentRun::restore_or_write_initial_assembly() {
    if (!start_.resume) {
        write_initial_assembly(*start_.writer, sim_, start_.assembly_id, start_.assembly_meta);
        return;
    }
    const UnpackedState& state = start_.state;
    if (state.parts.size() != 5 || state.parts[4].size() != 1)
        throw RunError(std::string(spec::codes::checkpoint_invalid),
                       "checkpoint state is malformed", ErrorKind::system);
    loading_->restore(state.parts[0]);
    if (controller_ && !state.parts[1].empty()) controller_->restore(state.parts[1]);
    recorder_->restore(state.parts[2]);
    if (!state.parts[3].empty()) {
        start_.assembly_meta =
            nlohmann::json::parse(std::string(state.parts[3].begin(), state.parts[3].end()));
        start_.assembly_id = start_.assembly_meta.value("id", "");
    }
    experiment_start_ = static_cast<std::int64_t>(state.parts[4][0]);
    // A point of the uniform stage stored by a request with a smaller gamma_o: its rows so far
    // are judged against this request's end of the stage.
    if (start_.uniform_point_step > 0)
        recorder_->judge_uniform_stage_against(loading_->lambda_end());
    if (start_.prefix_reused) {
        // The stored uniform stage was saved by whichever condition ran first: its increment
        // and its reading levels are that condition's, not this one's.
        loading_->restart_increment();
    }
}

void ExperimentRun::install_controller() {
    if (!controller_) return;
    sim_.set_pre_integration_hook([this](dem::Simulation& s) {
        timed(phases_.controller,
              [&] { controller_->apply(s, loading_->B(), loading_->B_rate()); });
    });
    // Series IV conditions read the response at particular levels (Table 1).
    if (loading_->plan().has_increment_stage()) {
        recorder_->set_reading_levels(loading_->increment().sin_theta,
                                      loading_->params().condition == 1);
    }
}

// The outputs due before the first step.
void ExperimentRun::record_start() {
    if (start_.prefix_reused) {
        Instant end0 = instant();
        end0.stage = 0;
        recorder_->set_baseline_sigma21(recorder_->measure_reading_sigma21(sim_, end0));
    }
    // gamma_o = 0: the schedule starts inside the increment, so the loop never sees the uniform
    // stage end and the summary had no baseline (no dsigma21). That stage's end is the reference
    // state: record it as stage 0 and take the baseline from it, as the loop does.
    if (!start_.resume && loading_->plan().has_increment_stage() &&
        loading_->stage() == loading_->plan().last_stage()) {
        Instant end0 = instant();
        end0.stage = 0;
        recorder_->write_profile(sim_, end0, controller_or_null());
        recorder_->set_baseline_sigma21(recorder_->last_reading_sigma21());
    }
    // A stored prefix was saved inside a step's iteration, before that step's outputs: record
    // them now, as the run that made the prefix did.
    recorder_->set_lambda_end(loading_->lambda_end());
    if (!start_.resume || start_.prefix_reused)
        recorder_->record_due(sim_, instant(), controller_or_null());
}

Instant ExperimentRun::instant() const {
    Instant in;
    in.step = sim_.steps();
    in.time = sim_.time();
    in.gamma = sim_.cell().shear() - a_ref_;
    in.lambda = loading_->lambda();
    in.stage = loading_->stage();
    in.A = loading_->A();
    in.B = loading_->B();
    in.n = loading_->params().n;
    in.phi = loading_->params().phi;
    return in;
}

// Flushes the partial and describes the state it is at.
store::CheckpointFile ExperimentRun::flushed_checkpoint() {
    start_.writer->flush();
    store::CheckpointFile f;
    f.version = kStateVersion;
    f.spec_hash = hash_;
    f.row_counts = start_.writer->row_counts();
    f.state =
        pack_state(sim_.save_state(), {loading_->save(),
                                       controller_ ? controller_->save() : std::vector<double>{},
                                       recorder_->save(),
                                       meta_part_,
                                       {static_cast<double>(experiment_start_)}});
    return f;
}

void ExperimentRun::checkpoint() {
    timed(phases_.checkpoints, [&] { store::save_checkpoint(ckpt_path_, flushed_checkpoint()); });
}

void ExperimentRun::step_loop() {
    last_ckpt_ = sim_.steps();
    stage_before_ = loading_->stage();
    last_report_ = Clock::now();
    last_report_step_ = sim_.steps();
    loop_began_ = last_report_;
    fraction_at_loop_start_ = loading_->fraction();
    const std::int64_t ckpt_every = spec_.numerics.checkpoint_interval;
    while (!loading_->done()) {
        sim_.control().shear_rate = loading_->shear_rate();
        // The schedule as this step will leave it: the loop advances it alike, bit for bit.
        protocol::Loading next = *loading_;
        next.advance(sim_.dt(), sim_.cell().l2());
        // The state after this step is a point of the uniform stage when the step after ends it.
        const bool point_after_step = uniform_point_due_at(next);
        const bool keep_pair_data = point_after_step || pair_data_read_after(next, ckpt_every);
        try {
            timed(phases_.stepping, [&] { sim_.step(keep_pair_data); });
        } catch (const dem::CellTooSmall& e) {
            // The geometry check leaves a margin; a cell that still closes on its periodic
            // images (a strongly compacting packing) is the user's, not an internal error.
            throw RunError(std::string(spec::codes::cell_too_small),
                           std::string("/assembly: ") + e.what(), ErrorKind::user);
        }
        ++done_steps_;
        loading_->advance(sim_.dt(), sim_.cell().l2());
        if (loading_->stage() != stage_before_) end_uniform_stage();
        recorder_->set_lambda_end(loading_->lambda_end());
        timed(phases_.measurement,
              [&] { recorder_->record_due(sim_, instant(), controller_or_null()); });
        if (sim_.steps() % kPollInterval == 0) poll();
        if (ckpt_every > 0 && sim_.steps() - last_ckpt_ >= ckpt_every) {
            checkpoint();
            last_ckpt_ = sim_.steps();
        }
        if (point_after_step) store_uniform_point();
    }
}

// Series IV with a cache: whether the step after `from` ends the uniform stage, so that the state
// at `from` (at the end of a step's outputs, as a checkpoint's) is the last one that this request
// shares with every request of a larger gamma_o.
bool ExperimentRun::uniform_point_due_at(const protocol::Loading& from) const {
    if (start_.uniform_key.empty() || options_.assembly_cache.empty() || from.stage() != 0 ||
        from.done())
        return false;
    protocol::Loading next = from;
    next.advance(sim_.dt(), sim_.cell().l2());
    return next.stage() != from.stage();
}

// Stores the point (unless a request of the same stage already did). A point that cannot be
// stored costs a later request time, not this one its result.
void ExperimentRun::store_uniform_point() {
    const SeriesIvPrefix point = series_iv_uniform_point(
        options_.assembly_cache, start_.uniform_key, sim_.steps() - experiment_start_);
    std::error_code ec;
    if (std::filesystem::exists(point.checkpoint, ec)) return;
    try {
        timed(phases_.checkpoints, [&] {
            store_series_iv_prefix(point, start_.writer->partial_path(), flushed_checkpoint());
        });
    } catch (const std::exception& e) {
        control_.on_notice(std::string("the uniform stage's point was not stored: ") + e.what());
    }
}

// Whether anything reads the per-pair diagnostics (contact forces, slide flags) right after the
// next step, which leaves the schedule at `next`: an output due there, the end of a stage or of
// the run, a checkpoint or a poll (a drain's checkpoint); step_loop adds a point of the uniform
// stage. The other steps leave them out (dem::Simulation::run), which saves visiting the pairs
// that do not touch.
bool ExperimentRun::pair_data_read_after(const protocol::Loading& next,
                                         std::int64_t ckpt_every) const {
    if (next.done() || next.stage() != loading_->stage()) return true;
    const std::int64_t step = sim_.steps() + 1;
    if (step % kPollInterval == 0) return true;
    if (ckpt_every > 0 && step - last_ckpt_ >= ckpt_every) return true;
    return recorder_->due_at(next.lambda(), next.stage());
}

// End of Series IV's uniform stage: the baseline profile, and a prefix for later branches.
void ExperimentRun::end_uniform_stage() {
    Instant end0 = instant();
    end0.stage = 0;
    end0.lambda = loading_->params().gamma_o;
    recorder_->write_profile(sim_, end0, controller_or_null());
    recorder_->set_baseline_sigma21(recorder_->last_reading_sigma21());
    if (!start_.prefix.empty() && !options_.assembly_cache.empty() && !start_.prefix_reused) {
        timed(phases_.checkpoints, [&] {
            store_series_iv_prefix(start_.stored_prefix, start_.writer->partial_path(),
                                   flushed_checkpoint());
        });
    }
    stage_before_ = loading_->stage();
}

// Every kPollInterval steps: a blow-up ends the run, progress is reported, a cancel honoured.
void ExperimentRun::poll() {
    // p0 D50^2: far above any quasi-static state.
    const double ke_limit = 1e3 * static_cast<double>(sim_.size());
    const dem::Stress& s = sim_.contact_stress();
    if (!std::isfinite(s.s21) || !std::isfinite(s.s22) || !(sim_.kinetic_energy() <= ke_limit))
        throw RunError(std::string(spec::codes::blow_up),
                       "the packing blew up at step " + std::to_string(sim_.steps()) +
                           " (kinetic energy " + std::to_string(sim_.kinetic_energy()) +
                           "): lower numerics.time_step_fraction or the loading rate",
                       ErrorKind::user);
    const double dt_wall = seconds_since(last_report_);
    const double rate_ps = dt_wall > 0
                               ? static_cast<double>(sim_.size()) *
                                     static_cast<double>(sim_.steps() - last_report_step_) / dt_wall
                               : 0.0;
    last_report_ = Clock::now();
    last_report_step_ = sim_.steps();
    report_experiment(rate_ps);
    if (control_.cancel_requested()) {
        checkpoint();
        throw Cancelled();
    }
}

Result ExperimentRun::finish() {
    // The final state is always recorded.
    recorder_->write_profile(sim_, instant(), controller_or_null());
    recorder_->finish(sim_, instant());

    const double wall = seconds_since(t0_);
    const double search = sim_.neighbour_search_seconds() - rebuild_s_at_start_;
    const Phases& p = phases_;
    nlohmann::json summary =
        summary_of(spec_, sim_, *loading_, *recorder_, a_ref_, experiment_start_);
    summary["steps_this_attempt"] = done_steps_;
    summary["wall_time_s"] = wall;
    // Stepping includes the neighbour search and the controller hook; they are reported apart.
    summary["time_breakdown_s"] = {
        {"assembly", p.assembly},
        {"forces_and_integration", p.stepping - search - p.controller},
        {"neighbour_search", search},
        {"body_force_controller", p.controller},
        {"measurement_and_output", p.measurement},
        {"checkpoints", p.checkpoints},
        {"other", wall - p.assembly - p.stepping - p.measurement - p.checkpoints},
    };
    summary["neighbour_rebuilds_this_attempt"] = sim_.neighbour_rebuilds() - rebuilds_at_start_;
    summary["assembly_id"] = start_.assembly_id;
    summary["assembly"] = start_.assembly_meta;
    summary["resumed"] = start_.resume.has_value() && !start_.continues_stored_stage();
    summary["series_iv_prefix_reused"] = start_.prefix_reused;
    // Steps of the uniform stage taken from a request with a smaller gamma_o (0: none).
    summary["series_iv_uniform_stage_steps_reused"] = start_.uniform_point_step;
    summary["spec_hash"] = hash_;
    summary["warnings"] = warnings_;
    if (numerics_.accuracy) summary["accuracy"] = numerics_.accuracy->to_json();
    if (loading_->plan().has_increment_stage())
        add_series_iv_summary(summary, *recorder_, *loading_);
    start_.writer->finalize(wall, sim_.steps(), {{"summary", summary.dump()}});
    std::error_code ec;
    std::filesystem::remove(ckpt_path_, ec);
    Result r;
    r.summary = summary;
    r.payload = options_.payload;
    r.steps = sim_.steps();
    r.wall_time_s = wall;
    return r;
}

}  // namespace demlab::run
