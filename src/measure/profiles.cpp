#include "measure/profiles.hpp"

#include <algorithm>
#include <cmath>

namespace demlab::measure {

SliceProfiles measure_slices(const dem::Simulation& sim, int slices) {
    SliceProfiles p;
    const int m = std::max(1, slices);
    p.slices = m;
    p.l1 = sim.cell().l1();
    p.l2 = sim.cell().l2();
    const double h = p.l2 / m;
    auto zeros = [m] { return std::vector<double>(static_cast<std::size_t>(m), 0.0); };
    p.centre = zeros();
    for (int k = 0; k < m; ++k) p.centre[k] = (k + 0.5) * h;
    p.count = p.u1 = p.u2 = p.u1_fluct = p.dilation = p.sigma21_strip = p.sigma21_surface =
        p.body_force = p.net_force = zeros();
    p.rotation_mean = p.rotation_std = p.spin_std = p.spin_mean = zeros();
    std::vector<double> mass = zeros(), rot2 = zeros(), spin2 = zeros(), bsum = zeros(),
                        fsum = zeros(), u2_fluct = zeros();

    const std::size_t n = sim.size();
    std::vector<int> slice_of(n);
    std::vector<double> height(n);
    const bool body = sim.body_forces_enabled();
    for (std::size_t i = 0; i < n; ++i) {
        const double s = sim.height_fraction(i);
        const int k = std::min(m - 1, static_cast<int>(s * m));
        slice_of[i] = k;
        height[i] = s * p.l2;
        const double mi = sim.mass(i);
        const dem::Vec2 u = sim.displacement(i);
        p.count[k] += 1.0;
        mass[k] += mi;
        p.u1[k] += mi * u.x;
        p.u2[k] += mi * u.y;
        const dem::Vec2 fluct = sim.fluctuation_displacement(i);
        p.u1_fluct[k] += mi * fluct.x;
        u2_fluct[k] += mi * fluct.y;
        const double th = sim.rotation_from_reference(i);
        p.rotation_mean[k] += th;
        rot2[k] += th * th;
        p.spin_mean[k] += sim.spin(i);
        spin2[k] += sim.spin(i) * sim.spin(i);
        if (body) bsum[k] += sim.body_force_x()[i];
        fsum[k] += sim.net_force(i).x;
    }
    // Contacts: strip (particle) form, and tractions across slice boundaries.
    sim.visit_contacts([&](const dem::Simulation::ContactVisit& c) {
        const double dist = std::hypot(c.dx, c.dy);
        const double ny = c.dy / dist;
        p.sigma21_strip[slice_of[c.i]] += c.li * ny * c.fx;  // (x^c - x^i)_2 f_on_i,1
        p.sigma21_strip[slice_of[c.j]] += c.lj * ny * c.fx;  // (x^c - x^j)_2 f_on_j,1, f_on_j = -f
        // Lower particle, upper particle, and the force on the lower one from the upper one. The
        // boundaries crossed are counted from the slice indices themselves, so that crossing and
        // slice membership agree exactly (the slab balance is then an identity).
        const bool i_lower = c.dy > 0.0;
        const std::size_t lo = i_lower ? c.i : c.j, up = i_lower ? c.j : c.i;
        const double f_lower = i_lower ? c.fx : -c.fx;
        const int k_lo = slice_of[lo];
        const int k_up = slice_of[up] + (height[up] < height[lo] ? m : 0);  // through the seam
        for (int k = k_lo + 1; k <= k_up; ++k) p.sigma21_surface[k % m] += f_lower;
    });
    for (int k = 0; k < m; ++k) {
        const double area = p.l1 * h;
        p.sigma21_strip[k] /= area;
        p.sigma21_surface[k] /= p.l1;
        p.body_force[k] = bsum[k] / area;
        p.net_force[k] = fsum[k] / area;
        if (mass[k] > 0.0) {
            p.u1[k] /= mass[k];
            p.u2[k] /= mass[k];
            p.u1_fluct[k] /= mass[k];
            u2_fluct[k] /= mass[k];
        }
        if (p.count[k] > 0.0) {
            const double c = p.count[k];
            p.rotation_mean[k] /= c;
            p.spin_mean[k] /= c;
            p.rotation_std[k] =
                std::sqrt(std::max(0.0, rot2[k] / c - p.rotation_mean[k] * p.rotation_mean[k]));
            p.spin_std[k] =
                std::sqrt(std::max(0.0, spin2[k] / c - p.spin_mean[k] * p.spin_mean[k]));
        }
    }
    const double cell_strain22 = 1.0 - sim.reference_cell().l2() / p.l2;
    for (int k = 0; k < m; ++k)
        p.dilation[k] =
            cell_strain22 + (u2_fluct[(k + 1) % m] - u2_fluct[(k + m - 1) % m]) / (2 * h);
    // Slab balance for slice k (between boundaries k and k+1).
    for (int k = 0; k < m; ++k) {
        const double jump = p.sigma21_surface[(k + 1) % m] - p.sigma21_surface[k];
        const double r = jump - (fsum[k] - bsum[k]) / p.l1;
        p.slab_residual_max = std::max(p.slab_residual_max, std::abs(r));
    }
    return p;
}

SliceFluctuations measure_slice_fluctuations(const dem::Simulation& sim, int slices) {
    SliceFluctuations p;
    const int m = std::max(1, slices);
    p.slices = m;
    p.l2 = sim.cell().l2();
    const double h = p.l2 / m;
    p.centre.resize(static_cast<std::size_t>(m));
    for (int k = 0; k < m; ++k) p.centre[k] = (k + 0.5) * h;
    p.count.assign(static_cast<std::size_t>(m), 0.0);
    p.u1_fluct.assign(static_cast<std::size_t>(m), 0.0);
    std::vector<double> mass(static_cast<std::size_t>(m), 0.0);
    for (std::size_t i = 0; i < sim.size(); ++i) {  // measure_slices' expressions and order
        const int k = std::min(m - 1, static_cast<int>(sim.height_fraction(i) * m));
        const double mi = sim.mass(i);
        p.count[k] += 1.0;
        mass[k] += mi;
        p.u1_fluct[k] += mi * sim.fluctuation_displacement(i).x;
    }
    for (int k = 0; k < m; ++k)
        if (mass[k] > 0.0) p.u1_fluct[k] /= mass[k];
    return p;
}

}  // namespace demlab::measure
