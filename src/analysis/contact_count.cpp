#include "analysis/contact_count.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace demlab::analysis {

std::vector<int> contact_counts(std::span<const double> x, std::span<const double> y,
                                std::span<const double> r, const SnapshotCell& cell) {
    const std::size_t n = x.size();
    if (y.size() != n || r.size() != n)
        throw std::invalid_argument("contact_counts: x, y and r differ in size");
    if (!(cell.l1 > 0.0) || !(cell.l2 > 0.0))
        throw std::invalid_argument("contact_counts: the cell has no area");
    std::vector<int> count(n, 0);
    if (n < 2) return count;
    const double cut = 2.0 * *std::max_element(r.begin(), r.end());
    // A bin of the reduced coordinates is a parallelogram; its width normal to the sheared side
    // is l1 / sqrt(1 + (offset/l2)^2): bins at least `cut` wide there hold every touching pair
    // in neighbouring bins.
    const double slant = std::sqrt(1.0 + (cell.offset / cell.l2) * (cell.offset / cell.l2));
    if (cell.l1 / slant < 2.0 * cut || cell.l2 < 2.0 * cut)
        throw std::invalid_argument(
            "contact_counts: the cell is less than two of the largest "
            "contact distances across (a disk may touch two images)");
    // Fewer than three bins across would visit a neighbour bin twice: one bin then.
    auto bins_across = [cut](double width) {
        const int b = static_cast<int>(std::floor(width / cut));
        return b < 3 ? 1 : b;
    };
    const int b1 = bins_across(cell.l1 / slant), b2 = bins_across(cell.l2);
    const int r1 = b1 == 1 ? 0 : 1, r2 = b2 == 1 ? 0 : 1;  // neighbour bins each way
    std::vector<double> s(n), t(n);
    std::vector<std::vector<std::size_t>> bins(static_cast<std::size_t>(b1) * b2);
    for (std::size_t i = 0; i < n; ++i) {
        t[i] = y[i] / cell.l2;
        s[i] = (x[i] - cell.offset * t[i]) / cell.l1;
        t[i] -= std::floor(t[i]), s[i] -= std::floor(s[i]);
        const int c1 = std::min(b1 - 1, static_cast<int>(s[i] * b1));
        const int c2 = std::min(b2 - 1, static_cast<int>(t[i] * b2));
        bins[static_cast<std::size_t>(c2) * b1 + c1].push_back(i);
    }
    for (int c2 = 0; c2 < b2; ++c2)
        for (int c1 = 0; c1 < b1; ++c1)
            for (const std::size_t i : bins[static_cast<std::size_t>(c2) * b1 + c1])
                for (int d2 = -r2; d2 <= r2; ++d2)
                    for (int d1 = -r1; d1 <= r1; ++d1) {
                        const int n1 = (c1 + d1 + b1) % b1, n2 = (c2 + d2 + b2) % b2;
                        for (const std::size_t j : bins[static_cast<std::size_t>(n2) * b1 + n1]) {
                            if (j <= i) continue;  // each pair once
                            double ds = s[j] - s[i], dt = t[j] - t[i];
                            ds -= std::round(ds), dt -= std::round(dt);
                            const double dx = ds * cell.l1 + dt * cell.offset, dy = dt * cell.l2;
                            const double reach = r[i] + r[j];
                            if (dx * dx + dy * dy < reach * reach) ++count[i], ++count[j];
                        }
                    }
    return count;
}

}  // namespace demlab::analysis
