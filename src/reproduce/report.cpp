#include "reproduce/report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string_view>

namespace demlab::reproduce {

namespace {
std::string num(double v, const char* format = "%.3g") {
    if (!std::isfinite(v)) return "—";
    char buf[64];
    std::snprintf(buf, sizeof buf, format, v);
    return buf;
}

std::string estimate_cell(const Estimate& e) {
    if (e.n == 0) return "—";
    // Built with += : GCC 12 warns falsely (-Wrestrict) on chains of literal + temporary string.
    std::string out = num(e.mean);
    out += " ± ";
    out += num(e.standard_error, "%.2g");
    out += " (";
    out += std::to_string(e.n);
    out += ")";
    return out;
}

// A table cell's text: Markdown ends a cell at every '|', and the gradients' absolute values
// (|γ'D50/γ|) are written with them.
std::string cell(std::string_view text) {
    std::string out;
    for (char ch : text) {
        if (ch == '|') out += '\\';
        out += ch;
    }
    return out;
}

std::string paper_cell(const Claim& c) { return cell(c.paper_text); }

std::string ours_cell(const Claim& c) {
    if (!c.measured) return "not measured";
    std::string out = num(c.value);
    out += " ± ";
    out += num(c.standard_error, "%.2g");
    return out;
}

std::string interval_cell(const Claim& c) {
    if (!c.measured || c.samples < 2 || c.t_critical <= 0) return "—";
    std::string out = "[";
    out += num(c.value - c.t_critical * c.standard_error);
    out += ", ";
    out += num(c.value + c.t_critical * c.standard_error);
    out += "]";
    return out;
}

std::string samples_cell(const Claim& c) {
    std::string s = c.samples_text.empty() ? std::to_string(c.samples) : c.samples_text;
    if (!c.note.empty()) {
        s += "; ";
        s += c.note;
    }
    return cell(s);
}

// The smallest difference from the paper's value the interval can detect, and the one that matters.
std::string resolution_cell(const Claim& c) {
    if (!c.measured || !std::isfinite(c.detectable)) return "—";
    std::string out = "±";
    out += num(c.detectable, "%.2g");
    if (std::isfinite(c.relevant)) {
        out += " (matters: ";
        out += num(c.relevant, "%.2g");
        out += ")";
    }
    return out;
}

void claims_table(std::ostream& o, const std::vector<Claim>& claims) {
    o << "| Statement | Paper | Ours (mean ± s.e.) | 95 % interval | Detectable difference | "
         "Samples | Verdict |\n"
      << "|---|---|---|---|---|---|---|\n";
    for (const auto& c : claims)
        o << "| " << cell(c.quantity + (c.where.empty() ? "" : " — " + c.where)) << " | "
          << paper_cell(c) << " | " << ours_cell(c) << " | " << interval_cell(c) << " | "
          << resolution_cell(c) << " | " << samples_cell(c) << " | **" << to_string(c.verdict)
          << "** |\n";
}

// (G0, B2) with G' over each window: the paper names none, and G' falls fast with it.
void window_fits_table(std::ostream& o, const Measurements& m) {
    const auto& pooled = m.small_strain.window_fits;
    if (pooled.empty()) return;
    o << "\n(G0, B2) with each shape's G' taken over 0 ≤ γ ≤ the window"
      << (m.per_packing.size() >= 2 ? "; mean ± s.e. over the packings, each fitted alone"
                                    : "; the fit's own errors (one packing)")
      << ":\n\n| window γ | G0 (p0) | B2 (D50² p0) | λ (D50) |\n|---|---|---|---|\n";
    for (const auto& w : pooled) {
        std::vector<double> g0, b2;
        for (const auto& p : m.per_packing)
            for (const auto& f : p.small_strain.window_fits)
                if (f.fit && std::abs(f.strain - w.strain) <= 1e-9 * w.strain)
                    g0.push_back(f.fit->G0()), b2.push_back(f.fit->B2());
        Estimate G0 = estimate_of(g0), B2 = estimate_of(b2);
        if (g0.size() < 2) {
            G0 = {w.fit->G0(), w.fit->fit.se_a, w.fit->fit.n};
            B2 = {w.fit->B2(), w.fit->fit.se_b, w.fit->fit.n};
        }
        const double lambda = B2.mean > 0 ? 2 * M_PI * std::sqrt(B2.mean / G0.mean) : NAN;
        o << "| " << num(w.strain) << " | " << estimate_cell(G0) << " | " << estimate_cell(B2)
          << " | " << num(lambda) << " |\n";
    }
}

// Series II's modulus over strain windows: the paper's G0 names no window, and the modulus falls
// from the elastic tangent as contacts begin to slide.
void modulus_windows_table(std::ostream& o, const std::vector<ModulusWindow>& windows) {
    if (windows.empty()) return;
    o << "\nSeries II's modulus over the window 0 ≤ γ ≤ γw (the paper does not give the window "
         "of its G0; G' falls from the elastic tangent as contacts begin to slide):\n\n"
      << "| γw | slope of σ21/p0 over the window | secant σ21/(p0 γw) |\n|---|---|---|\n";
    for (const auto& w : windows)
        o << "| " << num(w.strain) << " | " << estimate_cell(w.slope) << " | "
          << estimate_cell(w.secant) << " |\n";
}

void plan_section(std::ostream& o, const Plan& plan) {
    const auto& s = plan.settings;
    auto list = [](const auto& v) {
        std::string out;
        for (const auto& x : v)
            out += (out.empty() ? "" : ", ") + num(static_cast<double>(x), "%.4g");
        return out;
    };
    o << "| Series | Jobs | What |\n|---|---|---|\n"
      << "| assembly | " << plan.count("assembly") << " | one packing per seed (" << list(s.seeds)
      << "), relaxed by " << (s.fire_relaxation ? "FIRE" : "local damping")
      << ", generated into the cache before the jobs that use it |\n"
      << "| I | " << plan.count("I") << " | unconstrained shear to γ = " << num(s.gamma_max_i)
      << ", void cells at γ = " << list(s.void_strains) << " over dγ = " << num(s.void_increment)
      << "; shear bands in windows of " << num(s.band_window) << " × seeds |\n"
      << "| II | " << plan.count("II") << " | uniform shear to γ = " << num(s.gamma_max_ii)
      << " |\n"
      << "| III | " << plan.count("III") << " | n = " << list(s.n_iii) << " × " << s.phases_iii
      << " phases (slice centres at γ' = 0, then shifted by fractions of a slice) × seeds, peak "
         "amplitude "
      << num(s.gamma_max_iii) << " |\n"
      << "| IV | " << plan.count("IV") << " | n = " << s.n_iv << ", γo = " << list(s.gamma_o)
      << ", φ = " << num(phases_for(s, s.n_iv).front())
      << " (a slice centred on each reading level), conditions 1± 2 3± 4 5, each sized to a peak "
         "strain of "
      << num(s.iv_peak_strain) << " (sizes " << num(iv_increment_size(s, 1)) << ", "
      << num(iv_increment_size(s, 2)) << ", " << num(iv_increment_size(s, 3)) << ", "
      << num(iv_increment_size(s, 4)) << ", " << num(iv_increment_size(s, 5))
      << ") and run at the loading rate at that peak, and the holds of conditions 2 and 3 (dγ = 0 "
         "at their reading levels) × seeds, at inertial number "
      << num(s.iv_inertial_number) << " |\n"
      << "| moduli | " << plan.count("moduli")
      << " | Series II and Series III n = " << list(s.n_iii)
      << " at the phase with slice centres at γ' = 0, to γ = " << num(2 * s.small_strain_limit)
      << " (Series II to " << num(std::ranges::max(kModulusWindowFactors) * s.small_strain_limit)
      << ") with profiles every " << num(s.small_strain_limit / 10) << " × seeds |\n\n"
      << "Every run: " << s.particles << " disks, " << s.slices << " slices, inertial number "
      << num(s.inertial_number) << " (Series IV: " << num(s.iv_inertial_number)
      << ") with the default numerics, profiles every " << num(s.profile_interval)
      << " of the driving strain (Series IV: every 0.1 of its increment, with the baseline and "
         "final rows Table 2 reads). G' is the least-squares slope of σ21 over 0 ≤ γ ≤ "
      << num(s.small_strain_limit)
      << " in each slice with |γ'D50/γ| < 0.1, from the moduli runs: at these numerics Series "
         "II's G' is as close to the slow reference's as slower numerics get "
         "(docs/accuracy.md).\n\n";
}
}  // namespace

std::string describe_code_versions(const std::map<std::string, int>& payloads_by_version) {
    if (payloads_by_version.empty()) return "unknown";
    if (payloads_by_version.size() == 1) return payloads_by_version.begin()->first;
    std::string out;
    for (const auto& [version, payloads] : payloads_by_version)
        out += (out.empty() ? "" : ", ") + version + " (" + std::to_string(payloads) + " payloads)";
    return out;
}

namespace {
// Where the campaign's time went: the job-seconds of each series (a read-back job counts its
// original run's), then the wall time of the jobs' phase and of the analysis.
void write_time_table(std::ostringstream& o, const RunInfo& info) {
    if (info.series_times.empty()) return;
    double total = 0.0;
    for (const auto& st : info.series_times) total += st.job_seconds;
    o << "| series | jobs (read back) | job-seconds | share |\n|---|---|---|---|\n";
    for (const auto& st : info.series_times) {
        const std::string name = st.series == "assembly" ? "packing generation"
                                 : st.series == "moduli" ? "small-strain moduli"
                                                         : "Series " + st.series;
        o << "| " << name << " | " << st.jobs << " (" << st.read_back << ") | "
          << num(st.job_seconds, "%.4g") << " | "
          << num(total > 0 ? 100.0 * st.job_seconds / total : NAN, "%.1f") << " % |\n";
    }
    o << "\nJobs: " << num(info.jobs_wall_s, "%.1f") << " s wall on " << info.workers
      << " workers (" << num(total, "%.4g")
      << " job-seconds; read-back jobs count their original run's time). Analysis (reading the "
         "payloads back, tables, figures, this report): "
      << num(info.analysis_wall_s, "%.1f") << " s.\n\n";
}
}  // namespace

void write_report(const std::filesystem::path& file, const Plan& plan, const Measurements& m,
                  const std::vector<Claim>& claims, const RunInfo& info) {
    std::ostringstream o;
    const auto& s = plan.settings;
    o << "# Reproduction of Kuhn, \"Are granular materials simple?\" — scale `"
      << to_string(s.scale) << "`\n\n"
      << "Written by `demlab reproduce`; every number below is computed from this run's "
         "payloads.\n\n"
      << "| | |\n|---|---|\n"
      << "| Command | `" << info.command << "` |\n"
      << "| Scale | " << to_string(s.scale) << " (" << s.particles
      << " disks per assembly; the paper: 10,020) |\n"
      << "| Jobs | " << plan.jobs.size() << " (" << info.jobs_failed << " failed), " << info.workers
      << " worker threads, one thread per job |\n"
      << "| Wall time | " << num(info.wall_time_s, "%.1f") << " s |\n"
      << "| Throughput | "
      << num(info.job_seconds > 0 ? info.particle_steps / info.job_seconds : NAN)
      << " particle-steps/s per worker; " << num(info.steps_per_strain)
      << " steps per unit strain |\n"
      << "| Code version | " << describe_code_versions(m.code_versions) << " |\n\n";
    write_time_table(o, info);
    if (!m.failed_jobs.empty()) {
        o << "**Failed jobs** (their samples are missing below):\n\n";
        for (const auto& f : m.failed_jobs) o << "- " << f << "\n";
        o << "\n";
    }
    o << "## The paper's statements and ours\n\n"
      << "Verdict: **agrees** when our 95 % interval overlaps the paper's value or range and is "
         "narrow enough to have disagreed: its half-width t·s.e. (the detectable difference, the "
         "smallest distance from the paper's value it would exclude) is at most the difference "
         "that matters (a fourth of the paper's value or half its range, unless the row says "
         "otherwise); **inconclusive** when it overlaps but is wider; **disagrees** when it "
         "misses. The packing is the unit of replication: with two or more packings every row "
         "is measured on each packing alone and the interval is Student's t over the packings "
         "(packings − 1 degrees of freedom), whatever the number of slices, shapes or increments "
         "within each. A value resting on fewer than two samples, or not produced by this "
         "campaign, is **not measured at this scale**. Units: stresses p0, lengths D50.\n\n";
    claims_table(o, claims);
    o << "\n## Small-strain moduli G' per shape\n\n"
      << "| n | γ''D50²/γ | G'/p0 (mean ± s.e. (samples)) |\n|---|---|---|\n";
    for (const auto& p : m.small_strain.points)
        o << "| " << p.n << " | " << num(p.ratio_pp, "%.4f") << " | " << estimate_cell(p.G)
          << " |\n";
    if (m.small_strain.fit) {
        const auto& f = m.small_strain.fit->fit;
        o << "\nFit G' = G0 + B2 γ''/γ over " << f.n << " shapes: G0 = " << num(f.a) << " ± "
          << num(f.se_a, "%.2g") << " p0, B2 = " << num(f.b) << " ± " << num(f.se_b, "%.2g")
          << " D50² p0, r² = " << num(f.r_squared) << ".\n";
    } else {
        o << "\nNo fit: " << m.small_strain.why_not << "\n";
    }
    modulus_windows_table(o, m.small_strain.windows);
    window_fits_table(o, m);
    o << "\n## Table 2 per γo (Series IV, " << m.series_iv.increments << " increments)\n\n"
      << "Each cell: mean ± s.e. (samples). G in p0, B1 in D50 p0, B2 in D50² p0. An increment "
         "whose reading levels stop straining (dγ = 0: conditions 2, 3) has the relaxation its "
         "hold measured subtracted (same seed, γo and condition; "
      << m.series_iv.holds << " holds, " << m.series_iv.without_hold
      << " increments without one); one that goes on straining them, loading or unloading (1±, "
         "4, 5; "
      << m.series_iv.read_as_measured
      << " increments), is read as measured. Series II's slope is the least-squares slope of each "
         "run's σ21/p0 over γo ± "
      << num(k_stage_slope_half_width) << ", the curve G^ep,+ should follow.\n\n"
      << "B1 (±0.4) subtract condition 1's G^ep± dγ; B1 (±0.4, control) subtract the uniform "
         "control of the same seed, γo and condition (its dγ alone over its duration; "
      << m.series_iv.uniform_controls << " controls).\n\n"
      << "| γo | G^ep,+ | Series II slope | G^ep,− | B1 (dγ = 0) | B1 (+0.4) | B1 (−0.4) | "
         "B1 (+0.4, control) | B1 (−0.4, control) | B2^ep,+ | B2^ep,− |\n"
      << "|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& r : m.series_iv.rows) {
        const Estimate* slope = stage_slope_at(m.series_ii, r.gamma_o);
        o << "| " << num(r.gamma_o) << " | " << estimate_cell(r.G_plus) << " | "
          << (slope ? estimate_cell(*slope) : std::string("—")) << " | " << estimate_cell(r.G_minus)
          << " | " << estimate_cell(r.B1_zero) << " | " << estimate_cell(r.B1_plus) << " | "
          << estimate_cell(r.B1_minus) << " | " << estimate_cell(r.B1_plus_control) << " | "
          << estimate_cell(r.B1_minus_control) << " | " << estimate_cell(r.B2_plus) << " | "
          << estimate_cell(r.B2_minus) << " |\n";
    }
    if (!m.series_iv.why_not.empty()) o << "\n" << m.series_iv.why_not << "\n";
    o << "\n## Series III samples\n\n"
      << m.series_iii.samples << " slice samples folded from " << m.series_iii.runs << " runs ("
      << m.series_iii.skipped << " unstrained slices skipped); bins of γ''D50²/γ × |γ'D50/γ|:\n\n"
      << "| γ''D50²/γ | \\|γ'D50/γ\\| | samples |\n|---|---|---|\n";
    for (const auto& b : m.series_iii.bins)
        o << "| [" << num(b.ratio_pp_lo) << ", " << num(b.ratio_pp_hi) << ") | ["
          << num(b.ratio_p_lo) << ", " << num(b.ratio_p_hi) << ") | " << b.samples << " |\n";
    o << "\n## Figures\n\n";
    if (!info.figures_error.empty()) o << "Figures failed: " << info.figures_error << "\n\n";
    for (const auto& f : info.figures)
        if (f.extension() == ".png")
            o << "![" << f.stem().string() << "](" << f.generic_string() << ")\n\n";
    o << "## Plan\n\n";
    plan_section(o, plan);
    const bool full = s.scale == Scale::full;
    o << "## What differs from the paper at this scale\n\n";
    if (!full)
        o << "- The assembly has " << s.particles
          << " disks instead of 10,020; its height l2 is shorter, so a shape n gives a larger "
             "|γ''/γ| = (2πn/l2)² than the paper's n (see the G' table for the ratios reached; "
             "the paper's range is 0 to −0.140).\n";
    o << "- The tables below the claims pool every packing's samples (slices, increments), whose "
         "standard errors are lower bounds: samples of one packing are not independent. The "
         "claims' intervals are over packings.\n"
      << "- Series IV reads each increment at its condition's reading levels and takes the "
         "increment the "
         "schedule imposed (as `demlab analyze table2`); Table 2's single values are compared with "
         "the "
         "mean over our γo levels.\n";
    // No estimate of the full scale from a small one: one from the small scale's throughput per
    // particle-step said 9 min for a campaign that took 21.
    if (!full)
        o << "- The full scale (10,020 disks, " << make_plan(settings_for(Scale::full)).jobs.size()
          << " jobs): `demlab reproduce --scale full`; docs/reproduction-full.md records its "
             "wall time.\n";
    std::ofstream out(file);
    out << o.str();
    if (!out) throw std::runtime_error("cannot write " + file.string());
}

}  // namespace demlab::reproduce
