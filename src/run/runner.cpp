#include "run/runner.hpp"

#include <chrono>
#include <cmath>
#include <cstring>

#include "protocol/body_force_controller.hpp"
#include "protocol/loading.hpp"
#include "run/accuracy.hpp"
#include "run/assembly_source.hpp"
#include "run/recorder.hpp"
#include "spec/canonical.hpp"
#include "spec/codes.hpp"
#include "spec/experiment_spec.hpp"
#include "spec/sha256.hpp"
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

// Checkpoint state: DEM bytes followed by the loading, controller and recorder vectors.
std::vector<std::byte> pack(const std::vector<std::byte>& dem,
                            const std::vector<std::vector<double>>& parts) {
    std::vector<std::byte> out;
    auto put_u64 = [&](std::uint64_t v) {
        const auto* p = reinterpret_cast<const std::byte*>(&v);
        out.insert(out.end(), p, p + 8);
    };
    put_u64(dem.size());
    out.insert(out.end(), dem.begin(), dem.end());
    put_u64(parts.size());
    for (const auto& v : parts) {
        put_u64(v.size());
        const auto* p = reinterpret_cast<const std::byte*>(v.data());
        out.insert(out.end(), p, p + v.size() * sizeof(double));
    }
    return out;
}

struct Unpacked {
    std::vector<std::byte> dem;
    std::vector<std::vector<double>> parts;
};

Unpacked unpack(const std::vector<std::byte>& in) {
    std::size_t pos = 0;
    auto get_u64 = [&] {
        if (in.size() - pos < 8) throw std::runtime_error("checkpoint state truncated");
        std::uint64_t v;
        std::memcpy(&v, in.data() + pos, 8);
        pos += 8;
        return v;
    };
    Unpacked u;
    const auto n = get_u64();
    if (in.size() - pos < n) throw std::runtime_error("checkpoint state truncated");
    u.dem.assign(in.begin() + static_cast<std::ptrdiff_t>(pos),
                 in.begin() + static_cast<std::ptrdiff_t>(pos + n));
    pos += n;
    const auto parts = get_u64();
    for (std::uint64_t k = 0; k < parts; ++k) {
        const auto len = get_u64();
        if ((in.size() - pos) / sizeof(double) < len)
            throw std::runtime_error("checkpoint state truncated");
        std::vector<double> v(len);
        if (len > 0)
            std::memcpy(v.data(), in.data() + pos, len * sizeof(double));  // empty: no pointer
        pos += len * sizeof(double);
        u.parts.push_back(std::move(v));
    }
    return u;
}

protocol::Series to_protocol(spec::Series s) {
    switch (s) {
        case spec::Series::I:
            return protocol::Series::I;
        case spec::Series::II:
            return protocol::Series::II;
        case spec::Series::III:
            return protocol::Series::III;
        case spec::Series::IV:
            return protocol::Series::IV;
    }
    return protocol::Series::I;
}

protocol::LoadingParams loading_params(const spec::ExperimentSpec& spec, double rate) {
    protocol::LoadingParams p;
    p.series = to_protocol(spec.series);
    p.rate = rate;
    p.gamma_max = spec.loading.gamma_max.value_or(0.0);
    p.n = spec.loading.n.value_or(1);
    p.phi = spec.loading.phi.value_or(0.0);
    p.gamma_o = spec.loading.gamma_o.value_or(0.0);
    p.condition = spec.loading.condition.value_or(1);
    if (spec.loading.increment) {
        p.sign = spec.loading.increment->sign.value_or(1);
        p.size = spec.loading.increment->size;
        p.gradient_ratio = spec.loading.increment->gradient_ratio.value_or(0.4);
        p.hold = spec.loading.increment->hold;
        p.uniform_control = spec.loading.increment->uniform_control;
    }
    return p;
}

