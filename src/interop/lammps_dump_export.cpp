#include "interop/lammps_dump_export.hpp"

#include <algorithm>

#include "interop/text_number.hpp"

namespace demlab::interop {
namespace {

// Half thickness of the (2-D) cell in z: LAMMPS needs a finite box in every dimension.
constexpr double kHalfThickness = 0.5;

void write_frame(std::ostream& out, const Snapshot& s) {
    const std::size_t n = s.size();
    const auto& cell = s.cell;
    // LAMMPS writes the bounding box of the parallelogram, not xlo/xhi (dump doc, "triclinic"):
    // xlo_bound = xlo + min(0, xy, xz, xy + xz), xhi_bound = xhi + max(0, xy, xz, xy + xz).
    const double xy = cell.offset;
    const double xlo_bound = std::min(0.0, xy), xhi_bound = cell.l1 + std::max(0.0, xy);
    out << "ITEM: TIMESTEP\n" << s.step << "\n";
    out << "ITEM: NUMBER OF ATOMS\n" << n << "\n";
    out << "ITEM: BOX BOUNDS xy xz yz pp pp pp\n";
    out << number_text(xlo_bound) << " " << number_text(xhi_bound) << " " << number_text(xy)
        << "\n";
    out << "0 " << number_text(cell.l2) << " 0\n";
    out << number_text(-kHalfThickness) << " " << number_text(kHalfThickness) << " 0\n";

    const Column& id = s.column("id");
    const Column& x = s.column("x");
    const Column& y = s.column("y");
    const Column& r = s.column("r");
    std::vector<const Column*> extra;
    for (const auto& c : s.columns)
        if (c.name != "id" && c.name != "x" && c.name != "y" && c.name != "r") extra.push_back(&c);

    out << "ITEM: ATOMS id type x y z radius";
    for (const auto* c : extra) out << " " << c->name;
    out << "\n";
    for (std::size_t i = 0; i < n; ++i) {
        out << integer_text(id.values[i] + 1.0) << " 1 " << number_text(x.values[i]) << " "
            << number_text(y.values[i]) << " 0 " << number_text(r.values[i]);
        for (const auto* c : extra)
            out << " " << (c->integer ? integer_text(c->values[i]) : number_text(c->values[i]));
        out << "\n";
    }
}

}  // namespace

void write_lammps_dump(std::ostream& out, const std::vector<Snapshot>& snapshots) {
    for (const auto& s : snapshots) write_frame(out, s);
}

}  // namespace demlab::interop
