#include "run/recorder.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "measure/bin_average.hpp"
#include "measure/profiles.hpp"

namespace demlab::run {

namespace {
using store::Meta;

// One dataset per quantity: (name, units, description).
struct Column {
    const char* name;
    const char* units;
    const char* description;
};

constexpr Column kTimeseries[] = {
    {"step", "1", "DEM step of the row"},
    {"time", "D50 sqrt(rho/p0)", "simulated time"},
    {"gamma", "1", "cell shear strain since the reference state, A - A_ref"},
    {"lambda", "1",
     "driving measure of the loading (gamma, peak strain Gamma, or increment fraction)"},
    {"stage", "1", "loading stage (Series IV: 0 uniform, 1 increment)"},
    {"A", "1", "imposed uniform shear A of U1 = A x2 + B cos(2 pi n x2/l2 - phi)"},
    {"B", "D50", "imposed sinusoid amplitude B"},
    {"l2", "D50", "cell height"},
    {"volumetric_strain", "1", "ln(area / reference area), dilation positive"},
    {"sigma11", "p0", "cell stress (contacts, Love-Weber), tension positive"},
    {"sigma12", "p0", "cell stress (1/A) sum d1 f2"},
    {"sigma21", "p0", "cell stress (1/A) sum d2 f1: shear traction on horizontal planes"},
    {"sigma22", "p0", "cell stress sigma22 (servo target)"},
    {"kinetic_energy", "p0 D50^2", "kinetic energy of the fluctuation velocities"},
    {"unbalanced_force", "1", "mean |net force| / mean contact force"},
    {"coordination", "1", "2 contacts / particles"},
    {"coordination_no_rattlers", "1", "coordination without particles of < 2 contacts (peeled)"},
    {"sliding_fraction", "1", "fraction of contacts at the Coulomb limit"},
    {"mean_overlap", "D50", "mean contact overlap"},
    {"max_overlap", "D50", "largest contact overlap"},
    {"tracking_error", "1",
     "max over slices |mean u1 - U1| / (|A| l2 + |B|), u1 relative to the cell's affine map"},
    {"tracking_error_nodes", "1",
     "the same at the body-force controller's nodes (hat-weighted means, spacing ~1 D50), the "
     "scale the constraint holds"},
    {"body_force_net", "p0 D50", "sum of the horizontal body forces (zero by construction)"},
};

constexpr Column kProfiles2d[] = {
    {"x2", "D50", "slice centre height"},
    {"u1", "D50", "mass-weighted mean horizontal displacement from the reference"},
    {"u2", "D50", "mass-weighted mean vertical displacement from the reference"},
    {"u1_fluct", "D50", "mean u1 relative to the cell's affine map"},
    {"u1_fluct_target", "D50",
     "slice mean of the imposed B cos(2 pi n x2/l2 - phi): sinc(pi n / slices) times its centre "
     "value"},
    {"gamma_imposed", "1",
     "slice mean of the imposed gamma = A - B k sin(theta), k = 2 pi n / l2: sinc(pi n / slices) "
     "times the B term's centre value, the average that the slice's strip stress is"},
    {"gamma_p_imposed", "1/D50", "slice mean of the imposed gamma' = -B k^2 cos(theta)"},
    {"gamma_pp_imposed", "1/D50^2", "slice mean of the imposed gamma'' = B k^3 sin(theta)"},
    {"gamma_measured", "1", "A + central difference of the slices' mean u1_fluct"},
    {"gamma_p_measured", "1/D50", "central second difference of u1_fluct"},
    {"gamma_pp_measured", "1/D50^2", "central third difference of u1_fluct"},
    {"dilation_measured", "1",
     "vertical strain du2/dx2: the cell's 1 - l2_ref/l2 plus the central difference of the "
     "slices' mean u2 about the cell's affine map (continuous across the periodic seam)"},
    {"sigma21_strip", "p0", "Bagi particle form over the slice (thin horizontal region)"},
    {"sigma21_surface", "p0", "traction across the slice's lower boundary (surface form)"},
    {"body_force", "p0/D50", "horizontal body force per unit area in the slice"},
    {"rotation_mean", "rad", "mean particle rotation since the reference (counter-clockwise +)"},
    {"rotation_std", "rad", "standard deviation of particle rotations"},
    {"spin_std", "rad/time", "standard deviation of particle spins"},
    {"count", "1", "particles in the slice"},
};

double imposed_u(double B, int n, double phi, double s) {
    return B * std::cos(2.0 * M_PI * n * s - phi);
}

// The target as a slice measures it: the mean of the imposed profile over the slice.
double imposed_slice_mean(double B, int n, double phi, double s, int slices) {
    return measure::box_average_factor(n, slices) * imposed_u(B, n, phi, s);
}
}  // namespace

namespace {
VoidCellMark mark(const Instant& now) { return {now.step, now.gamma, now.lambda, now.stage}; }
}  // namespace

Recorder::Recorder(const spec::ExperimentSpec& spec, store::PayloadWriter& writer)
    : spec_(spec),
      w_(writer),
      keeps_uniform_rows_(protocol::series_plan(spec.series).has_increment_stage()),
      voids_(spec.outputs.void_cell_increment) {}

void Recorder::create_tables() {
    for (const Column& c : kTimeseries)
        w_.create_table(std::string("/timeseries/") + c.name, 1, Meta{c.units, c.description});
    const auto slices = static_cast<hsize_t>(spec_.outputs.slices);
    w_.create_table("/profiles/step", 1, {"1", "DEM step of the profile row"});
    w_.create_table("/profiles/gamma", 1, {"1", "cell shear since the reference at the row"});
    w_.create_table("/profiles/lambda", 1, {"1", "driving measure at the row"});
    w_.create_table("/profiles/stage", 1, {"1", "loading stage at the row"});
    w_.create_table("/profiles/B", 1, {"D50", "imposed amplitude B at the row"});
    for (const Column& c : kProfiles2d)
        w_.create_table(std::string("/profiles/") + c.name, slices, Meta{c.units, c.description});
}

bool Recorder::record_due(const dem::Simulation& sim, const Instant& now,
                          const protocol::BodyForceController* controller, bool force_profile) {
    if (now.stage != last_stage_) {  // each stage indexes its outputs from zero
        last_stage_ = now.stage;
        next_timeseries_ = next_profile_ = 0.0;
    }
    bool wrote = false;
    if (timeseries_due(now.lambda)) {
        write_timeseries(sim, now, controller);
        while (next_timeseries_ <= now.lambda + kDueEps)
            next_timeseries_ += spec_.outputs.timeseries_interval;
        wrote = true;
    }
    if (force_profile || profile_due(now.lambda)) {
        write_profile(sim, now, controller);
        while (next_profile_ <= now.lambda + kDueEps)
            next_profile_ += spec_.outputs.profile_interval;
        wrote = true;
    }
    if (voids_.due(mark(now))) {
        voids_.finish(sim, mark(now), w_);
        wrote = true;
    }
    while (snapshot_due(now.lambda, now.stage)) {
        write_snapshot(sim, now, static_cast<int>(next_snapshot_));
        ++next_snapshot_;
        wrote = true;
    }
    return wrote;
}

// record_due's tests, one place for both.
bool Recorder::timeseries_due(double lambda) const { return lambda + kDueEps >= next_timeseries_; }
bool Recorder::profile_due(double lambda) const { return lambda + kDueEps >= next_profile_; }
bool Recorder::snapshot_due(double lambda, int stage) const {
    const auto& snaps = spec_.outputs.snapshots;
    return stage == 0 && next_snapshot_ < snaps.size() && lambda + kDueEps >= snaps[next_snapshot_];
}

bool Recorder::due_at(double lambda, int stage) const {
    if (stage != last_stage_) return true;  // the outputs of a new stage start at once
    return timeseries_due(lambda) || profile_due(lambda) || voids_.due({0, 0.0, lambda, stage}) ||
           snapshot_due(lambda, stage);
}

void Recorder::write_timeseries(const dem::Simulation& sim, const Instant& now,
                                const protocol::BodyForceController* controller) {
    const dem::Stress& s = sim.contact_stress();
    const dem::ContactStats st = sim.contact_stats();
    const dem::Cell& ref = sim.reference_cell();
    // Tracking error of the constraint at the RVE (slice) scale.
    double tracking = 0.0, nodes = 0.0;
    if (controller) {
        const measure::SliceFluctuations p =
            measure::measure_slice_fluctuations(sim, spec_.outputs.slices);
        const double amp = std::abs(now.A) * sim.cell().l2() + std::abs(now.B);
        // Relative to the packing's mean displacement: a rigid translation is not an error.
        double mass = 0.0, mean = 0.0;
        for (int k = 0; k < p.slices; ++k) {
            mass += p.count[k];
            mean += p.count[k] * p.u1_fluct[k];
        }
        mean /= mass;
        double worst = 0.0;
        for (int k = 0; k < p.slices; ++k)
            worst = std::max(worst, std::abs(p.u1_fluct[k] - mean -
                                             imposed_slice_mean(now.B, now.n, now.phi,
                                                                p.centre[k] / p.l2, p.slices)));
        tracking = amp > 0.0 ? worst / amp : 0.0;
        nodes = amp > 0.0 ? controller->node_tracking_error(sim, now.B) / amp : 0.0;
        if (judged(now.lambda, lambda_end_)) {
            max_tracking_error_ = std::max(max_tracking_error_, tracking);
            max_node_tracking_error_ = std::max(max_node_tracking_error_, nodes);
        }
        if (keeps_uniform_rows_ && now.stage == 0)
            uniform_rows_.insert(uniform_rows_.end(), {now.lambda, tracking, nodes});
        last_tracking_error_ = tracking;
        last_node_tracking_error_ = nodes;
    }
    const double values[] = {
        static_cast<double>(now.step),
        now.time,
        now.gamma,
        now.lambda,
        static_cast<double>(now.stage),
        now.A,
        now.B,
        sim.cell().l2(),
        std::log(sim.cell().area() / ref.area()),
        s.s11,
        s.s12,
        s.s21,
        s.s22,
        sim.kinetic_energy(),
        sim.unbalanced_force_ratio(),
        st.coordination,
        st.coordination_no_rattlers,
        st.contacts > 0 ? static_cast<double>(st.sliding) / static_cast<double>(st.contacts) : 0.0,
        st.mean_overlap,
        st.max_overlap,
        tracking,
        nodes,
        controller ? controller->net_force() : 0.0,
    };
    static_assert(std::size(values) == std::size(kTimeseries));
    for (std::size_t k = 0; k < std::size(values); ++k)
        w_.append_row(std::string("/timeseries/") + kTimeseries[k].name, std::span(&values[k], 1));
    if (s.s21 > peak_sigma21_) {
        peak_sigma21_ = s.s21;
        gamma_at_peak_ = now.gamma;
    }
}

double Recorder::reading_sigma21(const measure::SliceProfiles& p, const Instant& now) const {
    // Reading levels of a Series IV condition: the slices within half a slice of them.
    const int m = p.slices;
    const double k = 2.0 * M_PI * now.n / p.l2;
    double sum = 0.0;
    int count = 0;
    for (int i = 0; i < m; ++i) {
        const double th = k * p.centre[i] - now.phi;
        if (reading_all_ || protocol::on_reading_level(th, reading_sin_, M_PI * now.n / m)) {
            sum += p.sigma21_strip[i];
            ++count;
        }
    }
    return count ? sum / count : 0.0;
}

double Recorder::measure_reading_sigma21(const dem::Simulation& sim, const Instant& now) const {
    return reading_sigma21(measure::measure_slices(sim, spec_.outputs.slices), now);
}

void Recorder::write_profile(const dem::Simulation& sim, const Instant& now,
                             const protocol::BodyForceController* /*controller*/) {
    const int m = spec_.outputs.slices;
    const measure::SliceProfiles p = measure::measure_slices(sim, m);
    max_slab_residual_ = std::max(max_slab_residual_, p.slab_residual_max);
    const double l2 = p.l2, h = l2 / m;
    const double k = 2.0 * M_PI * now.n / l2;
    std::vector<std::vector<double>> rows(std::size(kProfiles2d), std::vector<double>(m));
    auto wrap = [m](int i) { return ((i % m) + m) % m; };
    // The imposed strain and its gradients as slice means, like the strip stress they are read
    // against: at a gamma' = 0 slice the centre value exceeds the mean by 1 / sinc(k h / 2), which
    // biased a slice's G' = sigma21 / gamma and so B2 by about +G h^2 / 24.
    const double box = measure::box_average_factor(now.n, m);
    for (int i = 0; i < m; ++i) {
        const double x2 = p.centre[i];
        const double th = k * x2 - now.phi;
        const double du1 = (p.u1_fluct[wrap(i + 1)] - p.u1_fluct[wrap(i - 1)]) / (2 * h);
        const double d2u1 =
            (p.u1_fluct[wrap(i + 1)] - 2 * p.u1_fluct[i] + p.u1_fluct[wrap(i - 1)]) / (h * h);
        const double d3u1 = (p.u1_fluct[wrap(i + 2)] - 2 * p.u1_fluct[wrap(i + 1)] +
                             2 * p.u1_fluct[wrap(i - 1)] - p.u1_fluct[wrap(i - 2)]) /
                            (2 * h * h * h);
        const double vals[] = {x2,
                               p.u1[i],
                               p.u2[i],
                               p.u1_fluct[i],
                               imposed_slice_mean(now.B, now.n, now.phi, x2 / l2, m),
                               now.A - box * now.B * k * std::sin(th),
                               -box * now.B * k * k * std::cos(th),
                               box * now.B * k * k * k * std::sin(th),
                               now.gamma + du1,
                               d2u1,
                               d3u1,
                               p.dilation[i],
                               p.sigma21_strip[i],
                               p.sigma21_surface[i],
                               p.body_force[i],
                               p.rotation_mean[i],
                               p.rotation_std[i],
                               p.spin_std[i],
                               p.count[i]};
        static_assert(std::size(vals) == std::size(kProfiles2d));
        for (std::size_t q = 0; q < std::size(vals); ++q) rows[q][i] = vals[q];
    }
    last_reading_sigma21_ = reading_sigma21(p, now);
    const double scalars[] = {static_cast<double>(now.step), now.gamma, now.lambda,
                              static_cast<double>(now.stage), now.B};
    const char* names[] = {"step", "gamma", "lambda", "stage", "B"};
    for (int q = 0; q < 5; ++q)
        w_.append_row(std::string("/profiles/") + names[q], std::span(&scalars[q], 1));
    for (std::size_t q = 0; q < std::size(kProfiles2d); ++q)
        w_.append_row(std::string("/profiles/") + kProfiles2d[q].name, rows[q]);
}

void Recorder::finish(const dem::Simulation& sim, const Instant& now) {
    voids_.finish(sim, mark(now), w_);
}

void Recorder::write_snapshot(const dem::Simulation& sim, const Instant& now, int index) {
    if (spec_.outputs.void_cells) {
        // Snapshots closer than the increment cut the previous one short (its attribute
        // `increment` says by how much).
        voids_.finish(sim, mark(now), w_);
        voids_.start(sim, mark(now), index);
    }
    char group[32];
    std::snprintf(group, sizeof group, "/snapshots/%04d", index);
    const std::string g(group);
    const std::size_t n = sim.size();
    std::vector<double> x(n), y(n), r(n), u1(n), u2(n), rot(n), bx;
    std::vector<std::int32_t> id(n);
    const bool body = spec_.outputs.body_forces && sim.body_forces_enabled();
    if (body) bx.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
        const auto k = static_cast<std::size_t>(sim.ids()[i]);
        const dem::Vec2 p = sim.position(i), u = sim.displacement(i);
        id[k] = sim.ids()[i];
        x[k] = p.x;
        y[k] = p.y;
        r[k] = sim.radius(i);
        u1[k] = u.x;
        u2[k] = u.y;
        rot[k] = sim.rotation_from_reference(i);
        if (body) bx[k] = sim.body_force_x()[i];
    }
    w_.write_array(g + "/id", id, {n}, {"1", "particle id (rows of every snapshot dataset)"});
    w_.write_array(g + "/x", x, {n}, {"D50", "x1 of the disk centre (wrapped into the cell)"});
    w_.write_array(g + "/y", y, {n}, {"D50", "x2 of the disk centre (wrapped into the cell)"});
    w_.write_array(g + "/r", r, {n}, {"D50", "disk radius"});
    w_.write_array(g + "/u1", u1, {n},
                   {"D50", "horizontal displacement from the reference (unwrapped)"});
    w_.write_array(g + "/u2", u2, {n},
                   {"D50", "vertical displacement from the reference (unwrapped)"});
    w_.write_array(g + "/rotation", rot, {n},
                   {"rad", "rotation since the reference, counter-clockwise +"});
    if (body)
        w_.write_array(g + "/body_force", bx, {n},
                       {"p0 D50", "horizontal body force b1 on the particle"});
    if (spec_.outputs.contact_forces) {
        const auto cf = sim.contact_forces();
        const std::size_t c = cf.size();
        std::vector<std::int32_t> ci(c), cj(c);
        std::vector<double> fn(c), ft(c), nx(c), ny(c);
        for (std::size_t q = 0; q < c; ++q) {
            ci[q] = cf[q].id_i;
            cj[q] = cf[q].id_j;
            fn[q] = cf[q].fn;
            ft[q] = cf[q].ft;
            nx[q] = cf[q].nx;
            ny[q] = cf[q].ny;
        }
        w_.write_array(g + "/contacts/i", ci, {c}, {"1", "particle id of the first disk"});
        w_.write_array(g + "/contacts/j", cj, {c}, {"1", "particle id of the second disk"});
        w_.write_array(g + "/contacts/fn", fn, {c},
                       {"p0 D50", "normal force (compressive +) on i"});
        w_.write_array(g + "/contacts/ft", ft, {c},
                       {"p0 D50", "tangential force on i along t = (-ny, nx)"});
        w_.write_array(g + "/contacts/nx", nx, {c}, {"1", "unit normal from i to j, x1"});
        w_.write_array(g + "/contacts/ny", ny, {c}, {"1", "unit normal from i to j, x2"});
    }
    w_.set_attribute(g, "gamma", now.gamma);
    w_.set_attribute(g, "lambda", now.lambda);
    w_.set_attribute(g, "step", static_cast<std::int64_t>(now.step));
    // The cell the wrapped x, y live in (basis (l1, 0), (offset, l2)): exporters need it to
    // write a periodic box, and the time series may not have a row at this step.
    const dem::Cell& cell = sim.cell();
    w_.set_attribute(g, "l1", cell.l1());
    w_.set_attribute(g, "l2", cell.l2());
    w_.set_attribute(g, "shear", cell.shear());
    w_.set_attribute(g, "offset", cell.offset());
}

