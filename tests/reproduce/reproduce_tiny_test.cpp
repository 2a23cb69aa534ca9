// The tiny reproduction works end to end: every job runs, every statement of the paper has a row
// with a finite value or an explicit "not measured", the CSV tables and figures are written. It
// does not ask tiny to agree with the paper (150 disks cannot).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "protocol/loading.hpp"
#include "reproduce/campaign_analysis.hpp"
#include "reproduce/claims.hpp"
#include "reproduce/figures.hpp"
#include "reproduce/plan.hpp"
#include "reproduce/report.hpp"
#include "reproduce/reproduce.hpp"
#include "version/code_version.hpp"

using namespace demlab::reproduce;
namespace protocol = demlab::protocol;

namespace {
std::string slurp(const std::filesystem::path& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

// Markdown ends a table cell at every '|' that is not escaped with a backslash.
std::string escaped_for_table(const std::string& text) {
    std::string out;
    for (char ch : text) {
        if (ch == '|') out += '\\';
        out += ch;
    }
    return out;
}

int unescaped_pipes(const std::string& line) {
    int n = 0;
    for (std::size_t i = 0; i < line.size(); ++i)
        n += line[i] == '|' && (i == 0 || line[i - 1] != '\\');
    return n;
}

// Every row of each Markdown table has as many cells as the table's header.
void expect_tables_well_formed(const std::string& report) {
    std::istringstream in(report);
    std::string line;
    int header = 0;
    while (std::getline(in, line)) {
        if (line.empty() || line[0] != '|') {
            header = 0;
            continue;
        }
        if (header == 0) header = unescaped_pipes(line);
        EXPECT_EQ(unescaped_pipes(line), header) << line;
    }
}

std::filesystem::path fresh_dir(const std::string& name) {
    const auto d =
        std::filesystem::path(DEMLAB_TEST_CACHE) / (name + "-" + std::to_string(::getpid()));
    std::filesystem::remove_all(d);
    return d;
}
std::string quoted(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

struct CliOutcome {
    int rc;
    std::string output;  // stdout and stderr together
};

CliOutcome cli(const std::string& args, const std::filesystem::path& dir) {
    const auto log = dir / "cli.log";
    const int status =
        std::system((std::string(DEMLAB_CLI) + " " + args + " >" + quoted(log) + " 2>&1").c_str());
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(log)};
}
}  // namespace

TEST(ReproduceTiny, RunsEndToEndAndReportsEveryStatement) {
    const auto dir = fresh_dir("reproduce-tiny");
    ReproduceOptions o;
    o.scale = Scale::tiny;
    o.out_dir = dir / "out";
    o.docs_file = dir / "docs" / "reproduction.md";
    o.threads = 2;
    o.command = "demlab reproduce --scale tiny";
    std::ostringstream log;
    const auto r = reproduce(o, log);
    EXPECT_EQ(r.failed, 0u) << log.str();
    EXPECT_GT(r.jobs, 8u);

    const std::string report = slurp(o.docs_file);
    ASSERT_FALSE(report.empty());
    EXPECT_NE(report.find("demlab reproduce --scale tiny"), std::string::npos);
    // Where the time went: a row per series, the packings' generation first.
    const auto generation = report.find("| packing generation | ");
    EXPECT_NE(generation, std::string::npos) << report;
    EXPECT_LT(generation, report.find("| Series II | ")) << report;
    EXPECT_NE(report.find("| small-strain moduli | "), std::string::npos) << report;
    EXPECT_NE(report.find("Analysis (reading the payloads back"), std::string::npos) << report;
    // Every payload was made by this build, so the version cell names it alone.
    EXPECT_NE(report.find(std::string("| Code version | ") + demlab::code_version() + " |"),
              std::string::npos)
        << report;
    ASSERT_GE(r.claims.size(), 12u);
    for (const auto& c : r.claims) {
        EXPECT_NE(report.find(escaped_for_table(c.quantity)), std::string::npos) << c.quantity;
        if (c.verdict == Verdict::not_measured) {
            EXPECT_NE(report.find("not measured"), std::string::npos);
        } else {
            EXPECT_TRUE(c.measured) << c.quantity;
            EXPECT_TRUE(std::isfinite(c.value)) << c.quantity;
            EXPECT_TRUE(std::isfinite(c.standard_error)) << c.quantity;
        }
    }
    // What a tiny campaign does measure with one seed: the fit over the shapes (n = 0, 1, 2) and
    // Table 2's increments; quantities over seeds need two.
    int measured = 0;
    for (const auto& c : r.claims) measured += c.measured && std::isfinite(c.value);
    EXPECT_GE(measured, 7) << report;
    EXPECT_TRUE(r.claims.at(0).measured) << "G0: " << report;
    EXPECT_EQ(report.find("nan"), std::string::npos) << report;
    expect_tables_well_formed(report);  // the gradients' |γ'| once split the claims' cells

    for (const char* csv :
         {"series_ii.csv", "series_iii_bins.csv", "small_strain_moduli.csv", "small_strain_fit.csv",
          "table2.csv", "rotations.csv", "strengths.csv", "sigma21_plane.csv"})
        EXPECT_GT(std::filesystem::file_size(o.out_dir / "csv" / csv), 20u) << csv;

    // `demlab analyze` on the campaign's payloads, as a user runs it.
    const auto payloads = o.out_dir / "payloads";
    const auto voids = cli("analyze voids " + quoted(payloads / "I-s1.h5"), dir);
    EXPECT_EQ(voids.rc, 0) << voids.output;
    EXPECT_NE(voids.output.find("faces"), std::string::npos) << voids.output;
    EXPECT_NE(voids.output.find("I-s1.h5,0000,"), std::string::npos) << voids.output;
    const auto bands = cli("analyze bands " + quoted(payloads / "I-s1.h5"), dir);
    EXPECT_EQ(bands.rc, 0) << bands.output;
    EXPECT_NE(bands.output.find("band tracks"), std::string::npos) << bands.output;
    // Every analysis at once (the service's /v1/campaigns/{id}/analysis): each series of the
    // campaign analysed, and a file that is no payload skipped by its name with the reason.
    const auto bogus = dir / "not-a-payload.h5";
    std::ofstream(bogus) << "plain text";
    std::vector<demlab::reproduce::NamedPayload> named{{"bogus-job", bogus}};
    for (const auto& e : std::filesystem::directory_iterator(payloads))
        named.push_back({e.path().filename().string(), e.path()});
    const auto all = demlab::reproduce::analyse_payloads(named);
    for (const char* series : {"I", "II", "III", "IV"})
        EXPECT_GT(all["analysed"][series].get<int>(), 0) << series << ": " << all.dump();
    for (const char* part : {"series_i", "series_ii", "series_iii", "series_iv"})
        EXPECT_TRUE(all.contains(part)) << part;
    EXPECT_FALSE(all["series_iii"]["bins"].empty());
    EXPECT_FALSE(all["series_iv"]["rows"].empty());
    ASSERT_EQ(all["skipped"].size(), 1u) << all["skipped"];
    EXPECT_EQ(all["skipped"][0]["name"], "bogus-job");
    EXPECT_EQ(all["skipped"][0]["reason"].get<std::string>().find(bogus.string()),
              std::string::npos);  // named by the caller's name, never by path
    const auto json_cli = cli("analyze campaign " + quoted(payloads / "II-s1.h5"), dir);
    EXPECT_EQ(json_cli.rc, 0) << json_cli.output;
    EXPECT_NE(json_cli.output.find("\"series_ii\""), std::string::npos) << json_cli.output;

    // A payload without void cells, and a table that does not exist: clear errors, non-zero.
    const auto none = cli("analyze voids " + quoted(payloads / "II-s1.h5"), dir);
    EXPECT_NE(none.rc, 0);
    EXPECT_NE(none.output.find("outputs.void_cells"), std::string::npos) << none.output;
    const auto table = cli("analyze bands " + quoted(payloads / "I-s1.h5") + " --table x", dir);
    EXPECT_NE(table.rc, 0);
    EXPECT_NE(table.output.find("tracks,windows,loops"), std::string::npos) << table.output;

    // Read back: the same campaign with --reuse-payloads runs nothing and says the same (an
    // analysis change without rerunning); a payload of another spec under a job's name is rerun.
    {
        std::filesystem::copy_file(payloads / "II-s1.h5", dir / "II-s1.kept.h5");
        std::filesystem::copy_file(payloads / "I-s1.h5", payloads / "II-s1.h5",
                                   std::filesystem::copy_options::overwrite_existing);
        ReproduceOptions again = o;
        again.reuse_payloads = true;
        std::ostringstream log2;
        const auto r2 = reproduce(again, log2);
        EXPECT_EQ(r2.failed, 0u) << log2.str();
        const std::string text = log2.str();
        std::size_t read_back = 0;
        for (std::size_t at = text.find("(read back)"); at != std::string::npos;
             at = text.find("(read back)", at + 1))
            ++read_back;
        EXPECT_EQ(read_back, r.jobs - 1) << text;  // all but the one whose payload was replaced
        EXPECT_NE(text.find("II-s1: "), std::string::npos);
        ASSERT_EQ(r2.claims.size(), r.claims.size());
        for (std::size_t k = 0; k < r.claims.size(); ++k) {
            if (std::isfinite(r.claims[k].value)) {
                EXPECT_EQ(r2.claims[k].value, r.claims[k].value) << r.claims[k].quantity;
            }
        }
    }

    if (std::system("/usr/bin/python3 -c 'import matplotlib' >/dev/null 2>&1") != 0)
        GTEST_SKIP() << "no /usr/bin/python3 with matplotlib: figures not checked";
    EXPECT_TRUE(r.figures_ok) << report;
    for (const auto& stem : figure_stems("reproduction-tiny"))
        for (const char* ext : {".png", ".svg"}) {
            const auto f = o.docs_file.parent_path() / "figures" / (stem + ext);
            ASSERT_TRUE(std::filesystem::exists(f)) << f;
            EXPECT_GT(std::filesystem::file_size(f), 1000u) << f;
        }
}

TEST(ReproduceTiny, AResumedCampaignNamesEveryVersionThatMadeItsPayloads) {
    using demlab::reproduce::describe_code_versions;
    EXPECT_EQ(describe_code_versions({}), "unknown");
    EXPECT_EQ(describe_code_versions({{"0.1.0+aaa", 12}}), "0.1.0+aaa");
    EXPECT_EQ(describe_code_versions({{"0.1.0+bbb", 40}, {"0.1.0+aaa-dirty.f00", 1022}}),
              "0.1.0+aaa-dirty.f00 (1022 payloads), 0.1.0+bbb (40 payloads)");
}

TEST(ReproduceTiny, BadOptionsAreNamed) {
    EXPECT_THROW(parse_scale("huge"), std::invalid_argument);
    try {
        parse_scale("huge");
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("--scale"), std::string::npos);
    }
    ReproduceOptions o;
    o.out_dir = "/proc/demlab-cannot-write-here";
    o.docs_file = fresh_dir("reproduce-bad") / "r.md";
    std::ostringstream log;
    try {
        reproduce(o, log);
        FAIL() << "an unwritable --out was accepted";
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("--out"), std::string::npos) << e.what();
    }
}

