#include "analysis/phase_fold.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "analysis/moduli_fit.hpp"

namespace demlab::analysis {

namespace {
double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t m = v.size() / 2;
    return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

void require_increasing(std::span<const double> v, const char* name, std::size_t at_least) {
    if (v.size() < at_least)
        throw FitError(std::string(name) + ": needs at least " + std::to_string(at_least) +
                       " values");
    for (std::size_t k = 0; k < v.size(); ++k) {
        if (!std::isfinite(v[k]))
            throw FitError(std::string(name) + ": value " + std::to_string(k) + " is not finite");
        if (k > 0 && !(v[k] > v[k - 1]))
            throw FitError(std::string(name) + ": values must increase");
    }
}

}  // namespace

double interpolate(const std::vector<double>& x, const std::vector<double>& y, double g) {
    auto hi = std::lower_bound(x.begin(), x.end(), g);
    if (hi == x.begin()) return y.front();
    if (hi == x.end()) return y.back();  // beyond the last point: its value, not past the end
    const auto k = static_cast<std::size_t>(hi - x.begin());
    const double x0 = x[k - 1], x1 = x[k];
    return x1 > x0 ? y[k - 1] + (y[k] - y[k - 1]) * (g - x0) / (x1 - x0) : y[k];
}

PhasePoint fold(const PhasePoint& p) {
    // γ = 0 exactly stays as it is: the fold of γ'' is then undefined and either sign is an image.
    const double s = p.gamma < 0.0 ? -1.0 : 1.0;
    return {s * p.gamma, std::abs(p.gamma_p), s * p.gamma_pp, s * p.sigma21};
}

FoldedCurve fold_curve(std::span<const double> gamma, std::span<const double> gamma_p,
                       std::span<const double> gamma_pp, std::span<const double> sigma21,
                       double min_gamma) {
    const std::size_t n = gamma.size();
    if (gamma_p.size() != n || gamma_pp.size() != n || sigma21.size() != n)
        throw FitError("fold_curve: gamma, gamma', gamma'' and sigma21 must have the same length");
    if (n < 2) throw FitError("fold_curve: a curve needs at least 2 points");
    if (!(min_gamma >= 0.0)) throw FitError("fold_curve: min_gamma must be >= 0");
    double sign = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
        if (!std::isfinite(gamma[k]) || !std::isfinite(gamma_p[k]) || !std::isfinite(gamma_pp[k]) ||
            !std::isfinite(sigma21[k]))
            throw FitError("fold_curve: point " + std::to_string(k) + " is not finite");
        if (std::abs(gamma[k]) <= min_gamma) continue;
        const double s = gamma[k] < 0.0 ? -1.0 : 1.0;
        if (sign != 0.0 && s != sign)
            throw FitError("fold_curve: gamma changes sign at point " + std::to_string(k) +
                           " (not a proportional path; fold each branch separately)");
        sign = s;
    }
    if (sign == 0.0)
        throw FitError("fold_curve: |gamma| never exceeds min_gamma: the ratios are undefined");

    FoldedCurve c;
    std::vector<double> r_pp, r_p;
    for (std::size_t k = 0; k < n; ++k) {
        const double g = sign * gamma[k];
        if (!c.gamma.empty() && g < c.gamma.back())
            throw FitError("fold_curve: |gamma| decreases at point " + std::to_string(k) +
                           " (unloading)");
        c.gamma.push_back(g);
        c.sigma21.push_back(sign * sigma21[k]);
        if (std::abs(gamma[k]) > min_gamma) {
            r_pp.push_back(gamma_pp[k] / gamma[k]);  // invariant under the fold (odd over odd)
            r_p.push_back(std::abs(gamma_p[k] / gamma[k]));
        }
    }
    c.ratio_pp = median(r_pp);
    c.ratio_p = median(r_p);
    return c;
}

std::vector<AveragedCurve> average_curves(std::span<const FoldedCurve> curves,
                                          std::span<const double> edges_pp,
                                          std::span<const double> edges_p,
                                          std::span<const double> gamma_grid,
                                          std::size_t max_samples) {
    require_increasing(edges_pp, "edges_pp", 2);
    require_increasing(edges_p, "edges_p", 2);
    require_increasing(gamma_grid, "gamma_grid", 1);
    if (max_samples == 0) throw FitError("max_samples must be >= 1");
    auto bin_of = [](std::span<const double> edges, double v) -> long {
        if (!(v >= edges.front()) || !(v < edges.back())) return -1;
        return static_cast<long>(std::upper_bound(edges.begin(), edges.end(), v) - edges.begin()) -
               1;
    };
    const std::size_t np = edges_p.size() - 1;
    std::vector<std::vector<const FoldedCurve*>> members((edges_pp.size() - 1) * np);
    for (const FoldedCurve& c : curves) {
        const long i = bin_of(edges_pp, c.ratio_pp), j = bin_of(edges_p, c.ratio_p);
        if (i < 0 || j < 0) continue;
        auto& m = members[static_cast<std::size_t>(i) * np + static_cast<std::size_t>(j)];
        if (m.size() < max_samples) m.push_back(&c);
    }
    std::vector<AveragedCurve> out;
    for (std::size_t b = 0; b < members.size(); ++b) {
        if (members[b].empty()) continue;
        AveragedCurve a;
        a.ratio_pp_lo = edges_pp[b / np];
        a.ratio_pp_hi = edges_pp[b / np + 1];
        a.ratio_p_lo = edges_p[b % np];
        a.ratio_p_hi = edges_p[b % np + 1];
        a.samples = members[b].size();
        std::vector<double> values;
        for (const double g : gamma_grid) {
            values.clear();
            for (const FoldedCurve* c : members[b])
                if (g >= c->gamma.front() && g <= c->gamma.back())
                    values.push_back(interpolate(c->gamma, c->sigma21, g));
            if (values.empty()) continue;
            const auto m = values.size();
            double mean = 0.0, var = 0.0;
            for (double v : values) mean += v / static_cast<double>(m);
            for (double v : values)
                var += (v - mean) * (v - mean) / static_cast<double>(m > 1 ? m - 1 : 1);
            a.gamma.push_back(g);
            a.mean.push_back(mean);
            a.standard_error.push_back(std::sqrt(var / static_cast<double>(m)));
            a.count.push_back(m);
        }
        out.push_back(std::move(a));
    }
    return out;
}

}  // namespace demlab::analysis
