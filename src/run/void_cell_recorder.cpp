#include "run/void_cell_recorder.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "analysis/void_cells.hpp"

namespace demlab::run {

void VoidCellRecorder::start(const dem::Simulation& sim, const VoidCellMark& at, int index) {
    index_ = index;
    start_ = at;
    const dem::Cell& cell = sim.cell();
    l1_ = cell.l1();
    l2_ = cell.l2();
    shear_ = cell.shear();
    offset_ = cell.offset();
    const std::size_t n = sim.size();
    x_.assign(n, 0.0);
    y_.assign(n, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
        const auto k = static_cast<std::size_t>(sim.ids()[i]);
        const dem::Vec2 u = sim.unwrapped_position(i);
        x_[k] = u.x;
        y_[k] = u.y;
    }
    // Unwrapped positions are the particles' representatives, so a contact's image shift is
    // counted from them: the displacement of x + R is then u + G R (see analysis/void_cells.hpp).
    const analysis::PeriodicLattice lattice{l1_, l2_, offset_};
    contacts_.clear();
    sim.visit_contacts([&](const dem::Simulation::ContactVisit& c) {
        const std::int32_t a = sim.ids()[c.i], b = sim.ids()[c.j];
        const auto [s1, s2] =
            analysis::image_shift(lattice, {x_[a], y_[a]}, {x_[b], y_[b]}, {c.dx, c.dy});
        contacts_.insert(contacts_.end(), {a, b, s1, s2});
    });
}

bool VoidCellRecorder::due(const VoidCellMark& now) const {
    return pending() &&
           (now.stage != start_.stage || now.lambda + 1e-12 >= start_.lambda + increment_);
}

void VoidCellRecorder::finish(const dem::Simulation& sim, const VoidCellMark& now,
                              store::PayloadWriter& w) {
    if (!pending()) return;
    const int index = index_;
    index_ = -1;
    const double dlambda = now.stage == start_.stage ? now.lambda - start_.lambda : 0.0;
    const dem::Cell& cell = sim.cell();
    // The cell's own displacement gradient over the increment, G = F - I with F = h' h^-1
    // (h with the total shear A, so that a basis reduction in between changes nothing).
    const double f11 = cell.l1() / l1_, f22 = cell.l2() / l2_;
    const double f12 = (cell.shear() * cell.l2() - f11 * shear_ * l2_) / l2_;
    analysis::VoidCellInput in;
    in.lattice = {l1_, l2_, offset_};
    in.cell_gradient << f11 - 1.0, f12, 0.0, f22 - 1.0;
    const std::size_t n = sim.size();
    in.positions.resize(n);
    in.displacements.resize(n);
    for (std::size_t k = 0; k < n; ++k) in.positions[k] = {x_[k], y_[k]};
    for (std::size_t i = 0; i < n; ++i) {
        const auto k = static_cast<std::size_t>(sim.ids()[i]);
        const dem::Vec2 u = sim.unwrapped_position(i);
        in.displacements[k] = {u.x - x_[k], u.y - y_[k]};
    }
    for (std::size_t q = 0; q + 3 < contacts_.size(); q += 4)
        in.contacts.push_back({contacts_[q], contacts_[q + 1], contacts_[q + 2], contacts_[q + 3]});
    const analysis::VoidCellGraph g = analysis::build_void_cells(in);

    // The mean shear increment normalises the cells' shearing: the cell's own dγ where it shears
    // (Series I, II, IV), else the driving measure's increment (Series III's sinusoid has none).
    const double mean_shear = in.cell_gradient(0, 1) != 0.0 ? in.cell_gradient(0, 1) : dlambda;
    const std::size_t c = g.cells.size();
    std::vector<std::int32_t> valence(c), ids;
    std::vector<std::int64_t> offsets(c + 1, 0);
    std::vector<double> area(c), cx(c), cy(c), grad(4 * c), ratio(c);
    for (std::size_t k = 0; k < c; ++k) {
        const analysis::VoidCell& v = g.cells[k];
        valence[k] = v.valence;
        area[k] = v.area;
        cx[k] = v.centroid.x();
        cy[k] = v.centroid.y();
        for (int q = 0; q < 4; ++q) grad[4 * k + q] = v.gradient(q / 2, q % 2);
        ratio[k] = mean_shear != 0.0 ? v.gradient(0, 1) / mean_shear : 0.0;
        ids.insert(ids.end(), v.particles.begin(), v.particles.end());
        offsets[k + 1] = static_cast<std::int64_t>(ids.size());
    }
    char group[48];
    std::snprintf(group, sizeof group, "/snapshots/%04d/void_cells", index);
    const std::string gp(group);
    w.write_array(gp + "/valence", valence, {c},
                  {"1", "edges (= particles, with repeats) around the void cell"});
    w.write_array(gp + "/area", area, {c},
                  {"D50^2", "area of the polygon through the particle centres"});
    w.write_array(gp + "/centroid_x", cx, {c},
                  {"D50", "x1 of the polygon's centroid (wrapped into the cell)"});
    w.write_array(gp + "/centroid_y", cy, {c},
                  {"D50", "x2 of the polygon's centroid (wrapped into the cell)"});
    w.write_array(gp + "/gradient", grad, {c, 4},
                  {"1",
                   "average displacement-gradient increment du_i/dx_j over the cell (Green's "
                   "theorem), columns (11, 12, 21, 22)"});
    w.write_array(gp + "/shear_ratio", ratio, {c},
                  {"1",
                   "horizontal shearing du1/dx2 of the cell over the mean shear increment "
                   "(attribute mean_shear_increment; 0 when that is 0)"});
    w.write_array(
        gp + "/vertex_offsets", offsets, {c + 1},
        {"1", "cell k's particles are vertex_ids[vertex_offsets[k]:vertex_offsets[k+1]]"});
    w.write_array(
        gp + "/vertex_ids", ids, {ids.size()},
        {"1", "particle ids around each cell, counter-clockwise (CSR with vertex_offsets)"});
    w.set_attribute(gp, "gamma_start", start_.gamma);
    w.set_attribute(gp, "gamma_end", now.gamma);
    w.set_attribute(gp, "lambda_start", start_.lambda);
    w.set_attribute(gp, "increment", dlambda);
    w.set_attribute(gp, "mean_shear_increment", mean_shear);
    w.set_attribute(gp, "step_start", start_.step);
    w.set_attribute(gp, "step_end", now.step);
    w.set_attribute(gp, "cell_gradient",
                    std::vector<double>{in.cell_gradient(0, 0), in.cell_gradient(0, 1),
                                        in.cell_gradient(1, 0), in.cell_gradient(1, 1)});
    w.set_attribute(gp, "vertices", g.vertices);
    w.set_attribute(gp, "edges", g.edges);
    w.set_attribute(gp, "faces", static_cast<std::int64_t>(c));
    w.set_attribute(gp, "pruned_vertices", g.pruned_vertices);
    w.set_attribute(gp, "non_disc_faces", g.non_disc_faces);
    w.set_attribute(gp, "l1", l1_);
    w.set_attribute(gp, "l2", l2_);
    w.set_attribute(gp, "offset", offset_);
}

std::vector<double> VoidCellRecorder::save() const {
    if (!pending()) return {};
    std::vector<double> s = {static_cast<double>(index_),
                             static_cast<double>(start_.step),
                             start_.gamma,
                             start_.lambda,
                             static_cast<double>(start_.stage),
                             l1_,
                             l2_,
                             shear_,
                             offset_,
                             static_cast<double>(x_.size()),
                             static_cast<double>(contacts_.size())};
    s.insert(s.end(), x_.begin(), x_.end());
    s.insert(s.end(), y_.begin(), y_.end());
    s.insert(s.end(), contacts_.begin(), contacts_.end());  // int32: exact in a double
    return s;
}

void VoidCellRecorder::restore(std::span<const double> s) {
    index_ = -1;
    if (s.empty()) return;
    if (s.size() < 11) throw std::runtime_error("void-cell checkpoint is too short");
    const auto n = static_cast<std::size_t>(s[9]), m = static_cast<std::size_t>(s[10]);
    if (s.size() != 11 + 2 * n + m)
        throw std::runtime_error("void-cell checkpoint has the wrong size");
    index_ = static_cast<int>(s[0]);
    start_ = {static_cast<std::int64_t>(s[1]), s[2], s[3], static_cast<int>(s[4])};
    l1_ = s[5];
    l2_ = s[6];
    shear_ = s[7];
    offset_ = s[8];
    x_.assign(s.begin() + 11, s.begin() + 11 + static_cast<std::ptrdiff_t>(n));
    y_.assign(s.begin() + 11 + static_cast<std::ptrdiff_t>(n),
              s.begin() + 11 + static_cast<std::ptrdiff_t>(2 * n));
    contacts_.clear();
    for (std::size_t q = 11 + 2 * n; q < s.size(); ++q)
        contacts_.push_back(static_cast<std::int32_t>(s[q]));
}

}  // namespace demlab::run
