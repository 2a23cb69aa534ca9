#pragma once
// A tiny packing for the cases that need many steps or their own material, given to the runner
// as an imported xyr file: a loose polydisperse triangular lattice that the import compacts and
// equilibrates at p0 with the spec's material in a fraction of a second. Generating a 100-disk
// packing instead costs millions of steps (small packings miss the void-ratio window and are
// compacted again), which the CI's time budget cannot pay for every material.
#include <cmath>
#include <cstdint>
#include <sstream>
#include <string>

#include "stability_checks.hpp"

namespace demlab::test {

/// xyr text of cols x rows disks (rows even, so the lattice is periodic), diameters 0.7..1.2 D50
/// from a fixed integer hash of `seed`, spacing 1.25 D50: no overlaps, packing fraction ~0.5.
inline std::string loose_lattice_xyr(int cols = 6, int rows = 12, std::uint32_t seed = 12345u) {
    const double a = 1.25, h = a * std::sqrt(3.0) / 2.0;
    std::ostringstream out;
    out.precision(17);
    out << "box " << cols * a << ' ' << rows * h << '\n';
    std::uint32_t state = seed;
    for (int j = 0; j < rows; ++j) {
        for (int i = 0; i < cols; ++i) {
            state = state * 1664525u + 1013904223u;  // LCG: the same text on every platform
            const double u = static_cast<double>(state >> 8) / 16777216.0;
            const double x = (i + 0.5 * (j % 2) + 0.25) * a, y = (j + 0.5) * h;
            out << x << ' ' << y << ' ' << 0.5 * (0.7 + 0.5 * u) << '\n';
        }
    }
    return out.str();
}

inline constexpr int kTinyParticles = 72;

/// The base spec of a series on the tiny imported packing.
inline nlohmann::json tiny_spec(const std::string& series, int cols = 6, int rows = 12,
                                std::uint32_t seed = 12345u) {
    nlohmann::json s = base_spec(series);
    s["assembly"] = {
        {"import", {{"format", "xyr"}, {"content", loose_lattice_xyr(cols, rows, seed)}}}};
    return s;
}

}  // namespace demlab::test
