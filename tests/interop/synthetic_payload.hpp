#pragma once
// Small hand-made payloads for the export tests. write_synthetic_payload: a few time-series and
// profile rows and two snapshots in strongly sheared cells (offset -0.45 l1 and +0.37 l1), with
// disks right next to the cell's slanted sides, so a box written the wrong way round moves
// particles in LAMMPS' remap. write_synthetic_series_iii_payload: Series III as a run writes it
// for the exports' time: the cell never shears (gamma = 0 in every snapshot) while lambda, the
// peak strain, increases; a different particle count and a body_force column.
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <random>
#include <vector>

#include "store/payload_writer.hpp"

namespace demlab::test {

struct SyntheticCell {
    double l1, l2, offset, shear, gamma;
    double lambda = gamma;  ///< the driving measure (= gamma but for Series III)
};

inline const std::vector<SyntheticCell>& synthetic_cells() {
    static const std::vector<SyntheticCell> cells{{12.0, 10.0, -5.4, -0.54, 0.0},
                                                  {12.0, 10.5, 4.44, 1.5657, 0.02}};
    return cells;
}

/// One snapshot group /snapshots/000k in `c` with random disks (three next to the slanted sides).
inline void write_synthetic_snapshot(store::PayloadWriter& w, std::size_t k, const SyntheticCell& c,
                                     std::size_t particles, std::mt19937_64& rng,
                                     bool body_force = false) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const std::string g = "/snapshots/000" + std::to_string(k);
    std::vector<std::int32_t> id(particles);
    std::vector<double> x(particles), y(particles), r(particles), u1(particles), rot(particles),
        bf(particles);
    for (std::size_t i = 0; i < particles; ++i) {
        double s1 = u(rng), s2 = u(rng);
        if (i == 0) s1 = 0.999, s2 = 0.999;  // corners next to the slanted sides
        if (i == 1) s1 = 0.001, s2 = 0.999;
        if (i == 2) s1 = 0.999, s2 = 0.001;
        id[i] = static_cast<std::int32_t>(i);
        x[i] = c.l1 * s1 + c.offset * s2;
        y[i] = c.l2 * s2;
        r[i] = 0.3 + 0.2 * u(rng);
        u1[i] = u(rng) - 0.5;
        rot[i] = 1e-3 * (u(rng) - 0.5);
        if (body_force) bf[i] = 0.1 / 3.0 * (u(rng) - 0.5);  // no draw otherwise: same disks
    }
    const hsize_t n = particles;
    w.write_array(g + "/id", id, {n}, {"1", "particle id"});
    w.write_array(g + "/x", x, {n}, {"D50", "x1 (wrapped)"});
    w.write_array(g + "/y", y, {n}, {"D50", "x2 (wrapped)"});
    w.write_array(g + "/r", r, {n}, {"D50", "radius"});
    w.write_array(g + "/u1", u1, {n}, {"D50", "displacement"});
    w.write_array(g + "/rotation", rot, {n}, {"rad", "rotation"});
    if (body_force) w.write_array(g + "/body_force", bf, {n}, {"p0 D50", "body force"});
    w.set_attribute(g, "gamma", c.gamma);
    w.set_attribute(g, "lambda", c.lambda);
    w.set_attribute(g, "step", static_cast<std::int64_t>(1000 * (k + 1)));
    w.set_attribute(g, "l1", c.l1);
    w.set_attribute(g, "l2", c.l2);
    w.set_attribute(g, "offset", c.offset);
    w.set_attribute(g, "shear", c.shear);
}

