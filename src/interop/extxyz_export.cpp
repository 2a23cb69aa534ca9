#include "interop/extxyz_export.hpp"

#include "interop/text_number.hpp"

namespace demlab::interop {
namespace {

void write_frame(std::ostream& out, const Snapshot& s) {
    const auto& c = s.cell;
    const Column& id = s.column("id");
    const Column& x = s.column("x");
    const Column& y = s.column("y");
    const Column& r = s.column("r");
    std::vector<const Column*> extra;
    for (const auto& col : s.columns)
        if (col.name != "id" && col.name != "x" && col.name != "y" && col.name != "r")
            extra.push_back(&col);

    out << s.size() << "\n";
    out << "Lattice=\"" << number_text(c.l1) << " 0 0 " << number_text(c.offset) << " "
        << number_text(c.l2) << " 0 0 0 1\" Origin=\"0 0 -0.5\" pbc=\"T T F\" "
        << "Properties=species:S:1:pos:R:3:radius:R:1:id:I:1";
    for (const auto* col : extra)
        out << ":" << col->name << ":" << (col->integer ? "I" : "R") << ":1";
    // time: the driving measure (lambda for Series III, whose gamma stays 0), named by
    // time_measure, so a reader that plots frames against time gets them apart.
    out << " step=" << s.step << " time=" << number_text(s.time())
        << " time_measure=" << time_measure_name(s.measure) << " gamma=" << number_text(s.gamma)
        << " lambda=" << number_text(s.lambda) << " shear=" << number_text(c.shear) << "\n";
    for (std::size_t i = 0; i < s.size(); ++i) {
        out << "X " << number_text(x.values[i]) << " " << number_text(y.values[i]) << " 0 "
            << number_text(r.values[i]) << " " << integer_text(id.values[i]);
        for (const auto* col : extra)
            out << " "
                << (col->integer ? integer_text(col->values[i]) : number_text(col->values[i]));
        out << "\n";
    }
}

}  // namespace

void write_extxyz(std::ostream& out, const std::vector<Snapshot>& snapshots) {
    for (const auto& s : snapshots) write_frame(out, s);
}

}  // namespace demlab::interop
