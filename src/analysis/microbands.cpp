#include "analysis/microbands.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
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

namespace {

// The normalized autocorrelation of a field on the n1 × n2 grid of reduced coordinates, at lags
// (di, dj) with |di| ≤ I, 0 ≤ dj ≤ J (C(−Δ) = C(Δ) gives the rest), only where `needed` says.
class LagCorrelation {
  public:
    LagCorrelation(const std::vector<double>& f, int n1, int n2, int I, int J,
                   const std::vector<char>& needed)
        : I_(I), J_(J), c_(static_cast<std::size_t>(2 * I + 1) * (J + 1), 0.0) {
        for (int dj = 0; dj <= J; ++dj)
            for (int di = -I; di <= I; ++di) {
                const std::size_t slot = index(di, dj);
                if (!needed[slot]) continue;
                const int sh = ((di % n1) + n1) % n1;
                double s0 = 0.0, s1 = 0.0;
                for (int j = 0; j < n2; ++j) {
                    const double* a = &f[static_cast<std::size_t>(j) * n1];
                    const double* b = &f[static_cast<std::size_t>((j + dj) % n2) * n1];
                    // a[i] b[(i + sh) mod n1] in two contiguous runs.
                    for (int i = 0; i + sh < n1; ++i) s0 += a[i] * b[i + sh];
                    for (int i = n1 - sh; i < n1; ++i) s1 += a[i] * b[i + sh - n1];
                }
                c_[slot] = s0 + s1;
            }
        const double c0 = c_[index(0, 0)];
        for (double& v : c_) v /= c0;
    }

    static std::size_t slot_count(int I, int J) {
        return static_cast<std::size_t>(2 * I + 1) * (J + 1);
    }
    std::size_t index(int di, int dj) const {
        return static_cast<std::size_t>(dj) * (2 * I_ + 1) + (di + I_);
    }
    double at(int di, int dj) const { return dj < 0 ? c_[index(-di, -dj)] : c_[index(di, dj)]; }
    /// Bilinear in lag-index space (a along the grid's first axis, b along its second).
    double bilinear(double a, double b) const {
        const int a0 = static_cast<int>(std::floor(a)), b0 = static_cast<int>(std::floor(b));
        const double u = a - a0, v = b - b0;
        return (1 - u) * (1 - v) * at(a0, b0) + u * (1 - v) * at(a0 + 1, b0) +
               (1 - u) * v * at(a0, b0 + 1) + u * v * at(a0 + 1, b0 + 1);
    }

  private:
    int I_, J_;
    std::vector<double> c_;
};

struct PeakShape {
    double theta = 0.0, fwhm_normal = 0.0, fwhm_along = 0.0;
    bool along_truncated = false, normal_truncated = false;
};

// The central peak of C above ½ along rays: θ from the region's second moments, widths along θ
// and its normal.
class PeakReader {
  public:
    PeakReader(const LagCorrelation& c, int n1, int n2, double l1, double l2, double off,
               double window)
        : c_(c),
          n1_(n1),
          n2_(n2),
          l1_(l1),
          l2_(l2),
          off_(off),
          window_(window),
          dr_(0.25 * std::min(l1 / n1, l2 / n2)) {}

    /// First radius along direction psi where C falls to ½ (the window if it does not).
    double half_radius(double psi, bool& truncated) const {
        const double u1 = std::cos(psi), u2 = std::sin(psi);
        double prev = 1.0, r_prev = 0.0;
        truncated = false;
        for (double r = dr_; r <= window_ + 1e-12; r += dr_) {
            const double b = r * u2 * n2_ / l2_, a = (r * u1 - b * off_ / n2_) * n1_ / l1_;
            const double v = c_.bilinear(a, b);
            if (v <= 0.5) return r_prev + dr_ * (prev - 0.5) / (prev - v);
            prev = v, r_prev = r;
        }
        truncated = true;
        return window_;
    }