// One seed (the full scale) gives one increment per γo: Table 2's pooled value then takes its
// uncertainty from the spread over the levels, not a zero pooled from levels without errors
// (which reported "−76.3 ± 0" and a certain disagreement).
TEST(ReproduceTiny, TableTwoWithOneIncrementPerLevelTakesTheSpreadOverTheLevels) {
    Measurements m;
    for (double b1 : {-60.0, -80.0, -100.0}) {
        demlab::analysis::Table2Row row;
        row.gamma_o = 0.01 * (1 + m.series_iv.rows.size());
        row.B1_zero = {b1, 0.0, 1};
        m.series_iv.rows.push_back(row);
    }
    const auto claims = compare_with_paper(m, settings_for(Scale::full));
    const auto it = std::find_if(claims.begin(), claims.end(), [](const Claim& c) {
        return c.quantity.starts_with("B1 at dγ = 0");
    });
    ASSERT_NE(it, claims.end());
    EXPECT_DOUBLE_EQ(it->value, -80.0);
    EXPECT_NEAR(it->standard_error, 20.0 / std::sqrt(3.0), 1e-9);  // sd 20 over 3 levels
    EXPECT_EQ(it->samples, 3);
    EXPECT_NE(it->samples_text.find("spread over γo"), std::string::npos) << it->samples_text;
    EXPECT_EQ(it->verdict, Verdict::disagrees);  // [-80 ± 4.30 * 11.5] misses -14
}