// Series IV branches from a stored uniform stage: the key is the spec without the increment.
std::string prefix_key(const nlohmann::json& canonical) {
    nlohmann::json c = canonical;
    c["loading"].erase("condition");
    c["loading"].erase("increment");
    c.erase("label");
    c["numerics"].erase("threads");
    // The code version is part of the key: a branch must equal a run from scratch of this build.
    return spec::sha256_hex(std::string("series-iv-prefix-1:") + code_version() + ":" + c.dump());
}

double now_s(Clock::time_point t0) {
    return std::chrono::duration<double>(Clock::now() - t0).count();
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

    // ---- initial state: a matching checkpoint, a stored Series IV prefix, or a fresh start ----
    std::optional<store::CheckpointFile> resume;
    if (options.resume) {
        try {
            resume = store::load_checkpoint(ckpt_path);
            if (resume && (resume->spec_hash != hash || resume->version != kStateVersion))
                resume.reset();
        } catch (const store::Error&) {
            resume.reset();  // torn or corrupt: start again
        }
    }
    bool prefix_reused = false;
    const std::string prefix = spec.series == spec::Series::IV ? prefix_key(canonical_spec) : "";
    const auto prefix_ckpt = options.assembly_cache / ("prefix-" + prefix + ".ckpt");
    const auto prefix_h5 = options.assembly_cache / ("prefix-" + prefix + ".h5");
    if (!resume && !prefix.empty() && !options.assembly_cache.empty() &&
        std::filesystem::exists(prefix_ckpt) &&
        std::filesystem::exists(store::partial_path_for(prefix_h5))) {
        try {
            resume = store::load_checkpoint(prefix_ckpt);
            if (resume && resume->version != kStateVersion)
                throw std::runtime_error("stored prefix has an older state layout");
            std::filesystem::copy_file(store::partial_path_for(prefix_h5),
                                       store::partial_path_for(payload),
                                       std::filesystem::copy_options::overwrite_existing);
            prefix_reused = resume.has_value();
        } catch (const std::exception&) {
            resume.reset();
        }
    }

    std::optional<PreparedAssembly> prepared;
    std::optional<dem::Simulation> sim_holder;
    std::optional<store::PayloadWriter> writer;
    std::string assembly_id;
    nlohmann::json assembly_meta;
    Unpacked state;
    if (resume) {
        try {
            writer.emplace(store::PayloadWriter::reopen(payload, resume->row_counts));
            state = unpack(resume->state);
            sim_holder.emplace(dem::Simulation::restore_state(state.dem, threads));
        } catch (const std::exception& e) {
            control.on_notice(std::string("checkpoint not used, starting again: ") + e.what());
            writer.reset();
            sim_holder.reset();
            resume.reset();
            prefix_reused = false;
        }
    }
    const double assembly_start_s = now_s(t0);
    if (!resume) {
        prepared.emplace(prepare_assembly(
            spec, options.assembly_cache, threads,
            [&](const std::string& stage, std::int64_t steps) {
                if (steps % 2000 == 0) report("assembly: " + stage, 0.0, 0.0, steps, 0, 0.0);
                if (control.cancel_requested()) throw Cancelled();
            },
            options.max_particles));
        assembly_id = prepared->id;
        assembly_meta = prepared->metadata;
        sim_holder.emplace(std::move(prepared->sim));
    }
    dem::Simulation& sim = *sim_holder;
    // Where a run's time goes (issue: model only what a scene needs): wall seconds per phase.
    struct Phases {
        double assembly = 0, stepping = 0, controller = 0, measurement = 0, checkpoints = 0;
    } phases;
    phases.assembly = now_s(t0) - assembly_start_s;
    const double rebuild_s_at_start = sim.neighbour_search_seconds();
    const std::int64_t rebuilds_at_start = sim.neighbour_rebuilds();
    auto timed = [](double& into, auto&& fn) {
        const auto start = Clock::now();
        fn();
        into += now_s(start);
    };

    // ---- numerics and controls of the test ----
    const double p0 = 1.0;
    const double sigma22 = spec.loading.sigma22 * p0;
    // With an accuracy target (validation refuses a rate or time step given alongside it) the
    // calibration picks both; otherwise the canonical spec holds them.
    std::optional<AccuracyChoice> accuracy;
    if (spec.accuracy) accuracy = choose_for_accuracy(spec.accuracy->sigma21_abs, spec.series);
    const double inertial =
        accuracy ? accuracy->setting.inertial_number : spec.loading.inertial_number.value_or(1e-4);
    const double rate = spec.loading.strain_rate && !accuracy
                            ? *spec.loading.strain_rate
                            : inertial * std::sqrt(std::abs(sigma22));  // d = rho = 1
    const double m_d50 = M_PI * 0.25;
    const double t_c = std::sqrt(m_d50 / sim.contact_law().kn);
    if (!resume) {
        dem::ContactLaw law = sim.contact_law();
        law.friction = spec.material.friction;
        law.normal_damping = spec.numerics.viscous_damping;
        law.lammps_conventions = false;
        sim.set_contact_law(law);
        sim.set_local_damping(accuracy ? accuracy->setting.local_damping
                                       : spec.numerics.local_damping.value());
        const double tsf = accuracy ? accuracy->setting.time_step_fraction
                                    : spec.numerics.time_step_fraction.value();
        try {
            sim.set_time_step(tsf * sim.contact_time());
        } catch (const std::invalid_argument& e) {
            throw RunError(std::string(spec::codes::unstable_time_step),
                           std::string("/numerics/time_step_fraction: ") + e.what(),
                           ErrorKind::user);
        }
        dem::CellControl& c = sim.control();
        c.isotropic = false;
        c.mode11 = dem::AxisMode::fixed;
        c.mode22 = dem::AxisMode::stress;
        c.target22 = sigma22;
        c.shear_mode = dem::AxisMode::rate;
        c.shear_rate = 0.0;
        c.gain = servo_gain_per_step(spec.numerics.servo_gain, tsf);
        c.max_rate = 10.0 * rate;
    }
    protocol::Loading loading(loading_params(spec, rate), sim.reference_cell().l2());
    std::optional<protocol::BodyForceController> controller;
    if (loading.constrained()) {
        const auto& bf = spec.numerics.body_force;
        protocol::ControllerParams cp;
        cp.law = bf.law == spec::BodyForceLaw::pid ? protocol::ControlLaw::pid
                                                   : protocol::ControlLaw::projection;
        cp.node_spacing = bf.node_spacing;
        cp.tracking_strain = bf.tracking_strain;
        cp.omega_c = bf.omega_c;
        cp.zeta = bf.zeta;
        cp.integral = bf.integral;
        cp.update_interval = bf.update_interval;
        controller.emplace(cp, t_c, sim.reference_cell().l2(), rate);
        controller->set_profile(loading.params().n, loading.params().phi);
    }
    // Where the run leaves the quasi-static regime the experiments assume, say so (the run goes
    // on: a rate or stiffness study may want it). I = 0.1 gave an affine, uncontrolled run
    // (sigma22 off by 39 %, sigma21 0.9999 p0), kn/p0 = 10 mean overlaps of 5.5 % of D50.
    std::vector<std::string> warnings;
    {
        const double inertial_now = rate / std::sqrt(std::abs(sigma22));  // d = rho = 1
        char buf[256];
        if (inertial_now > 1e-3) {
            std::snprintf(buf, sizeof buf,
                          "/loading/rate: inertial number %.3g is above 1e-3, outside the "
                          "quasi-static regime: stresses and the constraint depend on the rate",
                          inertial_now);
            warnings.emplace_back(buf);
        }
        const double kn_p0 = sim.contact_law().kn / std::abs(sigma22);
        if (kn_p0 < 100.0) {
            std::snprintf(buf, sizeof buf,
                          "/material/stiffness: kn/p0 = %.3g gives mean overlaps of ~%.2g D50 "
                          "(the paper's 0.0011): the disks are far from rigid",
                          kn_p0, 0.82 / kn_p0);
            warnings.emplace_back(buf);
        }
        for (const std::string& w : warnings) control.on_notice(w);
    }
    // What only the packing can tell, refused before the first step (escaping the loop as an
    // std::invalid_argument, the daemon filed it as an internal error and retried it).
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
        // The initial packing, by particle id.
        const std::size_t n = sim.size();
        std::vector<double> x(n), y(n), r(n);
        for (std::size_t i = 0; i < n; ++i) {
            const auto k = static_cast<std::size_t>(sim.ids()[i]);
            x[k] = sim.position(i).x;
            y[k] = sim.position(i).y;
            r[k] = sim.radius(i);
        }
        writer->write_array("/assembly/x", x, {n},
                            {"D50", "initial x1 of each disk centre, by particle id"});
        writer->write_array("/assembly/y", y, {n},
                            {"D50", "initial x2 of each disk centre, by particle id"});
        writer->write_array("/assembly/r", r, {n}, {"D50", "disk radius, by particle id"});
        writer->set_attribute("/assembly", "id", assembly_id);
        writer->set_attribute("/assembly", "metadata", assembly_meta.dump());
        writer->set_attribute("/assembly", "l1", sim.cell().l1());
        writer->set_attribute("/assembly", "l2", sim.cell().l2());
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
    auto checkpoint_to = [&](const std::filesystem::path& where) {
        const auto start = Clock::now();
        writer->flush();
        store::CheckpointFile f;
        f.version = kStateVersion;
        f.spec_hash = hash;
        f.row_counts = writer->row_counts();
        f.state = pack(sim.save_state(), {loading.save(),
                                          controller ? controller->save() : std::vector<double>{},
                                          recorder.save(),
                                          meta_part,
                                          {static_cast<double>(experiment_start)}});
        store::save_checkpoint(where, f);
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
                checkpoint_to(prefix_ckpt);
                std::filesystem::copy_file(writer->partial_path(),
                                           store::partial_path_for(prefix_h5),
                                           std::filesystem::copy_options::overwrite_existing);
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
    // Stepping includes the neighbour search and the controller hook; they are reported apart.
    const nlohmann::json time_breakdown = {
        {"assembly", phases.assembly},
        {"forces_and_integration", phases.stepping - search - phases.controller},
        {"neighbour_search", search},
        {"body_force_controller", phases.controller},
        {"measurement_and_output", phases.measurement},
        {"checkpoints", phases.checkpoints},
        {"other",
         wall - phases.assembly - phases.stepping - phases.measurement - phases.checkpoints},
    };
    const dem::Stress& s = sim.contact_stress();
    nlohmann::json summary = {
        {"series", std::string(spec::to_string(spec.series))},
        {"particles", sim.size()},
        {"steps", sim.steps() - experiment_start},
        {"steps_this_attempt", done_steps},
        {"wall_time_s", wall},
        {"time_breakdown_s", time_breakdown},
        {"neighbour_rebuilds_this_attempt", sim.neighbour_rebuilds() - rebuilds_at_start},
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
        {"assembly_id", assembly_id},
        {"assembly", assembly_meta},
        {"resumed", resume.has_value() && !prefix_reused},
        {"series_iv_prefix_reused", prefix_reused},
        {"code_version", code_version()},
        {"spec_hash", hash},
    };
    summary["warnings"] = warnings;
    if (accuracy) summary["accuracy"] = accuracy->to_json();  // also in the payload's summary
    if (spec.series == spec::Series::IV) {
        const double after = recorder.last_reading_sigma21();
        summary["reading_sigma21_after"] = after;
        summary["increment_peak_strain"] = loading.increment_peak_strain();
        const double baseline = recorder.baseline_sigma21();
        if (std::isfinite(baseline)) {
            summary["reading_sigma21_baseline"] = baseline;
            summary["dsigma21"] = after - baseline;
        }
    }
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