/// Writes the payload (complete, `final`); `snapshots` = false leaves /snapshots out.
inline void write_synthetic_payload(const std::filesystem::path& final, bool snapshots = true,
                                    std::size_t particles = 40) {
    store::RootInfo info{R"({"series":"I"})", "h", 7, "test", "I", ""};
    auto w = store::PayloadWriter::create(final, info);
    const std::size_t rows = 5, slices = 4;
    w.create_table("/timeseries/step", 1, {"1", "integration step"});
    w.create_table("/timeseries/gamma", 1, {"1", "shear strain"});
    w.create_table("/timeseries/sigma21", 1, {"p0", "shear stress"});
    w.create_table("/profiles/step", 1, {"1", "integration step"});
    w.create_table("/profiles/gamma", 1, {"1", "shear strain"});
    w.create_table("/profiles/sigma21_strip", slices, {"p0", "slice shear stress"});
    w.create_table("/profiles/u1", slices, {"D50", "slice mean u1"});
    for (std::size_t i = 0; i < rows; ++i) {
        const double step = 100.0 * static_cast<double>(i), g = 1e-3 * static_cast<double>(i);
        const double s21 = 0.1 / 3.0 * static_cast<double>(i) + 1e-17;  // not short in decimal
        w.append_row("/timeseries/step", std::span(&step, 1));
        w.append_row("/timeseries/gamma", std::span(&g, 1));
        w.append_row("/timeseries/sigma21", std::span(&s21, 1));
        w.append_row("/profiles/step", std::span(&step, 1));
        w.append_row("/profiles/gamma", std::span(&g, 1));
        std::vector<double> a(slices), b(slices);
        for (std::size_t j = 0; j < slices; ++j) {
            a[j] = std::sin(static_cast<double>(i * slices + j));
            b[j] = -std::exp(static_cast<double>(j) - static_cast<double>(i));
        }
        w.append_row("/profiles/sigma21_strip", a);
        w.append_row("/profiles/u1", b);
    }
    if (snapshots) {
        std::mt19937_64 rng(3);
        for (std::size_t k = 0; k < synthetic_cells().size(); ++k)
            write_synthetic_snapshot(w, k, synthetic_cells()[k], particles, rng);
    }
    w.finalize(0.1, 1000);
}

/// The Series III-like snapshots: an unsheared cell, gamma 0, lambda increasing.
inline const std::vector<SyntheticCell>& synthetic_series_iii_cells() {
    static const std::vector<SyntheticCell> cells{{12.0, 10.0, 0.0, 0.0, 0.0, 0.0},
                                                  {12.0, 10.1, 0.0, 0.0, 0.0, 0.0025},
                                                  {12.0, 10.2, 0.0, 0.0, 0.0, 0.005}};
    return cells;
}

/// A Series III payload (root `series` "III", /timeseries/lambda the driving measure, gamma 0):
/// snapshots at synthetic_series_iii_cells(), `particles` disks each.
inline void write_synthetic_series_iii_payload(const std::filesystem::path& final,
                                               std::size_t particles = 25) {
    store::RootInfo info{R"({"series":"III"})", "h", 7, "test", "III", ""};
    auto w = store::PayloadWriter::create(final, info);
    const std::size_t slices = 4;
    for (const auto* t : {"/timeseries", "/profiles"}) {
        const std::string group = t;
        w.create_table(group + "/step", 1, {"1", "integration step"});
        w.create_table(group + "/gamma", 1, {"1", "shear strain"});
        w.create_table(group + "/lambda", 1, {"1", "driving measure (peak strain Gamma)"});
    }
    w.create_table("/profiles/u1", slices, {"D50", "slice mean u1"});
    for (std::size_t i = 0; i < 6; ++i) {
        const double step = 100.0 * static_cast<double>(i), g = 0.0,
                     l = 1e-3 * static_cast<double>(i);
        for (const auto* t : {"/timeseries", "/profiles"}) {
            const std::string group = t;
            w.append_row(group + "/step", std::span(&step, 1));
            w.append_row(group + "/gamma", std::span(&g, 1));
            w.append_row(group + "/lambda", std::span(&l, 1));
        }
        std::vector<double> u1(slices);
        for (std::size_t j = 0; j < slices; ++j)
            u1[j] = l * std::cos(static_cast<double>(j) * 1.5707963267948966);
        w.append_row("/profiles/u1", u1);
    }
    std::mt19937_64 rng(5);
    for (std::size_t k = 0; k < synthetic_series_iii_cells().size(); ++k)
        write_synthetic_snapshot(w, k, synthetic_series_iii_cells()[k], particles, rng,
                                 /*body_force=*/true);
    w.finalize(0.1, 1000);
}

}  // namespace demlab::test
