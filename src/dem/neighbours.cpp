// Verlet list rebuild: lattice reduction, wrap, spatial sort, cell-grid search, history transfer.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <span>
#include <stdexcept>
#include <string>

#include "dem/simulation.hpp"

namespace demlab::dem {

namespace {
template <class T>
void permute(std::vector<T>& v, const std::vector<std::int32_t>& order) {
    if (v.empty()) return;
    std::vector<T> out(v.size());
    for (std::size_t k = 0; k < order.size(); ++k) out[k] = v[order[k]];
    v.swap(out);
}

/// The contact history of the old list, filed by the lower particle id of each pair (CSR): a
/// lookup scans the few loaded pairs of one particle. Sorting by pair key and bisecting for every
/// new pair had been half of a rebuild's time (10,020 disks: ~30,000 pairs, ~20,000 loaded).
class HistoryById {
  public:
    struct Entry {
        std::int32_t partner;  // the higher id
        std::uint8_t slide;
        double ft;
    };
    /// ids: id of each current index; rows: the old list (CSR row starts, partner index per pair).
    template <class PartnerOf>
    HistoryById(std::span<const std::int32_t> ids, std::span<const std::int32_t> row_start,
                std::span<const double> ft, std::span<const std::uint8_t> slide,
                PartnerOf partner_of)
        : start_(ids.size() + 1, 0) {
        // A counting sort by the lower id: count, prefix sum, fill.
        auto each_loaded = [&](auto&& visit) {
            for (std::size_t i = 0; i + 1 < row_start.size(); ++i)
                for (std::int32_t p = row_start[i]; p < row_start[i + 1]; ++p)
                    if (ft[p] != 0.0) {  // otherwise there is no history to carry
                        const std::int32_t a = ids[i], b = ids[partner_of(p)];
                        visit(std::min(a, b), std::max(a, b), p);
                    }
        };
        each_loaded([&](std::int32_t lo, std::int32_t, std::int32_t) { ++start_[lo + 1]; });
        std::partial_sum(start_.begin(), start_.end(), start_.begin());
        entries_.resize(static_cast<std::size_t>(start_.back()));
        std::vector<std::int32_t> fill(start_.begin(), start_.end() - 1);
        each_loaded([&](std::int32_t lo, std::int32_t hi, std::int32_t p) {
            entries_[static_cast<std::size_t>(fill[lo]++)] = {hi, slide[p], ft[p]};
        });
    }
    bool empty() const { return entries_.empty(); }
    /// The history of the pair of ids a and b, or null.
    const Entry* find(std::int32_t a, std::int32_t b) const {
        const std::int32_t lo = std::min(a, b), hi = std::max(a, b);
        const auto l = static_cast<std::size_t>(lo);
        for (std::int32_t q = start_[l]; q < start_[l + 1]; ++q)
            if (entries_[static_cast<std::size_t>(q)].partner == hi)
                return &entries_[static_cast<std::size_t>(q)];
        return nullptr;
    }

