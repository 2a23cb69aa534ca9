#include "analysis/shear_bands.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace demlab::analysis {
namespace {

double periodic_distance(double a, double b, double l) {
    double d = std::fmod(std::abs(a - b), l);
    return std::min(d, l - d);
}

double wrap(double x, double l) {
    const double w = std::fmod(x, l);
    return w < 0 ? w + l : w;
}

void validate(const StrainProfiles& p, const BandOptions& o) {
    if (!(p.l2 > 0.0)) throw std::invalid_argument("profiles.l2 must be > 0");
    const std::size_t m = p.x2.size();
    if (m < 3) throw std::invalid_argument("profiles.x2 needs at least 3 slices");
    if (p.gamma.size() < 2 || p.mean_gamma.size() != p.gamma.size())
        throw std::invalid_argument("profiles.gamma needs at least 2 rows, one mean_gamma each");
    for (std::size_t r = 0; r < p.gamma.size(); ++r) {
        if (p.gamma[r].size() != m)
            throw std::invalid_argument("profiles.gamma[" + std::to_string(r) + "] has " +
                                        std::to_string(p.gamma[r].size()) + " slices, not " +
                                        std::to_string(m));
        if (r > 0 && !(p.mean_gamma[r] > p.mean_gamma[r - 1]))
            throw std::invalid_argument("profiles.mean_gamma[" + std::to_string(r) +
                                        "] does not increase");
    }
    if (!(o.window > 0.0)) throw std::invalid_argument("options.window must be > 0");
    if (!(o.step > 0.0)) throw std::invalid_argument("options.step must be > 0");
    if (!(o.threshold > 1.0)) throw std::invalid_argument("options.threshold must be > 1");
    if (!(o.match_distance > 0.0))
        throw std::invalid_argument("options.match_distance must be > 0");
}

// Row whose mean strain is nearest to g.
std::size_t row_near(const std::vector<double>& mean, double g) {
    const auto it = std::lower_bound(mean.begin(), mean.end(), g);
    if (it == mean.begin()) return 0;
    if (it == mean.end()) return mean.size() - 1;
    const auto k = static_cast<std::size_t>(it - mean.begin());
    return (g - mean[k - 1] <= mean[k] - g) ? k - 1 : k;
}

}  // namespace

CumulativeBand cumulative_band(const StrainProfiles& p, double at_gamma, double near,
                               double search) {
    validate(p, BandOptions{});
    if (!(search > 0.0)) throw std::invalid_argument("search must be > 0");
    if (!(at_gamma > 0.0) || at_gamma > 1.01 * p.mean_gamma.back())
        throw std::invalid_argument("at_gamma " + std::to_string(at_gamma) +
                                    " is outside the profiles' mean strains (0, " +
                                    std::to_string(p.mean_gamma.back()) + "]");
    const std::size_t row = row_near(p.mean_gamma, at_gamma);
    const auto m = static_cast<int>(p.x2.size());
    CumulativeBand b;
    b.gamma_mean = p.mean_gamma[row];
    std::vector<double> q(p.gamma[row]);
    for (double& v : q) v /= b.gamma_mean;
    std::vector<double> sorted(q);
    std::nth_element(sorted.begin(), sorted.begin() + m / 2, sorted.end());
    b.baseline = sorted[static_cast<std::size_t>(m / 2)];
    int top = -1;
    for (int k = 0; k < m; ++k)
        if (periodic_distance(p.x2[static_cast<std::size_t>(k)], near, p.l2) <= search &&
            (top < 0 || q[static_cast<std::size_t>(k)] > q[static_cast<std::size_t>(top)]))
            top = k;
    if (top < 0) top = static_cast<int>(std::max_element(q.begin(), q.end()) - q.begin());
    b.position = p.x2[static_cast<std::size_t>(top)];
    b.peak = q[static_cast<std::size_t>(top)];
    const double half = b.baseline + 0.5 * (b.peak - b.baseline), h = p.l2 / m;
    const auto at = [&](int k) { return q[static_cast<std::size_t>(((k % m) + m) % m)]; };
    // Walk out from the peak each way to the first slice below half height; interpolate.
    double width = 0.0;
    for (int dir : {-1, 1}) {
        int k = top, steps = 0;
        while (at(k + dir) >= half && steps < m) k += dir, ++steps;
        const double inner = at(k), outer = at(k + dir);
        const double frac = inner > outer ? (inner - half) / (inner - outer) : 0.0;
        width += (steps + frac) * h;
    }
    b.thickness = std::min(width, p.l2);
    return b;
}

