#include "cli/analyze.hpp"

#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "analysis/incremental_moduli.hpp"
#include "analysis/moduli_fit.hpp"
#include "analysis/phase_fold.hpp"
#include "reproduce/campaign_analysis.hpp"
#include "reproduce/payload_data.hpp"
#include "store/error.hpp"
#include "store/payload_reader.hpp"

namespace demlab::client {

namespace {
constexpr int k_refused = 1, k_unreadable = 3;

struct Unreadable : std::runtime_error {
    using std::runtime_error::runtime_error;
};

nlohmann::json root_json(const store::PayloadReader& r, const char* name) {
    try {
        return nlohmann::json::parse(r.string_attribute("/", name));
    } catch (const std::exception& e) {
        throw Unreadable(r.path().string() + ": attribute '" + name + "' is missing or not JSON (" +
                         e.what() + ")");
    }
}

analysis::IncrementSample increment_of(const store::PayloadReader& r) {
    const auto spec = root_json(r, "spec");
    const auto summary = root_json(r, "summary");
    if (spec.value("series", "") != "IV")
        throw Unreadable(r.path().string() + ": not a Series IV payload");
    if (!r.complete() || !summary.contains("dsigma21"))
        throw Unreadable(r.path().string() + ": incomplete run (no dsigma21 in its summary)");
    return reproduce::imposed_increment(spec, summary);
}

std::string cell(const analysis::Estimate& e) {
    if (e.n == 0) return ",,0";
    char buf[96];
    std::snprintf(buf, sizeof buf, "%.6g,%.3g,%d", e.mean, e.standard_error, e.n);
    return buf;
}

int table2(const AnalyzeCommands& c) {
    std::vector<analysis::IncrementSample> samples;
    for (const auto& f : c.files) samples.push_back(increment_of(store::PayloadReader::open(f)));
    const auto rows = analysis::incremental_moduli(samples);
    std::cout << "gamma_o";
    for (const char* m :
         {"G_plus", "G_minus", "B1_zero", "B1_plus04", "B1_minus04", "B2_plus", "B2_minus"})
        std::cout << ',' << m << ',' << m << "_se," << m << "_n";
    std::cout << ",holds_subtracted,without_hold,read_as_measured\n";
    for (const auto& r : rows)
        std::cout << r.gamma_o << ',' << cell(r.G_plus) << ',' << cell(r.G_minus) << ','
                  << cell(r.B1_zero) << ',' << cell(r.B1_plus) << ',' << cell(r.B1_minus) << ','
                  << cell(r.B2_plus) << ',' << cell(r.B2_minus) << ',' << r.holds_subtracted << ','
                  << r.without_hold << ',' << r.read_as_measured << '\n';
    std::cerr << "demlab analyze table2: " << samples.size() << " increments, " << rows.size()
              << " gamma_o levels (units: G p0, B1 D50 p0, B2 D50^2 p0)\n";
    return 0;
}

int fold(const AnalyzeCommands& c) {
    std::vector<analysis::FoldedCurve> curves;
    std::size_t skipped = 0;
    for (const auto& f : c.files) {
        const auto r = store::PayloadReader::open(f);
        if (root_json(r, "spec").value("series", "") != "III")
            throw Unreadable(f + ": not a Series III payload");
        const auto g = r.read("/profiles/gamma_imposed"), gp = r.read("/profiles/gamma_p_imposed"),
                   gpp = r.read("/profiles/gamma_pp_imposed"),
                   s = r.read("/profiles/sigma21_strip");
        const std::size_t rows = g.dims.at(0), slices = g.dims.at(1);
        for (std::size_t j = 0; j < slices; ++j) {
            std::vector<double> a(rows), b(rows), d(rows), e(rows);
            for (std::size_t k = 0; k < rows; ++k) {
                a[k] = g.data[k * slices + j];
                b[k] = gp.data[k * slices + j];
                d[k] = gpp.data[k * slices + j];
                e[k] = s.data[k * slices + j];
            }
            try {
                curves.push_back(analysis::fold_curve(a, b, d, e));
            } catch (const analysis::FitError&) {
                ++skipped;  // a slice at sin(theta) = 0 never strains: it has no ratios
            }
        }
    }
    const auto bins =
        analysis::average_curves(curves, c.edges_pp, c.edges_p, c.grid, c.max_samples);
    std::cout << "ratio_pp_lo,ratio_pp_hi,ratio_p_lo,ratio_p_hi,samples,gamma,sigma21_mean,sigma21_"
                 "se,count\n";
    for (const auto& b : bins)
        for (std::size_t i = 0; i < b.gamma.size(); ++i)
            std::cout << b.ratio_pp_lo << ',' << b.ratio_pp_hi << ',' << b.ratio_p_lo << ','
                      << b.ratio_p_hi << ',' << b.samples << ',' << b.gamma[i] << ',' << b.mean[i]
                      << ',' << b.standard_error[i] << ',' << b.count[i] << '\n';
    std::cerr << "demlab analyze fold: " << curves.size() << " slice samples folded (" << skipped
              << " unstrained slices skipped), " << bins.size() << " ratio bins\n";
    return 0;
}
int campaign(const AnalyzeCommands& c) {
    std::vector<reproduce::NamedPayload> files;
    for (const auto& f : c.files) files.push_back({f, f});
    const auto out = reproduce::analyse_payloads(files);
    std::cout << out.dump(2) << '\n';
    std::cerr << "demlab analyze campaign: " << files.size() << " payloads, "
              << out["skipped"].size() << " skipped\n";
    return out["skipped"].size() == files.size() ? k_unreadable : 0;
}
}  // namespace

AnalyzeCommands& add_analyze_commands(CLI::App& app, AnalyzeCommands& c) {
    auto* analyze =
        app.add_subcommand("analyze", "campaign analyses of local payload files (CSV on stdout)");
    analyze->require_subcommand(1);
    c.table2 = analyze->add_subcommand("table2",
                                       "Series IV incremental moduli per gamma_o (paper Table 2)");
    c.table2->add_option("files", c.files, "Series IV payloads (FILE.h5 ...)")
        ->required()
        ->check(CLI::ExistingFile);
    c.fold = analyze->add_subcommand(
        "fold", "Series III: fold, bin by gamma''/gamma and |gamma'/gamma|, average");
    c.fold->add_option("files", c.files, "Series III payloads (FILE.h5 ...)")
        ->required()
        ->check(CLI::ExistingFile);
    c.fold->add_option("--edges-pp", c.edges_pp, "bin edges of gamma'' D50^2 / gamma (increasing)")
        ->delimiter(',');
    c.fold->add_option("--edges-p", c.edges_p, "bin edges of |gamma' D50 / gamma| (increasing)")
        ->delimiter(',');
    c.fold->add_option("--grid", c.grid, "strains at which curves are averaged (increasing)")
        ->delimiter(',');
    c.fold->add_option("--max-samples", c.max_samples, "samples per curve")
        ->check(CLI::Range(1, 100000));
    c.campaign = analyze->add_subcommand(
        "campaign", "every analysis of the Series I-IV payloads given, as JSON");
    c.campaign->add_option("files", c.files, "payloads of any series (FILE.h5 ...)")
        ->required()
        ->check(CLI::ExistingFile);
    c.voids = analyze->add_subcommand(
        "voids", "void cells (outputs.void_cells): microband area fractions, spacing, thickness");
    c.voids->add_option("files", c.voids_options.files, "payloads with void cells (FILE.h5 ...)")
        ->required()
        ->check(CLI::ExistingFile);
    c.voids->add_option("--figure", c.voids_options.figure,
                        "draw PREFIX-NNNN.png/.svg: cells shaded by their shear ratio");
    c.voids->add_option("--grid", c.voids_options.grid, "grid of the autocorrelation (D50)")
        ->check(CLI::Range(0.01, 5.0));
    BandsOptions& b = c.bands_options;
    c.bands = analyze->add_subcommand(
        "bands", "Series I shear bands: tracks, windows or phase-plane loops from gamma(x2)");
    c.bands->add_option("file", b.file, "payload (FILE.h5)")->required()->check(CLI::ExistingFile);
    c.bands->add_option("--table", b.table, "tracks (default), windows or loops")
        ->check(CLI::IsMember({"tracks", "windows", "loops"}));
    c.bands->add_option("--window", b.bands.window, "window width in mean strain")
        ->check(CLI::Range(1e-6, 1.0));
    c.bands->add_option("--step", b.bands.step, "between window starts in mean strain")
        ->check(CLI::Range(1e-6, 1.0));
    c.bands->add_option("--threshold", b.bands.threshold, "local/mean increment above which a band")
        ->check(CLI::Range(1.0001, 1000.0));
    c.bands->add_option("--match", b.bands.match_distance, "D50 a band may move between windows")
        ->check(CLI::Range(1e-3, 1e4));
    c.bands->add_option("--reference", b.reference, "loops: mean strain of the reference row");
    c.bands->add_option("--every", b.every, "loops: mean strain between loops")
        ->check(CLI::Range(1e-6, 1.0));
    return c;
}

int run_analyze(const AnalyzeCommands& c) {
    try {
        if (c.table2 && c.table2->parsed()) return table2(c);
        if (c.fold && c.fold->parsed()) return fold(c);
        if (c.campaign && c.campaign->parsed()) return campaign(c);
        if (c.voids && c.voids->parsed()) return analyze_voids(c.voids_options);
        if (c.bands && c.bands->parsed()) return analyze_bands(c.bands_options);
        return 0;
    } catch (const analysis::FitError& e) {
        std::cerr << "demlab analyze: " << e.what() << "\n";
        return k_refused;
    } catch (const Unreadable& e) {
        std::cerr << "demlab analyze: " << e.what() << "\n";
        return k_unreadable;
    } catch (const store::Error& e) {
        std::cerr << "demlab analyze: " << e.what() << "\n";
        return k_unreadable;
    }
}

}  // namespace demlab::client