    PeakShape shape() const {
        constexpr int rays = 180;
        const double pi = std::acos(-1.0);
        double m11 = 0.0, m12 = 0.0, m22 = 0.0;
        bool t = false;
        for (int k = 0; k < rays; ++k) {
            const double psi = pi * k / rays, r = half_radius(psi, t), r4 = r * r * r * r;
            m11 += r4 * std::cos(psi) * std::cos(psi);
            m12 += r4 * std::cos(psi) * std::sin(psi);
            m22 += r4 * std::sin(psi) * std::sin(psi);
        }
        const double alpha = 0.5 * std::atan2(2.0 * m12, m11 - m22);  // (−π/2, π/2]
        PeakShape s;
        s.theta = alpha * 180.0 / pi;
        if (s.theta <= -90.0) s.theta += 180.0;
        s.fwhm_along = 2.0 * half_radius(alpha, s.along_truncated);
        s.fwhm_normal = 2.0 * half_radius(alpha + 0.5 * pi, s.normal_truncated);
        return s;
    }

  private:
    const LagCorrelation& c_;
    int n1_, n2_;
    double l1_, l2_, off_, window_, dr_;
};

}  // namespace

MicrobandAxes microband_axes(const std::vector<ShearCell>& cells, double l1, double l2,
                             double offset, const MicrobandAxesOptions& o) {
    if (!(l1 > 0.0)) throw std::invalid_argument("l1 must be > 0 (got " + std::to_string(l1) + ")");
    if (!(l2 > 0.0)) throw std::invalid_argument("l2 must be > 0 (got " + std::to_string(l2) + ")");
    if (!std::isfinite(offset)) throw std::invalid_argument("offset must be finite");
    if (!(o.grid > 0.0)) throw std::invalid_argument("options.grid must be > 0");
    if (!(o.window > 0.0)) throw std::invalid_argument("options.window must be > 0");
    if (o.permutations < 0) throw std::invalid_argument("options.permutations must be >= 0");
    if (!std::isfinite(o.threshold))
        throw std::invalid_argument("options.threshold must be finite");
    if (cells.empty()) throw std::invalid_argument("cells is empty");
    double area = 0.0;
    for (std::size_t k = 0; k < cells.size(); ++k) {
        const ShearCell& c = cells[k];
        const auto name = [k] { return "cells[" + std::to_string(k) + "]"; };
        if (!(c.area > 0.0) || !std::isfinite(c.area))
            throw std::invalid_argument(name() + ".area must be > 0 and finite");
        if (!std::isfinite(c.x1) || !std::isfinite(c.x2))
            throw std::invalid_argument(name() + ": centroid must be finite");
        if (!std::isfinite(c.ratio)) throw std::invalid_argument(name() + ".ratio must be finite");
        area += c.area;
    }

    // The grid (as microband_measures) and each point's nearest cell, shared by the nulls.
    const int n1 = std::max(2, static_cast<int>(std::lround(l1 / o.grid)));
    const int n2 = std::max(2, static_cast<int>(std::lround(l2 / o.grid)));
    const NearestCell nearest(cells, l1, l2, offset);
    std::vector<std::size_t> owner(static_cast<std::size_t>(n1) * n2);
    for (int j = 0; j < n2; ++j) {
        const double s2 = (j + 0.5) / n2;
        for (int i = 0; i < n1; ++i)
            owner[static_cast<std::size_t>(j) * n1 + i] =
                nearest.nearest(l1 * (i + 0.5) / n1 + offset * s2, l2 * s2);
    }

    // Lags within the window, plus the cells a bilinear read at the window's edge touches.
    const double window = std::min(o.window, 0.5 * std::min(l1, l2));
    const double h1 = l1 / n1, h2 = l2 / n2, s21 = offset / n2;  // a2/n2 = (s21, h2)
    const int J = static_cast<int>(std::ceil(window / h2)) + 1;
    const int I = static_cast<int>(std::ceil((window + J * std::abs(s21)) / h1)) + 1;
    const double reach = window + std::hypot(h1 + std::abs(s21), h2) + 1e-9;
    std::vector<char> needed(LagCorrelation::slot_count(I, J), 0);
    for (int dj = 0; dj <= J; ++dj)
        for (int di = -I; di <= I; ++di)
            needed[static_cast<std::size_t>(dj) * (2 * I + 1) + (di + I)] =
                std::hypot(di * h1 + dj * s21, dj * h2) <= reach;

    // One measurement of a ratio assignment (cell k gets ratios[perm[k]]).
    const auto measure = [&](const std::vector<std::size_t>& perm, double& share, PeakShape& s) {
        share = 0.0;
        for (std::size_t k = 0; k < cells.size(); ++k)
            if (std::abs(cells[perm[k]].ratio) > o.threshold) share += cells[k].area;
        share /= area;
        std::vector<double> f(owner.size());
        double mean = 0.0;
        for (std::size_t g = 0; g < owner.size(); ++g) mean += f[g] = cells[perm[owner[g]]].ratio;
        mean /= static_cast<double>(f.size());
        double var = 0.0, scale = 0.0;
        for (double& v : f) {
            scale = std::max(scale, std::abs(v));
            v -= mean;
            var += v * v;
        }
        if (!(std::sqrt(var / static_cast<double>(f.size())) > 1e-12 * (1.0 + scale)))
            return false;  // uniform
        const LagCorrelation c(f, n1, n2, I, J, needed);
        s = PeakReader(c, n1, n2, l1, l2, offset, window).shape();
        return true;
    };

    const double nan = std::numeric_limits<double>::quiet_NaN();
    MicrobandAxes m;
    m.window = window;
    std::vector<std::size_t> perm(cells.size());
    for (std::size_t k = 0; k < perm.size(); ++k) perm[k] = k;
    PeakShape s;
    if (!measure(perm, m.area_share, s)) {
        m.theta = m.fwhm_normal = m.fwhm_along = m.thickness_normal = m.anisotropy = nan;
        m.null_thickness_normal = m.null_thickness_normal_sd = nan;
        m.null_anisotropy = m.null_anisotropy_sd = m.null_fwhm_along = nan;
        return m;
    }
    const double keep = 1.0 - std::min(m.area_share, 0.99);
    m.theta = s.theta;
    m.fwhm_along = s.fwhm_along;
    m.along_truncated = s.along_truncated;
    m.fwhm_normal = s.normal_truncated ? nan : s.fwhm_normal;
    m.thickness_normal = m.fwhm_normal / keep;
    m.anisotropy = m.fwhm_along / m.fwhm_normal;

    // The nulls: Fisher–Yates with mt19937_64 (whose output the standard fixes).
    std::mt19937_64 rng(o.seed);
    double st = 0.0, st2 = 0.0, sa = 0.0, sa2 = 0.0, sl = 0.0;
    int count = 0;
    for (int p = 0; p < o.permutations; ++p) {
        for (std::size_t k = perm.size(); k > 1; --k) std::swap(perm[k - 1], perm[rng() % k]);
        double share = 0.0;
        PeakShape q;
        if (!measure(perm, share, q) || q.normal_truncated) continue;
        const double t = q.fwhm_normal / (1.0 - std::min(share, 0.99)),
                     a = q.fwhm_along / q.fwhm_normal;
        st += t, st2 += t * t, sa += a, sa2 += a * a, sl += q.fwhm_along, ++count;
    }
    if (count == 0) {
        m.null_thickness_normal = m.null_thickness_normal_sd = nan;
        m.null_anisotropy = m.null_anisotropy_sd = m.null_fwhm_along = nan;
        return m;
    }
    const auto sd = [count](double s1, double s2) {
        return count > 1 ? std::sqrt(std::max(0.0, (s2 - s1 * s1 / count) / (count - 1))) : 0.0;
    };
    m.null_thickness_normal = st / count;
    m.null_thickness_normal_sd = sd(st, st2);
    m.null_anisotropy = sa / count;
    m.null_anisotropy_sd = sd(sa, sa2);
    m.null_fwhm_along = sl / count;
    return m;
}

}  // namespace demlab::analysis