std::vector<Band> bands_of(const std::vector<double>& r, double l2, double threshold) {
    const auto m = static_cast<int>(r.size());
    const double h = l2 / m;
    std::vector<Band> out;
    // Start the scan at a slice below the threshold, so that a run across the seam is one run.
    int start = -1;
    for (int k = 0; k < m; ++k)
        if (r[k] <= threshold) {
            start = k;
            break;
        }
    if (start < 0) return out;  // everything above: no band stands out
    auto at = [&](int k) { return r[((k % m) + m) % m]; };
    for (int k = start + 1; k <= start + m; ++k) {
        if (at(k) <= threshold) continue;
        int end = k;
        while (end + 1 < start + m && at(end + 1) > threshold) ++end;
        Band b;
        double w = 0.0, wx = 0.0;
        int peak = k;
        for (int q = k; q <= end; ++q) {
            w += at(q) - 1.0;
            wx += (at(q) - 1.0) * (q + 0.5) * h;  // unwrapped x2 of the slice centre
            if (at(q) > at(peak)) peak = q;
        }
        b.position = wrap(wx / w, l2);
        b.peak_ratio = at(peak);
        b.width_above = (end - k + 1) * h;
        // Full width at half of the peak, from the peak outwards (at most the whole cell).
        const double half = 0.5 * b.peak_ratio;
        double left = 0.0, right = 0.0;
        int q = peak;
        while (q > peak - m + 1 && at(q - 1) >= half) --q;
        left = (peak - q) * h + h * (at(q) - half) / std::max(at(q) - at(q - 1), 1e-300);
        q = peak;
        while (q < peak + m - 1 && at(q + 1) >= half) ++q;
        right = (q - peak) * h + h * (at(q) - half) / std::max(at(q) - at(q + 1), 1e-300);
        b.thickness = std::min(left + right, l2);
        out.push_back(b);
        k = end;
    }
    return out;
}

BandAnalysis find_bands(const StrainProfiles& p, const BandOptions& o) {
    validate(p, o);
    const std::size_t m = p.x2.size();
    BandAnalysis a;
    const double g_last = p.mean_gamma.back();
    for (double g0 = p.mean_gamma.front(); g0 + o.window <= g_last + 1e-12; g0 += o.step) {
        const std::size_t ra = row_near(p.mean_gamma, g0);
        const std::size_t rb = row_near(p.mean_gamma, g0 + o.window);
        if (rb <= ra) continue;
        BandWindow w;
        w.gamma_start = p.mean_gamma[ra];
        w.gamma_end = p.mean_gamma[rb];
        w.ratio.resize(m);
        double mean = 0.0;
        for (std::size_t k = 0; k < m; ++k) mean += p.gamma[rb][k] - p.gamma[ra][k];
        mean /= static_cast<double>(m);
        for (std::size_t k = 0; k < m; ++k)
            w.ratio[k] = mean != 0.0 ? (p.gamma[rb][k] - p.gamma[ra][k]) / mean : 1.0;
        w.bands = bands_of(w.ratio, p.l2, o.threshold);
        a.windows.push_back(std::move(w));
    }
    // Tracks: each band joins the nearest track (by its last position) not yet taken in this
    // window, strongest bands first.
    for (std::size_t wi = 0; wi < a.windows.size(); ++wi) {
        BandWindow& w = a.windows[wi];
        std::vector<std::size_t> order(w.bands.size());
        for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
        std::sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) {
            return w.bands[x].peak_ratio > w.bands[y].peak_ratio;
        });
        std::vector<char> taken(a.tracks.size(), 0);
        for (const std::size_t bi : order) {
            Band& b = w.bands[bi];
            int best = -1;
            double best_d = o.match_distance;
            for (std::size_t t = 0; t < a.tracks.size(); ++t) {
                if (taken[t]) continue;
                const double d = periodic_distance(a.tracks[t].positions.back(), b.position, p.l2);
                if (d <= best_d) best = static_cast<int>(t), best_d = d;
            }
            if (best < 0) {
                best = static_cast<int>(a.tracks.size());
                a.tracks.emplace_back();
                a.tracks.back().first_active = w.gamma_start;
                taken.push_back(0);
            }
            taken[best] = 1;
            BandTrack& t = a.tracks[best];
            t.windows.push_back(static_cast<int>(wi));
            t.positions.push_back(b.position);
            t.thicknesses.push_back(b.thickness);
            t.last_active = w.gamma_end;
            b.track = best;
        }
    }
    const int last = static_cast<int>(a.windows.size()) - 1;
    for (BandTrack& t : a.tracks) {
        t.persistent = !t.windows.empty() && t.windows.back() == last;
        if (!t.persistent) continue;
        std::size_t k = t.windows.size() - 1;
        while (k > 0 && t.windows[k - 1] == t.windows[k] - 1) --k;
        t.persistent_since = a.windows[t.windows[k]].gamma_start;
    }
    return a;
}

std::vector<LoopPoint> phase_loop(const StrainProfiles& p, std::size_t ref, std::size_t row,
                                  double centre, double half_width) {
    const auto m = static_cast<int>(p.x2.size());
    if (ref >= p.gamma.size() || row >= p.gamma.size())
        throw std::invalid_argument("phase_loop: row out of range");
    const double h = p.l2 / m;
    auto d = [&](int k) {
        const int q = ((k % m) + m) % m;
        return p.gamma[row][q] - p.gamma[ref][q];
    };
    std::vector<LoopPoint> out;
    const int c = static_cast<int>(std::floor(wrap(centre, p.l2) / h));
    const int reach = std::min(m / 2, static_cast<int>(std::ceil(half_width / h)));
    for (int k = c - reach; k <= c + reach; ++k)
        out.push_back({(k + 0.5) * h, d(k), (d(k + 1) - d(k - 1)) / (2.0 * h)});
    return out;
}

}  // namespace demlab::analysis
