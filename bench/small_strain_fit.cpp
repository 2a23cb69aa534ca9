// G0, B2 and the microband spacing of each packing, from the small-strain moduli runs of a
// `demlab reproduce` campaign (its payloads named moduli-*-sSEED.h5), and over the packings: the
// report's small-strain rows one packing at a time, for comparing two sets of packings (say, two
// relaxations) seed by seed. It runs the report's own measure (reproduce::measure_small_strain).
//   build/bench/small_strain_fit PAYLOAD_DIR [PAYLOAD_DIR ...]
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <regex>
#include <vector>

#include "reproduce/measure_parts.hpp"
#include "reproduce/payload_data.hpp"
#include "reproduce/scale.hpp"

namespace fs = std::filesystem;
using namespace demlab::reproduce;

int main(int argc, char** argv) {
    if (argc < 2) {
        std::fprintf(stderr, "usage: small_strain_fit PAYLOAD_DIR [PAYLOAD_DIR ...]\n");
        return 2;
    }
    const ScaleSettings settings = settings_for(Scale::full);
    const std::regex name(R"(moduli-.*-s([0-9]+)\.h5)");
    for (int a = 1; a < argc; ++a) {
        std::map<int, std::pair<std::vector<PayloadData>, std::vector<PayloadData>>> by_seed;
        for (const auto& e : fs::directory_iterator(argv[a])) {
            std::smatch m;
            const std::string file = e.path().filename().string();
            if (!std::regex_match(file, m, name)) continue;
            PayloadData d = read_payload(e.path());
            auto& [ii, iii] = by_seed[std::stoi(m[1])];
            (d.spec["series"] == "II" ? ii : iii).push_back(std::move(d));
        }
        std::printf("# %s\n%6s %5s %10s %10s %10s %10s %8s\n", argv[a], "seed", "runs", "G0", "B2",
                    "B2_se", "lambda", "G'(n=8)");
        std::vector<double> g0, b2, lambda;
        std::map<double, std::pair<std::vector<double>, std::vector<double>>> windows;
        for (const auto& [seed, runs] : by_seed) {
            const SmallStrain s = measure_small_strain(runs.first, runs.second, settings);
            for (const WindowFit& w : s.window_fits) {
                windows[w.strain].first.push_back(w.fit->G0());
                windows[w.strain].second.push_back(w.fit->B2());
            }
            if (!s.fit) {
                std::printf("%6d  no fit: %s\n", seed, s.why_not.c_str());
                continue;
            }
            const double l = s.spacing ? s.spacing->lambda : NAN;
            const double g8 = s.points.empty() ? NAN : s.points.back().G.mean;
            std::printf("%6d %5zu %10.2f %10.2f %10.2f %10.3f %8.2f\n", seed,
                        runs.first.size() + runs.second.size(), s.fit->G0(), s.fit->B2(),
                        s.fit->fit.se_b, l, g8);
            g0.push_back(s.fit->G0());
            b2.push_back(s.fit->B2());
            lambda.push_back(l);
        }
        for (const auto& [what, v] :
             {std::pair("G0", g0), std::pair("B2", b2), std::pair("lambda", lambda)}) {
            const Estimate e = estimate_of(v);
            std::printf("# %-6s over %zu packings: %.3f +- %.3f (standard error)\n", what, v.size(),
                        e.mean, e.standard_error);
        }
        // The paper gives no window for G': the fit with G' over 0 <= gamma <= each window.
        for (const auto& [strain, fits] : windows) {
            const Estimate g = estimate_of(fits.first), b = estimate_of(fits.second);
            std::printf(
                "# window gamma <= %.4f: G0 %.2f +- %.2f, B2 %.2f +- %.2f over %d packings\n",
                strain, g.mean, g.standard_error, b.mean, b.standard_error, b.n);
        }
    }
    return 0;
}