  private:
    std::vector<std::int32_t> start_;
    std::vector<Entry> entries_;
};
}  // namespace

void Simulation::rebuild_neighbours() {
    reduce_and_wrap();
    SearchGrid grid = search_grid();
    // Particles by cell: a counting sort.
    std::vector<std::int32_t> order(size());
    {
        std::vector<std::int32_t> fill(grid.cell_start.begin(), grid.cell_start.end() - 1);
        for (std::size_t i = 0; i < size(); ++i)
            order[fill[grid.cell_of[i]]++] = static_cast<std::int32_t>(i);
    }
    // Contact history keyed by particle ids (orientation-free: the scalar tangential force on
    // the row particle along its tangent is the same seen from either particle), taken before
    // the sort and the new list replace what it is read from.
    const HistoryById history(id_, row_start_, pair_ft_, pair_slide_,
                              [&](std::int32_t p) { return pair_j_[p].j; });
    sort_particles(order);
    for (std::size_t i = 0; i < size(); ++i) grid.cell_of[i] = grid.cell_at(kin_[i].sx, kin_[i].sy);
    find_candidate_pairs(grid);

    // The history of the pairs that were in the old list.
    const std::size_t np = pair_j_.size();
    pair_ft_.assign(np, 0.0);
    pair_slide_.assign(np, 0);
    if (!history.empty()) {
        for (std::size_t i = 0; i < size(); ++i) {
            for (std::int32_t p = row_start_[i]; p < row_start_[i + 1]; ++p) {
                if (const auto* h = history.find(id_[i], id_[pair_j_[p].j])) {
                    pair_ft_[p] = h->ft;
                    pair_slide_[p] = h->slide;
                }
            }
        }
    }
    build_partner_lists();
    reset_rebuild_references();
    ++rebuilds_;
}

// Keeps the basis reduced (|offset| <= l1/2: x = h s is unchanged with s1 += k s2), then wraps
// into [0,1)^2, counting images so that unwrapped positions stay continuous.
void Simulation::reduce_and_wrap() {
    const std::size_t n = size();
    if (cell_.needs_reduction()) {
        const long k = cell_.reduce();
        for (std::size_t i = 0; i < n; ++i) {
            kin_[i].sx += static_cast<double>(k) * kin_[i].sy;
            imx_[i] += static_cast<std::int32_t>(k) * imy_[i];
        }
    }
    for (std::size_t i = 0; i < n; ++i) {
        const double fx = std::floor(kin_[i].sx), fy = std::floor(kin_[i].sy);
        kin_[i].sx -= fx;
        kin_[i].sy -= fy;
        if (kin_[i].sx >= 1.0) kin_[i].sx = 0.0;  // -1e-17 wraps to 1.0 in floating point
        if (kin_[i].sy >= 1.0) kin_[i].sy = 0.0;
        imx_[i] += static_cast<std::int32_t>(fx);
        imy_[i] += static_cast<std::int32_t>(fy);
    }
}

int Simulation::SearchGrid::cell_at(double sx, double sy) const {
    const int cx = std::min(n1 - 1, static_cast<int>(sx * n1));
    const int cy = std::min(n2 - 1, static_cast<int>(sy * n2));
    return cy * n1 + cx;
}

// A pair within cut-off c has |ds2| <= c/l2 and |ds1| <= c (1 + |offset|/l2) / l1, so cells at
// least that wide need only 3x3 stencils.
Simulation::SearchGrid Simulation::search_grid() const {
    const std::size_t n = size();
    const double c = max_cutoff_;
    const double l1 = cell_.l1(), l2 = cell_.l2();
    const double need1 = c * (1.0 + std::abs(cell_.offset()) / l2);
    if (l1 < 2.0 * need1 || l2 < 2.0 * c) {
        throw CellTooSmall("cell too small for periodic images: l1 = " + std::to_string(l1) +
                           ", l2 = " + std::to_string(l2) +
                           " must exceed twice the largest pair cut-off " + std::to_string(c) +
                           " (more particles or aspect closer to 1)");
    }
    SearchGrid g;
    g.n1 = std::max(1, static_cast<int>(std::floor(l1 / need1)));
    g.n2 = std::max(1, static_cast<int>(std::floor(l2 / c)));
    g.brute = g.n1 < 3 || g.n2 < 3;
    g.cell_of.resize(n);
    for (std::size_t i = 0; i < n; ++i) g.cell_of[i] = g.cell_at(kin_[i].sx, kin_[i].sy);
    g.cell_start.assign(static_cast<std::size_t>(g.n1) * g.n2 + 1, 0);
    for (std::size_t i = 0; i < n; ++i) ++g.cell_start[g.cell_of[i] + 1];
    std::partial_sum(g.cell_start.begin(), g.cell_start.end(), g.cell_start.begin());
    return g;
}

void Simulation::sort_particles(const std::vector<std::int32_t>& order) {
    permute(kin_, order);
    permute(mass_, order);
    for (auto* f : {&fx_, &fy_, &tq_}) f->resize(size());  // drop the gather slots
    permute(fx_, order);
    permute(fy_, order);
    permute(tq_, order);
    permute(theta_, order);
    permute(id_, order);
    permute(imx_, order);
    permute(imy_, order);
    permute(refx_, order);
    permute(refy_, order);
    permute(ref_theta_, order);
    permute(bx_, order);
    permute(by_, order);
    permute(touching_, order);
}

// The pairs within cut-off + skin: the same cell (j > i) and four forward cells, or all pairs
// when the grid is too small for stencils.
void Simulation::find_candidate_pairs(const SearchGrid& grid) {
    const std::size_t n = size();
    const double off = cell_.offset();
    const double l1 = cell_.l1(), l2 = cell_.l2();
    const int n1 = grid.n1, n2 = grid.n2;
    row_start_.assign(n + 1, 0);
    pair_j_.clear();
    const double skin = numerics_.skin;
    auto consider = [&](std::size_t i, std::size_t j) {
        double dsx = kin_[j].sx - kin_[i].sx;
        double dsy = kin_[j].sy - kin_[i].sy;
        const double shy = -std::nearbyint(dsy);
        dsy += shy;
        const double shx = -std::nearbyint(dsx + off * dsy / l1);
        dsx += shx;
        const double dx = l1 * dsx + off * dsy, dy = l2 * dsy;
        const double cut = kin_[i].r + kin_[j].r + skin;
        if (dx * dx + dy * dy < cut * cut)
            pair_j_.push_back({static_cast<std::int32_t>(j), static_cast<std::int16_t>(shx),
                               static_cast<std::int16_t>(shy)});
    };
    for (std::size_t i = 0; i < n; ++i) {
        if (grid.brute) {
            for (std::size_t j = i + 1; j < n; ++j) consider(i, j);
        } else {
            const int ci = grid.cell_of[i];
            const int cx = ci % n1, cy = ci / n1;
            for (std::int32_t j = static_cast<std::int32_t>(i) + 1; j < grid.cell_start[ci + 1];
                 ++j)
                consider(i, j);
            static constexpr int kForward[4][2] = {{1, 0}, {-1, 1}, {0, 1}, {1, 1}};
            for (const auto& o : kForward) {
                const int ccx = (cx + o[0] + n1) % n1, ccy = (cy + o[1]) % n2;
                const int cc = ccy * n1 + ccx;
                for (std::int32_t j = grid.cell_start[cc]; j < grid.cell_start[cc + 1]; ++j)
                    consider(i, j);
            }
        }
        row_start_[i + 1] = static_cast<std::int32_t>(pair_j_.size());
    }
    if (pair_j_.size() > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max()))
        throw std::runtime_error("neighbour list too large");
}

