#include "analysis/microbands.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace demlab::analysis {
namespace {

// Nearest centroid on the torus through buckets of the reduced coordinates.
class NearestCell {
  public:
    NearestCell(const std::vector<ShearCell>& cells, double l1, double l2, double offset)
        : cells_(cells), l1_(l1), l2_(l2), off_(offset) {
        n1_ = std::max(1, static_cast<int>(l1 / 1.5));
        n2_ = std::max(1, static_cast<int>(l2 / 1.5));
        bins_.resize(static_cast<std::size_t>(n1_) * n2_);
        for (std::size_t k = 0; k < cells.size(); ++k) {
            const auto [b1, b2] = bin_of(cells[k].x1, cells[k].x2);
            bins_[static_cast<std::size_t>(b2) * n1_ + b1].push_back(k);
        }
        reach_ = std::min(l1 / n1_, l2 / n2_);
    }

    std::size_t nearest(double x1, double x2) const {
        const auto [b1, b2] = bin_of(x1, x2);
        double best = std::numeric_limits<double>::infinity();
        std::size_t found = 0;
        const int rmax = std::max(n1_, n2_);
        for (int r = 0; r <= rmax; ++r) {
            for (int d2 = -r; d2 <= r; ++d2)
                for (int d1 = -r; d1 <= r; ++d1) {
                    if (std::max(std::abs(d1), std::abs(d2)) != r) continue;  // the ring only
                    const int c1 = ((b1 + d1) % n1_ + n1_) % n1_,
                              c2 = ((b2 + d2) % n2_ + n2_) % n2_;
                    for (const std::size_t k : bins_[static_cast<std::size_t>(c2) * n1_ + c1]) {
                        const double d = distance2(x1, x2, cells_[k].x1, cells_[k].x2);
                        if (d < best) best = d, found = k;
                    }
                }
            // Everything beyond ring r is at least r bin widths away.
            if (std::isfinite(best) && r * reach_ >= std::sqrt(best)) break;
        }
        return found;
    }

  private:
    std::pair<int, int> bin_of(double x1, double x2) const {
        double s2 = x2 / l2_, s1 = (x1 - off_ * s2) / l1_;
        s1 -= std::floor(s1);
        s2 -= std::floor(s2);
        return {std::min(n1_ - 1, static_cast<int>(s1 * n1_)),
                std::min(n2_ - 1, static_cast<int>(s2 * n2_))};
    }
    double distance2(double ax, double ay, double bx, double by) const {
        double dy = by - ay, dx = bx - ax;
        const double m2 = std::round(dy / l2_);
        dy -= m2 * l2_;
        dx -= m2 * off_;
        dx -= std::round(dx / l1_) * l1_;
        return dx * dx + dy * dy;
    }

    const std::vector<ShearCell>& cells_;
    double l1_, l2_, off_;
    int n1_ = 1, n2_ = 1;
    double reach_ = 1.0;
    std::vector<std::vector<std::size_t>> bins_;
};

}  // namespace

