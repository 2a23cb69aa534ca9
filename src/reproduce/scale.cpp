#include "reproduce/scale.hpp"

#include <cmath>
#include <stdexcept>

#include "assembly/generator.hpp"
#include "assembly/size_distribution.hpp"
#include "protocol/loading.hpp"

namespace demlab::reproduce {

Scale parse_scale(std::string_view text) {
    if (text == "tiny") return Scale::tiny;
    if (text == "small") return Scale::small;
    if (text == "full") return Scale::full;
    throw std::invalid_argument("--scale: unknown scale '" + std::string(text) +
                                "' (expected tiny, small or full)");
}

std::string_view to_string(Scale s) {
    switch (s) {
        case Scale::tiny:
            return "tiny";
        case Scale::small:
            return "small";
        case Scale::full:
            return "full";
    }
    return "?";
}

namespace {
constexpr double k_pi = 3.14159265358979323846;

}  // namespace

std::vector<double> phases_for(const ScaleSettings& s, int n) {
    // θ = k x2 − φ with k = 2πn/l2; slice j is centred at x2/l2 = (j + ½)/M, i.e. θ_j =
    // 2πn(j + ½)/M − φ. φ0 = πn/M − π/2 puts slice 0 at θ = π/2; shifting φ by a fraction of
    // the slice spacing 2πn/M moves the centres off the γ' = 0 levels.
    const double spacing = 2 * k_pi * n / s.slices;
    std::vector<double> out;
    for (int i = 0; i < s.phases_iii; ++i) {
        double phi = k_pi * n / s.slices - k_pi / 2 + spacing * i / s.phases_iii;
        phi = std::remainder(phi, 2 * k_pi);  // within the schema's ±2π
        out.push_back(phi);
    }
    return out;
}

std::vector<double> moduli_phases_for(const ScaleSettings& s, int n) {
    const double first = phases_for(s, n).front();
    const double per_half_wave = static_cast<double>(s.slices) / (2.0 * n);  // slices
    std::vector<double> out;
    long last = -1;
    for (int i = 0; i < s.moduli_phases; ++i) {
        const long shift = std::lround(per_half_wave * i / s.moduli_phases);
        if (shift == last || shift >= per_half_wave) continue;
        last = shift;
        out.push_back(std::remainder(first + 2 * k_pi * n * shift / s.slices, 2 * k_pi));
    }
    return out;
}

ScaleSettings with_packings(ScaleSettings s, int packings) {
    if (packings < 1)
        throw std::invalid_argument("--packings: " + std::to_string(packings) +
                                    " is below 1 (allowed: 1 or more)");
    s.seeds.clear();
    for (int seed = 1; seed <= packings; ++seed) s.seeds.push_back(seed);
    return s;
}

ScaleSettings with_sizes(ScaleSettings s, const std::string& sizes) {
    if (sizes != "power_law" && sizes != "paper_cell_height")
        throw std::invalid_argument("--sizes: \"" + sizes +
                                    "\" is not a sizes law (allowed: power_law, "
                                    "paper_cell_height)");
    s.paper_cell_height_sizes = sizes == "paper_cell_height";
    return s;
}

ScaleSettings with_relaxation(ScaleSettings s, const std::string& relaxation) {
    if (relaxation != "local_damping" && relaxation != "fire")
        throw std::invalid_argument("--relaxation: \"" + relaxation +
                                    "\" is not a relaxation (allowed: local_damping, fire)");
    s.fire_relaxation = relaxation == "fire";
    return s;
}

ScaleSettings settings_for(Scale s) {
    ScaleSettings c;
    c.scale = s;
    c.profile_interval = 1e-4;
    c.timeseries_interval = 1e-4;
    switch (s) {
        case Scale::tiny:  // CI: the pipeline end to end, not the physics
            c.particles = 150;
            c.seeds = {1};
            c.slices = 8;
            c.gamma_max_ii = 0.002;
            c.gamma_max_iii = 0.001;
            c.n_iii = {1, 2};
            c.phases_iii = 2;
            c.gamma_o = {0.001};
            c.n_iv = 1;
            c.gamma_max_i = 3e-4;  // void cells only: too short for shear bands
            c.void_strains = {1e-4};
            break;
        case Scale::small:
            c.particles = 800;
            c.seeds = {1, 2};
            c.slices = 24;
            // l2 ≈ 38 D50: n = 1..4 give γ''D50²/γ = −0.03 … −0.44 (the paper: 0 … −0.14, with
            // n = 8 a wavelength of 4.7 D50 on 24 slices would be below the slice resolution).
            // To 5 %: the strengths of §5.6 are compared at 1 % and 4 % of each slice's own
            // strain, and Series II is the γ'' = 0 point of the hardening slope at 0.8 × 5 %.
            c.gamma_max_ii = 0.05;
            c.gamma_max_iii = 0.05;
            c.n_iii = {1, 2, 3, 4};
            c.phases_iii = 2;
            c.gamma_o = {0.005, 0.01};
            c.n_iv = 2;
            c.moduli_phases = 2;
            c.profile_interval = 1e-4;
            c.gamma_max_i = 0.04;
            c.void_strains = {1e-4, 1e-3};
            break;
        case Scale::full:  // the paper's campaign (§2.8): 10,020 disks, n = 1..8, seven γo
            c.particles = 10020;
            // The packing is the unit of replication: every interval in the report is over
            // packings, and six give t(5) = 2.57 (two gave t(1) = 12.7).
            c.seeds = {1, 2, 3, 4, 5, 6};
            c.slices = 96;
            c.gamma_max_ii = 0.05;
            c.gamma_max_iii = 0.05;  // slices near the peak pass 4 % (§5.6)
            c.n_iii = {1, 2, 3, 4, 5, 6, 7, 8};
            c.phases_iii = 6;
            c.gamma_o = {0.005, 0.01, 0.015, 0.02, 0.03, 0.04, 0.05};
            // The largest k keeps condition 3's mean shear dA = dgamma''/k^2 smallest (the paper
            // does not say which n its Series IV used).
            c.n_iv = 8;
            c.moduli_phases = 6;  // n = 8: 6 slices between γ' = 0 levels, all of them used
            c.gamma_max_i = 0.05;
            c.void_strains = {1e-4, 1e-3};
            break;
    }
    return c;
}

double nominal_l2(const ScaleSettings& s) {
    // l2² = aspect (1 + e) N π/4 mean d² at the generator's defaults. For the power law (mean d²
    // 0.717) that is 1.6509 N, planned as 1.65 N: the height sets Series IV's increment sizes,
    // so keeping it keeps the plans, their spec hashes and the payloads stored under them.
    // Another law scales it by its mean d² (paper_cell_height: 0.779, the paper's 134 D50 at
    // 10,020 disks).
    const assembly::GenerateParams p;
    const double law_ratio =
        s.paper_cell_height_sizes
            ? assembly::law_mean_square_diameter(assembly::SizeLaw::paper_cell_height, p.d_min,
                                                 p.d_max) /
                  assembly::law_mean_square_diameter(assembly::SizeLaw::power_law, p.d_min, p.d_max)
            : 1.0;
    return std::sqrt(1.65 * law_ratio * s.particles);
}

double iv_increment_size(const ScaleSettings& s, int condition) {
    protocol::LoadingParams unit;
    unit.series = protocol::Series::IV;
    unit.n = s.n_iv;
    unit.condition = condition;
    unit.size = 1.0;
    const double k = 2 * k_pi * s.n_iv / nominal_l2(s);
    return s.iv_peak_strain / protocol::series_iv_increment(unit, k).peak_strain(k);
}

}  // namespace demlab::reproduce