// The partner (transposed) lists of the deterministic gather.
void Simulation::build_partner_lists() {
    const std::size_t np = pair_j_.size();
    partner_.assign(np, {0.0, 0.0, 0.0});
    partner_start_.assign(size() + 1, 0);
    for (std::size_t p = 0; p < np; ++p) ++partner_start_[pair_j_[p].j + 1];
    std::partial_sum(partner_start_.begin(), partner_start_.end(), partner_start_.begin());
    partner_pair_.resize(np);
    {
        std::vector<std::int32_t> fill(partner_start_.begin(), partner_start_.end() - 1);
        for (std::size_t p = 0; p < np; ++p)
            partner_pair_[fill[pair_j_[p].j]++] = static_cast<std::int32_t>(p);
    }
    index_partner_rows();
}

// What needs_rebuild() measures from: the positions and the cell at this rebuild.
void Simulation::reset_rebuild_references() {
    const std::size_t n = size();
    s0x_.resize(n);
    s0y_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
        s0x_[i] = kin_[i].sx;
        s0y_[i] = kin_[i].sy;
    }
    block_sums_.assign(blocks(), BlockSums{});
    block_second_disp2_.assign(blocks(), 0.0);
    cell_at_rebuild_ = cell_;
    step_max_disp2_ = 0.0;
    step_second_disp2_ = 0.0;
}

void Simulation::index_partner_rows() {
    const std::size_t n = size();
    partner_split_.assign(n, 0);
    for (std::size_t k = 0; k < n; ++k) {
        // Entries are in pair order, hence in row order: rows <= k first. A pair's row is i with
        // row_start_[i] <= p < row_start_[i + 1].
        std::int32_t q = partner_start_[k];
        const std::int32_t end = partner_start_[k + 1];
        while (q < end && partner_pair_[q] < row_start_[k + 1]) ++q;
        partner_split_[k] = q;
    }
    pair_owner_.resize(pair_j_.size());
    for (std::size_t i = 0; i < n; ++i)
        for (std::int32_t p = row_start_[i]; p < row_start_[i + 1]; ++p)
            pair_owner_[static_cast<std::size_t>(p)] = static_cast<std::int32_t>(i);

    // Particles whose forces come from rows of more than one thread (few: the blocks are
    // spatially sorted, so only those near the seams between the threads' stretches).
    const int threads = numerics_.threads;
    gathered_.clear();
    pair_target_.clear();
    gathered_slots_.assign(static_cast<std::size_t>(threads) + 1, n);  // no slots
    if (threads > 1) {
        std::vector<std::int32_t> thread_of(n);  // the thread whose rows include particle i's
        for (int t = 0; t < threads; ++t) {
            const auto [b0, b1] = thread_blocks(t, threads);
            std::fill(thread_of.begin() + static_cast<std::ptrdiff_t>(block_begin(b0)),
                      thread_of.begin() + static_cast<std::ptrdiff_t>(block_begin(b1)), t);
        }
        std::vector<std::uint8_t> gathered(n, 0);
        for (std::size_t i = 0; i < n; ++i) {
            for (std::int32_t p = row_start_[i]; p < row_start_[i + 1]; ++p) {
                const auto j = static_cast<std::size_t>(pair_j_[p].j);
                if (thread_of[i] != thread_of[j]) gathered[j] = 1;
            }
        }
        for (std::size_t i = 0; i < n; ++i)
            if (gathered[i]) gathered_.push_back(static_cast<std::int32_t>(i));
        const std::size_t np = pair_j_.size();
        pair_target_.resize(np);
        std::size_t slot = n;
        for (int t = 0; t < threads; ++t) {
            const auto [b0, b1] = thread_blocks(t, threads);
            gathered_slots_[t] = slot;
            for (auto p = row_start_[block_begin(b0)]; p < row_start_[block_begin(b1)]; ++p) {
                const std::int32_t j = pair_j_[p].j;
                pair_target_[p] = gathered[j] ? static_cast<std::int32_t>(slot++) : j;
            }
        }
        gathered_slots_[threads] = slot;
        if (slot > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max()))
            throw std::runtime_error("neighbour list too large");
    }
    // Per-particle values survive (net_force between steps); the slots start at zero.
    for (auto* f : {&fx_, &fy_, &tq_}) {
        f->resize(n);
        f->resize(gathered_slots_[threads], 0.0);
    }
}

}  // namespace demlab::dem