TEST(ReproduceTiny, FullPlanIsThePapersCampaign) {
    const Plan p = make_plan(settings_for(Scale::full));
    EXPECT_EQ(p.settings.particles, 10020);
    EXPECT_EQ(p.settings.seeds.size(), 6u);  // six packings, every series on each
    // The planned cell height follows the size law: by default the paper's 134 D50, and 128.5
    // with the power law (what the plans before 2026-12-25 were made at, so their spec hashes
    // and stored payloads stay valid under --sizes power_law).
    EXPECT_TRUE(p.settings.paper_cell_height_sizes);
    EXPECT_NEAR(nominal_l2(p.settings), 133.9647, 1e-4);
    const ScaleSettings power_law = with_sizes(p.settings, "power_law");
    EXPECT_DOUBLE_EQ(nominal_l2(power_law), std::sqrt(1.65 * 10020));
    EXPECT_EQ(p.count("III"), 8 * 6 * 6);  // n = 1..8, six phases (the paper: 50 tests)
    // Seven γo × (conditions 1±, 2, 3±, 4, 5, the holds of 2 and 3, whose reading levels stop
    // straining, and the uniform controls of 4 and 5, which B1 at ±0.4 is read against).
    EXPECT_EQ(p.count("IV"), 7 * (7 + 2 + 2) * 6);
    // Series II, and n = 1..8 at six whole-slice phases each (n = 8 has exactly six slices
    // between its γ' = 0 levels), at small strain.
    EXPECT_EQ(p.count("moduli"), (1 + 8 * 6) * 6);
    EXPECT_EQ(make_plan(with_packings(p.settings, 2)).count("III"), 8 * 6 * 2);
    const auto series_ii = std::find_if(p.jobs.begin(), p.jobs.end(),
                                        [](const auto& j) { return j.series_name == "II"; });
    ASSERT_NE(series_ii, p.jobs.end());
    const auto series_ii_numerics = series_ii->spec["numerics"];
    int stage_owners = 0;
    for (const auto& j : p.jobs) {
        if (j.series_name == "assembly") continue;
        EXPECT_GE(j.after, 0) << j.name;  // its packing is made first
        if (j.series_name == "IV") {
            // Each increment strains no level by more than the target, at the nominal height.
            const auto& l = j.spec["loading"];
            protocol::LoadingParams q;
            q.series = protocol::Series::IV;
            q.n = l["n"];
            q.condition = l["condition"];
            q.size = l["increment"]["size"];
            const double k = 2 * M_PI * q.n / nominal_l2(p.settings);
            EXPECT_NEAR(protocol::series_iv_increment(q, k).peak_strain(k), 1e-3, 1e-12) << j.name;
            // A slice centre sits on sin θ = 1 (slice 0) and on sin θ = 0 (slice M / 4n).
            const double phi = l["phi"], M = p.settings.slices;
            EXPECT_NEAR(std::sin(2 * M_PI * q.n * 0.5 / M - phi), 1.0, 1e-12) << j.name;
            EXPECT_NEAR(std::sin(2 * M_PI * q.n * (M / (4 * q.n) + 0.5) / M - phi), 0.0, 1e-12);
            // Slower than the rest: the unloading moduli need it (scale.hpp); its cost counts
            // the extra steps.
            EXPECT_EQ(l["rate"]["inertial_number"], p.settings.iv_inertial_number) << j.name;
            // A branch runs its increment after the stage's owner; an owner continues the stage
            // of the next smaller γo of its packing, so each packing's stage runs once.
            const auto& first = p.jobs[static_cast<std::size_t>(j.after)];
            const double g = l["gamma_o"];
            const bool branch =
                first.series_name == "IV" && first.spec["loading"]["gamma_o"] == l["gamma_o"];
            double strain = 1e-3;
            if (!branch) {
                const auto& levels = p.settings.gamma_o;  // ascending
                const auto at = std::ranges::find(levels, g);
                ASSERT_NE(at, levels.end()) << j.name;
                const double before = at == levels.begin() ? 0.0 : *(at - 1);
                EXPECT_EQ(first.series_name, before > 0.0 ? "IV" : "assembly") << j.name;
                if (before > 0.0) {
                    EXPECT_EQ(first.spec["seed"], j.spec["seed"]) << j.name;
                    EXPECT_EQ(first.spec["loading"]["gamma_o"].get<double>(), before) << j.name;
                }
                strain += g - before;
                ++stage_owners;
            }
            EXPECT_NEAR(j.strain_work,
                        p.settings.particles * strain * p.settings.inertial_number /
                            p.settings.iv_inertial_number,
                        1e-9 * j.strain_work)
                << j.name;
        }
        if (j.series_name != "moduli") continue;
        // The moduli runs are short, finely sampled, and at the large-strain runs' numerics
        // (docs/accuracy.md: slower ones do not move G'); all go to the widest window of the
        // modulus table, where (G0, B2) is fitted too.
        EXPECT_EQ(j.spec["loading"]["rate"]["inertial_number"], p.settings.inertial_number)
            << j.name;
        EXPECT_EQ(j.spec["numerics"], series_ii_numerics) << j.name;
        EXPECT_DOUBLE_EQ(j.spec["loading"]["gamma_max"].get<double>(),
                         std::ranges::max(kModulusWindowFactors) * p.settings.small_strain_limit)
            << j.name;
        EXPECT_LE(j.spec["outputs"]["timeseries_interval"].get<double>(),
                  p.settings.small_strain_limit / 10)
            << j.name;
    }
    EXPECT_EQ(stage_owners, 7 * 6);  // one per γo and packing
}

