#include "assembly/size_distribution.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <stdexcept>
#include <string>

#include "assembly/random.hpp"

namespace demlab::assembly {

namespace {
// Integral of d^e over [a, b].
double power_integral(double a, double b, double e) {
    if (std::abs(e + 1.0) < 1e-12) return std::log(b / a);
    return (std::pow(b, e + 1.0) - std::pow(a, e + 1.0)) / (e + 1.0);
}

double normal_cdf(double z) { return 0.5 * std::erfc(-z / std::numbers::sqrt2); }

// ∫ d^m p(d) dd over [a, b] for p(d) = exp(-(ln d - μ)²/2σ²)/d, up to the factor σ√(2π):
// exp(mμ + m²σ²/2) [Φ((ln b - μ)/σ - mσ) - Φ((ln a - μ)/σ - mσ)].
double log_normal_moment(double a, double b, LogNormalSizes l, double m) {
    const double za = (std::log(a) - l.mu) / l.sigma, zb = (std::log(b) - l.mu) / l.sigma;
    return std::exp(m * l.mu + 0.5 * m * m * l.sigma * l.sigma) *
           (normal_cdf(zb - m * l.sigma) - normal_cdf(za - m * l.sigma));
}

// μ that puts the area-weighted median of the law at 1, for a given σ. The area density d² p(d)
// is a log-normal of mean-log μ + 2σ², so the median condition is one in μ + 2σ² alone.
double area_median_mu(double a, double b, double sigma) {
    const auto below = [&](double mu_area) {  // area fraction below 1, increasing as μ falls
        const double za = (std::log(a) - mu_area) / sigma, zb = (std::log(b) - mu_area) / sigma;
        const double z1 = -mu_area / sigma;
        return (normal_cdf(z1) - normal_cdf(za)) / (normal_cdf(zb) - normal_cdf(za));
    };
    double lo = std::log(a), hi = std::log(b);  // the median lies in [a, b]: so does μ_area here
    for (int k = 0; k < 30 && below(lo) < 0.5; ++k) lo -= 1.0;
    for (int k = 0; k < 30 && below(hi) > 0.5; ++k) hi += 1.0;
    for (int it = 0; it < 200; ++it) {
        const double mid = 0.5 * (lo + hi);
        (below(mid) > 0.5 ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi) - 2.0 * sigma * sigma;
}
}  // namespace

const char* size_law_name(SizeLaw law) {
    return law == SizeLaw::paper_cell_height ? "paper_cell_height" : "power_law";
}

double mean_square_diameter_for_height(double height, double particles, double void_ratio,
                                       double aspect) {
    return 4.0 * height * height / (aspect * (1.0 + void_ratio) * particles * std::numbers::pi);
}

double log_normal_mean_square(double d_min, double d_max, LogNormalSizes law) {
    return log_normal_moment(d_min, d_max, law, 2.0) / log_normal_moment(d_min, d_max, law, 0.0);
}

LogNormalSizes log_normal_sizes(double d_min, double d_max, double mean_square) {
    if (!(d_min > 0.0 && d_min < 1.0 && d_max > 1.0))
        throw std::invalid_argument("assembly.generate: need 0 < d_min < 1 < d_max (in D50)");
    // The mean d² falls from 1 (σ → 0, every disk at the median) towards the power law's as σ
    // grows; beyond σ = 3 the Φ differences of the far tail lose their digits.
    constexpr double sigma_lo = 1e-3, sigma_hi = 3.0;
    const auto mean_square_at = [&](double sigma) {
        return log_normal_mean_square(d_min, d_max, {area_median_mu(d_min, d_max, sigma), sigma});
    };
    const double widest = mean_square_at(sigma_hi);
    if (!(mean_square < mean_square_at(sigma_lo) && mean_square > widest))
        throw std::invalid_argument("assembly.generate.sizes: no log-normal law on [" +
                                    std::to_string(d_min) + ", " + std::to_string(d_max) +
                                    "] D50 with area median 1 has mean d² " +
                                    std::to_string(mean_square) + " (allowed between " +
                                    std::to_string(widest) + " and 1)");
    double lo = sigma_lo, hi = sigma_hi;
    for (int it = 0; it < 100; ++it) {
        const double mid = 0.5 * (lo + hi);
        (mean_square_at(mid) > mean_square ? lo : hi) = mid;
    }
    const double sigma = 0.5 * (lo + hi);
    return {area_median_mu(d_min, d_max, sigma), sigma};
}

double area_median_exponent(double d_min, double d_max) {
    if (!(d_min > 0.0 && d_min < 1.0 && d_max > 1.0))
        throw std::invalid_argument("assembly.generate: need 0 < d_min < 1 < d_max (in D50)");
    // Area below 1 minus half the total area: decreasing in k (larger k moves area upwards).
    auto excess = [&](double k) {
        return power_integral(d_min, 1.0, k + 2.0) - 0.5 * power_integral(d_min, d_max, k + 2.0);
    };
    double lo = -40.0, hi = 40.0;
    for (int it = 0; it < 200; ++it) {
        const double mid = 0.5 * (lo + hi);
        (excess(mid) > 0.0 ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
}

double area_weighted_median(std::vector<double> d) {
    std::sort(d.begin(), d.end());
    double total = 0.0;
    for (double x : d) total += x * x;
    double acc = 0.0;
    for (double x : d) {
        acc += x * x;
        if (acc >= 0.5 * total) return x;
    }
    return d.back();
}

namespace {
// The paper's cell (§2.1): 10,020 disks, e = 0.172, l2 = 2.5 l1, "about 134 particle diameters".
constexpr double k_paper_height = 134.0, k_paper_particles = 10020.0, k_paper_void_ratio = 0.172,
                 k_paper_aspect = 2.5;

void fill_power_law(std::vector<double>& d, double d_min, double d_max, Random& rng) {
    const double e = area_median_exponent(d_min, d_max) + 1.0;
    for (auto& x : d) {
        const double u = rng.uniform();
        if (std::abs(e) < 1e-12) {
            x = d_min * std::pow(d_max / d_min, u);
        } else {
            const double a = std::pow(d_min, e), b = std::pow(d_max, e);
            x = std::pow(a + u * (b - a), 1.0 / e);
        }
    }
}

// Inverse transform: z with Φ(z) = Φ(za) + u (Φ(zb) − Φ(za)), by bisection (Φ is monotone and
// 60 halvings of [za, zb] leave less than an ulp of d).
void fill_log_normal(std::vector<double>& d, double d_min, double d_max, Random& rng) {
    const LogNormalSizes l =
        log_normal_sizes(d_min, d_max,
                         mean_square_diameter_for_height(k_paper_height, k_paper_particles,
                                                         k_paper_void_ratio, k_paper_aspect));
    const double za = (std::log(d_min) - l.mu) / l.sigma, zb = (std::log(d_max) - l.mu) / l.sigma;
    const double pa = normal_cdf(za), pb = normal_cdf(zb);
    for (auto& x : d) {
        const double target = pa + rng.uniform() * (pb - pa);
        double lo = za, hi = zb;
        for (int it = 0; it < 60; ++it) {
            const double mid = 0.5 * (lo + hi);
            (normal_cdf(mid) < target ? lo : hi) = mid;
        }
        x = std::clamp(std::exp(l.mu + l.sigma * 0.5 * (lo + hi)), d_min, d_max);
    }
}
}  // namespace

double law_mean_square_diameter(SizeLaw law, double d_min, double d_max) {
    if (law == SizeLaw::paper_cell_height)
        return mean_square_diameter_for_height(k_paper_height, k_paper_particles,
                                               k_paper_void_ratio, k_paper_aspect);
    // p(d) ∝ d^k: mean d² = ∫ d^(k+2) / ∫ d^k over the range.
    const double k = area_median_exponent(d_min, d_max);
    return power_integral(d_min, d_max, k + 2.0) / power_integral(d_min, d_max, k);
}

std::vector<double> sample_diameters(std::size_t n, double d_min, double d_max, std::uint64_t seed,
                                     SizeLaw law) {
    Random rng(seed);
    std::vector<double> d(n);
    if (law == SizeLaw::paper_cell_height) {
        fill_log_normal(d, d_min, d_max, rng);
    } else {
        fill_power_law(d, d_min, d_max, rng);
    }
    const double median = area_weighted_median(d);
    for (auto& x : d) x /= median;
    return d;
}

}  // namespace demlab::assembly
