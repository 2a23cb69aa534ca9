// Observables computed on demand from the state (a run that does not ask pays nothing).
#include <algorithm>
#include <cmath>
#include <limits>

#include "dem/simulation.hpp"

namespace demlab::dem {

Stress Simulation::kinetic_stress() const {
    Stress s;
    for (std::size_t i = 0; i < size(); ++i) {
        const double m = mass_[i];
        s.s11 -= m * kin_[i].vx * kin_[i].vx;
        s.s12 -= m * kin_[i].vx * kin_[i].vy;
        s.s22 -= m * kin_[i].vy * kin_[i].vy;
    }
    s.s21 = s.s12;
    const double inv_area = 1.0 / cell_.area();
    s.s11 *= inv_area;
    s.s12 *= inv_area;
    s.s21 *= inv_area;
    s.s22 *= inv_area;
    return s;
}

Stress Simulation::total_stress() const {
    const Stress k = kinetic_stress();
    return {stress_.s11 + k.s11, stress_.s12 + k.s12, stress_.s21 + k.s21, stress_.s22 + k.s22};
}

double Simulation::kinetic_energy() const {
    double e = 0.0;
    for (std::size_t i = 0; i < size(); ++i) {
        const Kinematics& k = kin_[i];
        e += mass_[i] * (k.vx * k.vx + k.vy * k.vy) + k.w * k.w / k.inv_i;
    }
    return 0.5 * e;
}

Simulation::PowerSums Simulation::power_sums() const {
    PowerSums s;
    for (std::size_t i = 0; i < size(); ++i) {
        const Kinematics& k = kin_[i];
        s.power += fx_[i] * k.vx + fy_[i] * k.vy + tq_[i] * k.w;
        s.force2 += fx_[i] * fx_[i] + fy_[i] * fy_[i] + tq_[i] * tq_[i];
        s.velocity2 += k.vx * k.vx + k.vy * k.vy + k.w * k.w;
    }
    return s;
}

void Simulation::mix_velocities(double keep, double toward_force) {
    for (std::size_t i = 0; i < size(); ++i) {
        Kinematics& k = kin_[i];
        k.vx = keep * k.vx + toward_force * fx_[i];
        k.vy = keep * k.vy + toward_force * fy_[i];
        k.w = keep * k.w + toward_force * tq_[i];
    }
}

double Simulation::elastic_energy() const {
    double e = 0.0;
    const double l1 = cell_.l1(), l2 = cell_.l2(), off = cell_.offset();
    for (std::size_t i = 0; i < size(); ++i) {
        for (std::int32_t p = row_start_[i]; p < row_start_[i + 1]; ++p) {
            const PairTopo pt = pair_j_[p];
            const double dsx = kin_[pt.j].sx - kin_[i].sx + pt.shx;
            const double dsy = kin_[pt.j].sy - kin_[i].sy + pt.shy;
            const double dx = l1 * dsx + off * dsy, dy = l2 * dsy;
            const double overlap = kin_[i].r + kin_[pt.j].r - std::sqrt(dx * dx + dy * dy);
            if (overlap > 0.0) {
                e += law_.normal_energy(overlap);
                e += law_.tangential_energy(pair_ft_[p]);
            }
        }
    }
    return e;
}

ContactStats Simulation::contact_stats() const {
    ContactStats st;
    const std::size_t n = size();
    std::vector<std::int32_t> degree(n, 0);
    std::vector<std::pair<std::int32_t, std::int32_t>> edges;
    const double l1 = cell_.l1(), l2 = cell_.l2(), off = cell_.offset();
    double sum_overlap = 0.0, sum_force = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        for (std::int32_t p = row_start_[i]; p < row_start_[i + 1]; ++p) {
            const PairTopo pt = pair_j_[p];
            const double dsx = kin_[pt.j].sx - kin_[i].sx + pt.shx;
            const double dsy = kin_[pt.j].sy - kin_[i].sy + pt.shy;
            const double dx = l1 * dsx + off * dsy, dy = l2 * dsy;
            const double overlap = kin_[i].r + kin_[pt.j].r - std::sqrt(dx * dx + dy * dy);
            if (overlap <= 0.0) continue;
            ++st.contacts;
            st.sliding += pair_slide_[p];
            sum_overlap += overlap;
            st.max_overlap = std::max(st.max_overlap, overlap);
            ++degree[i];
            ++degree[pt.j];
            edges.emplace_back(static_cast<std::int32_t>(i), pt.j);
        }
    }
    if (st.contacts > 0) st.mean_overlap = sum_overlap / static_cast<double>(st.contacts);
    std::int64_t loaded = 0;
    for (const PartnerForce& f : partner_) {
        if (f.fx == 0.0 && f.fy == 0.0) continue;
        sum_force += std::hypot(f.fx, f.fy);
        ++loaded;
    }
    if (loaded > 0) st.mean_contact_force = sum_force / static_cast<double>(loaded);
    st.coordination = 2.0 * static_cast<double>(st.contacts) / static_cast<double>(n);
    // Rattlers: remove particles with fewer than 2 contacts until none is left (a removal lowers
    // its neighbours' counts). Adjacency in CSR for the peeling.
    std::vector<std::int32_t> start(n + 1, 0);
    for (auto [a, b] : edges) {
        ++start[a + 1];
        ++start[b + 1];
    }
    for (std::size_t i = 0; i < n; ++i) start[i + 1] += start[i];
    std::vector<std::int32_t> adj(start[n]);
    {
        std::vector<std::int32_t> fill(start.begin(), start.end() - 1);
        for (auto [a, b] : edges) {
            adj[fill[a]++] = b;
            adj[fill[b]++] = a;
        }
    }
    std::vector<std::uint8_t> removed(n, 0);
    std::vector<std::int32_t> stack;
    for (std::size_t i = 0; i < n; ++i)
        if (degree[i] < 2) stack.push_back(static_cast<std::int32_t>(i));
    std::int64_t live_contacts = st.contacts;
    while (!stack.empty()) {
        const std::int32_t v = stack.back();
        stack.pop_back();
        if (removed[v]) continue;
        removed[v] = 1;
        ++st.rattlers;
        for (std::int32_t q = start[v]; q < start[v + 1]; ++q) {
            const std::int32_t u = adj[q];
            if (removed[u]) continue;
            --live_contacts;
            if (--degree[u] < 2) stack.push_back(u);
        }
    }
    const auto backbone = static_cast<std::int64_t>(n) - st.rattlers;
    st.coordination_no_rattlers =
        backbone > 0 ? 2.0 * static_cast<double>(live_contacts) / static_cast<double>(backbone)
                     : 0.0;
    return st;
}