// --relaxation: every packing relaxed by local damping by default (the campaigns in docs/), by
// FIRE on request, and any other name refused with the option and the allowed names.
TEST(ReproduceTiny, PackingsAreRelaxedByLocalDampingUnlessFireIsAsked) {
    const ScaleSettings s = settings_for(Scale::full);
    for (const auto& [settings, relaxation] :
         {std::pair(s, "local_damping"), std::pair(with_relaxation(s, "fire"), "fire")})
        for (const auto& j : make_plan(settings).jobs)
            EXPECT_EQ(j.spec["assembly"]["generate"]["relaxation"], relaxation) << j.name;
    EXPECT_EQ(make_plan(with_relaxation(s, "local_damping")).jobs.front().spec,
              make_plan(s).jobs.front().spec);
    try {
        with_relaxation(s, "damping");
        ADD_FAILURE() << "an unknown relaxation was accepted";
    } catch (const std::invalid_argument& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find("--relaxation"), std::string::npos) << what;
        EXPECT_NE(what.find("local_damping, fire"), std::string::npos) << what;
    }
}

// The packing is the unit of replication: with several packings a row's interval is Student's t
// over the packings' own values, however many slices each pooled, and a row whose interval is too
// wide to have disagreed is inconclusive, not agreeing.
TEST(ReproduceTiny, IntervalsAreOverPackingsAndTooWideOnesAreInconclusive) {
    const auto with_rates = [](std::vector<double> rates) {
        Measurements m;
        m.series_ii.runs = static_cast<int>(rates.size());
        m.series_ii.max_dilation_rate = {0.31, 1e-5, 300};  // pooled: many correlated samples
        for (double r : rates) {
            Measurements& p = m.per_packing.emplace_back();
            p.series_ii.runs = 1;
            p.series_ii.max_dilation_rate = {r, 0.0, 1};
            m.packing_seeds.push_back(static_cast<long long>(m.packing_seeds.size() + 1));
        }
        const auto claims = compare_with_paper(m, settings_for(Scale::full));
        const auto it = std::find_if(claims.begin(), claims.end(), [](const Claim& c) {
            return c.quantity.starts_with("largest dilation rate");
        });
        EXPECT_NE(it, claims.end());
        return *it;
    };
    const Claim narrow = with_rates({0.30, 0.31, 0.32});
    EXPECT_TRUE(narrow.over_packings);
    EXPECT_EQ(narrow.samples, 3);
    EXPECT_NEAR(narrow.value, 0.31, 1e-12);
    EXPECT_NEAR(narrow.standard_error, 0.01 / std::sqrt(3.0), 1e-12);
    EXPECT_NEAR(narrow.t_critical, 4.302652729911275, 1e-6);  // t(0.975, 2), not the pooled 300
    EXPECT_NEAR(narrow.detectable, narrow.t_critical * narrow.standard_error, 1e-12);
    EXPECT_NEAR(narrow.relevant, 0.075, 1e-12);  // a fourth of the paper's 0.30
    EXPECT_EQ(narrow.verdict, Verdict::agrees);
    // Mean 0.31 again, but ±0.43 at 95 %: it would "agree" with 0.7 as well.
    const Claim wide = with_rates({0.11, 0.31, 0.51});
    EXPECT_GT(wide.detectable, wide.relevant);
    EXPECT_EQ(wide.verdict, Verdict::inconclusive);
    // Measured on one packing only: no interval over packings.
    const Claim one = with_rates({0.31, NAN});
    EXPECT_FALSE(one.measured);
    EXPECT_EQ(one.verdict, Verdict::not_measured);
}