MicrobandMeasures microband_measures(const std::vector<ShearCell>& cells, double l1, double l2,
                                     double offset, const MicrobandOptions& o) {
    if (!(l1 > 0.0) || !(l2 > 0.0))
        throw std::invalid_argument("l1 and l2 must be > 0 (got " + std::to_string(l1) + ", " +
                                    std::to_string(l2) + ")");
    if (!(o.grid > 0.0)) throw std::invalid_argument("options.grid must be > 0");
    if (cells.empty()) throw std::invalid_argument("cells is empty");
    MicrobandMeasures m;
    double area = 0.0, sum = 0.0;
    for (std::size_t k = 0; k < cells.size(); ++k) {
        const ShearCell& c = cells[k];
        if (!(c.area > 0.0) || !std::isfinite(c.ratio))
            throw std::invalid_argument("cells[" + std::to_string(k) +
                                        "]: area must be > 0 and ratio finite");
        area += c.area;
        sum += c.area * c.ratio;
        for (int t = 0; t < 2; ++t)
            if (std::abs(c.ratio) > o.thresholds[t]) m.area_fraction_above[t] += c.area;
    }
    m.mean_ratio = sum / area;
    double var = 0.0;
    for (const ShearCell& c : cells)
        var += c.area * (c.ratio - m.mean_ratio) * (c.ratio - m.mean_ratio);
    m.std_ratio = std::sqrt(var / area);
    for (double& f : m.area_fraction_above) f /= area;

    // The field on a grid of the reduced coordinates.
    const int n1 = std::max(1, static_cast<int>(std::lround(l1 / o.grid)));
    const int n2 = std::max(2, static_cast<int>(std::lround(l2 / o.grid)));
    const double h = l2 / n2;
    const NearestCell nearest(cells, l1, l2, offset);
    std::vector<double> f(static_cast<std::size_t>(n1) * n2);
    for (int j = 0; j < n2; ++j) {
        const double s2 = (j + 0.5) / n2;
        for (int i = 0; i < n1; ++i) {
            const double s1 = (i + 0.5) / n1;
            const std::size_t k = nearest.nearest(l1 * s1 + offset * s2, l2 * s2);
            f[static_cast<std::size_t>(i) * n2 + j] = cells[k].ratio - m.mean_ratio;
        }
    }
    const double max_lag = o.max_lag > 0.0 ? std::min(o.max_lag, 0.5 * l2) : 0.5 * l2;
    const int kmax = std::max(1, static_cast<int>(max_lag / h));
    std::vector<double> c(kmax + 1, 0.0);
    for (int i = 0; i < n1; ++i) {
        const double* col = &f[static_cast<std::size_t>(i) * n2];
        for (int k = 0; k <= kmax; ++k) {
            double s = 0.0;
            for (int j = 0; j < n2; ++j) s += col[j] * col[(j + k) % n2];
            c[k] += s;
        }
    }
    const double c0 = c[0];
    for (double& v : c) v = c0 > 0.0 ? v / c0 : 0.0;
    m.lags.resize(c.size());
    for (int k = 0; k <= kmax; ++k) m.lags[k] = k * h;
    m.correlation = c;

    // Half width at half maximum, interpolated between grid lags.
    m.correlation_fwhm = std::numeric_limits<double>::quiet_NaN();
    for (int k = 1; k <= kmax; ++k)
        if (c[k] <= 0.5) {
            m.correlation_fwhm = 2.0 * h * ((k - 1) + (c[k - 1] - 0.5) / (c[k - 1] - c[k]));
            break;
        }
    m.thickness = m.correlation_fwhm / (1.0 - std::min(m.area_fraction_above[0], 0.99));
    // The secondary maximum on C smoothed over ±0.5 D50 (sampling noise makes spurious wiggles).
    const int w = std::max(1, static_cast<int>(std::lround(0.5 / h)));
    std::vector<double> s(c.size());
    for (int k = 0; k <= kmax; ++k) {
        double acc = 0.0;
        int cnt = 0;
        for (int q = std::max(0, k - w); q <= std::min(kmax, k + w); ++q) acc += c[q], ++cnt;
        s[k] = acc / cnt;
    }
    m.spacing = std::numeric_limits<double>::quiet_NaN();
    int kmin = -1;
    for (int k = 1; k + 1 <= kmax; ++k)
        if (s[k] < s[k - 1] && s[k] <= s[k + 1]) {
            kmin = k;
            break;
        }
    if (kmin > 0)
        for (int k = kmin + 1; k + 1 <= kmax; ++k)
            if (s[k] >= s[k - 1] && s[k] > s[k + 1]) {
                // Vertex of the parabola through the three smoothed points.
                const double den = s[k - 1] - 2.0 * s[k] + s[k + 1];
                const double dk = den != 0.0 ? 0.5 * (s[k - 1] - s[k + 1]) / den : 0.0;
                m.spacing = (k + dk) * h;
                m.spacing_correlation = c[k];
                break;
            }
    return m;
}

}  // namespace demlab::analysis