void Recorder::judge_uniform_stage_against(double lambda_end) {
    if (last_stage_ != 0)
        throw std::logic_error("Recorder::judge_uniform_stage_against: the stage is over");
    max_tracking_error_ = max_node_tracking_error_ = 0.0;
    for (std::size_t i = 0; i + 2 < uniform_rows_.size(); i += 3) {
        if (!judged(uniform_rows_[i], lambda_end)) continue;
        max_tracking_error_ = std::max(max_tracking_error_, uniform_rows_[i + 1]);
        max_node_tracking_error_ = std::max(max_node_tracking_error_, uniform_rows_[i + 2]);
    }
}

std::vector<double> Recorder::save() const {
    std::vector<double> s = {next_timeseries_,
                             next_profile_,
                             static_cast<double>(last_stage_),
                             static_cast<double>(next_snapshot_),
                             peak_sigma21_,
                             gamma_at_peak_,
                             max_tracking_error_,
                             max_slab_residual_,
                             last_reading_sigma21_,
                             baseline_sigma21_,
                             max_node_tracking_error_,
                             static_cast<double>(uniform_rows_.size())};
    s.insert(s.end(), uniform_rows_.begin(), uniform_rows_.end());
    const std::vector<double> v = voids_.save();  // empty unless an increment is pending
    s.insert(s.end(), v.begin(), v.end());
    return s;
}

void Recorder::restore(std::span<const double> s) {
    if (s.size() < 12) throw std::runtime_error("recorder checkpoint has the wrong size");
    next_timeseries_ = s[0];
    next_profile_ = s[1];
    last_stage_ = static_cast<int>(s[2]);
    next_snapshot_ = static_cast<std::size_t>(s[3]);
    peak_sigma21_ = s[4];
    gamma_at_peak_ = s[5];
    max_tracking_error_ = s[6];
    max_slab_residual_ = s[7];
    last_reading_sigma21_ = s[8];
    baseline_sigma21_ = s[9];
    max_node_tracking_error_ = s[10];
    const auto rows = static_cast<std::size_t>(s[11]);
    if (rows % 3 != 0 || s.size() < 12 + rows)
        throw std::runtime_error("recorder checkpoint has the wrong size");
    uniform_rows_.assign(s.begin() + 12, s.begin() + 12 + static_cast<std::ptrdiff_t>(rows));
    voids_.restore(s.subspan(12 + rows));
}

}  // namespace demlab::run
