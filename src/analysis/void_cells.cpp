#include "analysis/void_cells.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <numeric>
#include <string>
#include <tuple>

namespace demlab::analysis {
namespace {

struct HalfEdge {
    std::int32_t from, to;
    std::int32_t s1, s2;  // image shift of `to` relative to `from`
};

bool finite(const Eigen::Vector2d& v) { return std::isfinite(v.x()) && std::isfinite(v.y()); }

void validate(const VoidCellInput& in) {
    const PeriodicLattice& c = in.lattice;
    if (!(std::isfinite(c.l1) && c.l1 > 0.0))
        throw VoidCellError("lattice.l1 = " + std::to_string(c.l1) + " must be finite and > 0");
    if (!(std::isfinite(c.l2) && c.l2 > 0.0))
        throw VoidCellError("lattice.l2 = " + std::to_string(c.l2) + " must be finite and > 0");
    if (!std::isfinite(c.offset)) throw VoidCellError("lattice.offset must be finite");
    if (in.displacements.size() != in.positions.size())
        throw VoidCellError("displacements has " + std::to_string(in.displacements.size()) +
                            " entries, positions " + std::to_string(in.positions.size()) +
                            ": one per particle");
    if (!in.cell_gradient.allFinite()) throw VoidCellError("cell_gradient must be finite");
    for (std::size_t k = 0; k < in.positions.size(); ++k) {
        if (!finite(in.positions[k]))
            throw VoidCellError("positions[" + std::to_string(k) + "] must be finite");
        if (!finite(in.displacements[k]))
            throw VoidCellError("displacements[" + std::to_string(k) + "] must be finite");
    }
    const auto n = static_cast<std::int64_t>(in.positions.size());
    for (std::size_t k = 0; k < in.contacts.size(); ++k) {
        const GraphContact& e = in.contacts[k];
        const std::string at = "contacts[" + std::to_string(k) + "]";
        if (e.i < 0 || e.i >= n)
            throw VoidCellError(at + ".i = " + std::to_string(e.i) + " is outside [0, " +
                                std::to_string(n) + ")");
        if (e.j < 0 || e.j >= n)
            throw VoidCellError(at + ".j = " + std::to_string(e.j) + " is outside [0, " +
                                std::to_string(n) + ")");
        if (e.i == e.j && e.shift1 == 0 && e.shift2 == 0)
            throw VoidCellError(at + " joins particle " + std::to_string(e.i) +
                                " to itself (zero image shift)");
    }
}

// One entry per undirected edge, oriented so that duplicates written either way compare equal.
std::vector<GraphContact> unique_edges(const std::vector<GraphContact>& contacts) {
    std::vector<GraphContact> out;
    out.reserve(contacts.size());
    for (GraphContact e : contacts) {
        const bool flip =
            e.j < e.i || (e.i == e.j && (e.shift1 < 0 || (e.shift1 == 0 && e.shift2 < 0)));
        if (flip) e = {e.j, e.i, -e.shift1, -e.shift2};
        out.push_back(e);
    }
    auto key = [](const GraphContact& e) { return std::tie(e.i, e.j, e.shift1, e.shift2); };
    std::sort(out.begin(), out.end(),
              [&](const auto& a, const auto& b) { return key(a) < key(b); });
    out.erase(std::unique(out.begin(), out.end(),
                          [&](const auto& a, const auto& b) { return key(a) == key(b); }),
              out.end());
    return out;
}

// Removes vertices of degree <= 1 until none is left; returns which edges survive.
std::vector<char> prune(std::size_t n, const std::vector<GraphContact>& edges) {
    std::vector<int> degree(n, 0);
    std::vector<std::vector<std::int32_t>> incident(n);
    for (std::size_t k = 0; k < edges.size(); ++k) {
        ++degree[edges[k].i];
        ++degree[edges[k].j];  // a loop through an image counts twice, as it should
        incident[edges[k].i].push_back(static_cast<std::int32_t>(k));
        if (edges[k].j != edges[k].i) incident[edges[k].j].push_back(static_cast<std::int32_t>(k));
    }
    std::vector<char> alive(edges.size(), 1);
    std::deque<std::int32_t> queue;
    for (std::size_t v = 0; v < n; ++v)
        if (degree[v] == 1) queue.push_back(static_cast<std::int32_t>(v));
    while (!queue.empty()) {
        const std::int32_t v = queue.front();
        queue.pop_front();
        for (const std::int32_t k : incident[v]) {
            if (!alive[k]) continue;
            alive[k] = 0;
            for (const std::int32_t w : {edges[k].i, edges[k].j}) {
                if (--degree[w] == 1) queue.push_back(w);
            }
        }
    }
    return alive;
}

Eigen::Vector2d wrap(const PeriodicLattice& c, const Eigen::Vector2d& x) {
    const double s2 = x.y() / c.l2;
    const double s1 = (x.x() - c.offset * s2) / c.l1;
    const double f1 = s1 - std::floor(s1), f2 = s2 - std::floor(s2);
    return {f1 * c.l1 + f2 * c.offset, f2 * c.l2};
}

}  // namespace

std::pair<int, int> image_shift(const PeriodicLattice& c, const Eigen::Vector2d& xi,
                                const Eigen::Vector2d& xj, const Eigen::Vector2d& d) {
    const Eigen::Vector2d r = d - (xj - xi);  // a lattice vector up to rounding
    const double n2 = std::round(r.y() / c.l2);
    const double n1 = std::round((r.x() - n2 * c.offset) / c.l1);
    return {static_cast<int>(n1), static_cast<int>(n2)};
}

VoidCellGraph build_void_cells(const VoidCellInput& in) {
    validate(in);
    const PeriodicLattice& c = in.lattice;
    const std::size_t n = in.positions.size();
    const std::vector<GraphContact> edges = unique_edges(in.contacts);
    const std::vector<char> alive = prune(n, edges);

    // Half-edges 2k (i -> j, +shift) and 2k+1 (j -> i, -shift) of each surviving edge.
    std::vector<HalfEdge> half;
    half.reserve(2 * edges.size());
    for (std::size_t k = 0; k < edges.size(); ++k) {
        if (!alive[k]) continue;
        const GraphContact& e = edges[k];
        half.push_back({e.i, e.j, e.shift1, e.shift2});
        half.push_back({e.j, e.i, -e.shift1, -e.shift2});
    }
    auto branch = [&](const HalfEdge& h) -> Eigen::Vector2d {
        return in.positions[h.to] + c.vector(h.s1, h.s2) - in.positions[h.from];
    };

    // Rotation system: outgoing half-edges of each vertex by increasing angle.
    std::vector<std::vector<std::int32_t>> out(n);
    for (std::size_t h = 0; h < half.size(); ++h)
        out[half[h].from].push_back(static_cast<std::int32_t>(h));
    std::vector<double> angle(half.size());
    for (std::size_t h = 0; h < half.size(); ++h) {
        const Eigen::Vector2d d = branch(half[h]);
        angle[h] = std::atan2(d.y(), d.x());
    }
    std::vector<std::int32_t> slot(half.size());
    VoidCellGraph g;
    for (std::size_t v = 0; v < n; ++v) {
        auto& o = out[v];
        if (o.empty()) continue;
        ++g.vertices;
        std::sort(o.begin(), o.end(),
                  [&](std::int32_t a, std::int32_t b) { return angle[a] < angle[b]; });
        for (std::size_t k = 0; k < o.size(); ++k) slot[o[k]] = static_cast<std::int32_t>(k);
    }
    g.edges = static_cast<std::int64_t>(half.size() / 2);
    g.pruned_vertices = static_cast<std::int64_t>(n) - g.vertices;
    g.pruned_edges = static_cast<std::int64_t>(edges.size()) - g.edges;

    // Arriving at v by u -> v, leave by the edge next clockwise from v -> u (the previous one in
    // counter-clockwise order): a left turn, so the face lies on the left and is traced
    // counter-clockwise.
    auto next = [&](std::int32_t h) {
        const std::int32_t twin = h ^ 1;
        const auto& o = out[half[h].to];
        const auto deg = static_cast<std::int32_t>(o.size());
        return o[(slot[twin] + deg - 1) % deg];
    };

    std::vector<char> seen(half.size(), 0);
    const Eigen::Matrix2d& G = in.cell_gradient;
    std::vector<Eigen::Vector2d> p,
        u;  // the walk's vertices, relative to its first, and their motion
    for (std::size_t start = 0; start < half.size(); ++start) {
        if (seen[start]) continue;
        VoidCell cell;
        p.clear();
        u.clear();
        int n1 = 0, n2 = 0;  // lattice shift of the current vertex from the first one's particle
        const std::int32_t v0 = half[start].from;
        auto h = static_cast<std::int32_t>(start);
        do {
            seen[h] = 1;
            const HalfEdge& e = half[h];
            const Eigen::Vector2d R = c.vector(n1, n2);
            cell.particles.push_back(e.from);
            p.push_back(in.positions[e.from] + R - in.positions[v0]);
            u.push_back(in.displacements[e.from] + G * R);
            n1 += e.s1;
            n2 += e.s2;
            h = next(h);
        } while (h != static_cast<std::int32_t>(start));
        const std::size_t m = p.size();
        double a2 = 0.0;  // twice the area
        Eigen::Vector2d cx = Eigen::Vector2d::Zero();
        Eigen::Matrix2d flux = Eigen::Matrix2d::Zero();  // sum of ½(u^k + u^k+1) ⊗ ñ^k
        for (std::size_t k = 0; k < m; ++k) {
            const Eigen::Vector2d& a = p[k];
            const Eigen::Vector2d& b = p[(k + 1) % m];
            const double cross = a.x() * b.y() - b.x() * a.y();
            a2 += cross;
            cx += (a + b) * cross;
            const Eigen::Vector2d edge = b - a;
            const Eigen::Vector2d normal(edge.y(), -edge.x());  // outward for counter-clockwise
            flux += 0.5 * (u[k] + u[(k + 1) % m]) * normal.transpose();
        }
        // A boundary that winds around the torus (or encloses no area) is not a disc.
        if (n1 != 0 || n2 != 0 || !(a2 > 0.0)) {
            ++g.non_disc_faces;
            continue;
        }
        cell.valence = static_cast<int>(m);
        cell.area = 0.5 * a2;
        cell.gradient = flux / cell.area;
        cell.centroid = wrap(c, in.positions[v0] + cx / (3.0 * a2));
        g.cells.push_back(std::move(cell));
    }
    return g;
}

}  // namespace demlab::analysis