double Simulation::unbalanced_force_ratio() const {
    const ContactStats st = contact_stats();
    if (st.contacts == 0 || st.mean_contact_force <= 0.0)
        return std::numeric_limits<double>::infinity();
    double sum = 0.0;
    for (std::size_t i = 0; i < size(); ++i) sum += std::hypot(fx_[i], fy_[i]);
    return sum / static_cast<double>(size()) / st.mean_contact_force;
}

std::vector<Simulation::ContactForce> Simulation::contact_forces() const {
    std::vector<ContactForce> out;
    const double l1 = cell_.l1(), l2 = cell_.l2(), off = cell_.offset();
    for (std::size_t i = 0; i < size(); ++i) {
        for (std::int32_t p = row_start_[i]; p < row_start_[i + 1]; ++p) {
            const PartnerForce& f = partner_[p];  // force on j = -(force on i)
            if (f.fx == 0.0 && f.fy == 0.0) continue;
            const PairTopo pt = pair_j_[p];
            const double dsx = kin_[pt.j].sx - kin_[i].sx + pt.shx;
            const double dsy = kin_[pt.j].sy - kin_[i].sy + pt.shy;
            const double dx = l1 * dsx + off * dsy, dy = l2 * dsy;
            const double dist = std::sqrt(dx * dx + dy * dy);
            const double ft = pair_ft_[p];
            const double fn = std::sqrt(std::max(0.0, f.fx * f.fx + f.fy * f.fy - ft * ft));
            out.push_back({id_[i], id_[pt.j], fn, ft, dx / dist, dy / dist});
        }
    }
    std::sort(out.begin(), out.end(), [](const ContactForce& a, const ContactForce& b) {
        return std::pair(a.id_i, a.id_j) < std::pair(b.id_i, b.id_j);
    });
    return out;
}

double Simulation::bytes_per_particle() const {
    const double n = static_cast<double>(size());
    const double per_particle =
        sizeof(Kinematics) + 8.0 * 13 + 4.0 * 4 + 4.0 * 2 + (bx_.empty() ? 0.0 : 24.0);
    const double pairs = static_cast<double>(pair_j_.size());
    // topology, history, slide flag, partner force, partner index, row of the pair, and with
    // several threads the target of its reaction
    const double per_pair = sizeof(PairTopo) + 8.0 + 1.0 + sizeof(PartnerForce) + 4.0 + 4.0 +
                            (pair_target_.empty() ? 0.0 : 4.0);
    // gathered particles and their slots (a few per cent of the particles, threads > 1)
    const double gather = 4.0 * static_cast<double>(gathered_.size()) +
                          24.0 * static_cast<double>(fx_.size() - size());
    return per_particle + (pairs * per_pair + gather) / n;
}

}  // namespace demlab::dem
