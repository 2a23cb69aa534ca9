#include "assembly/io.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <iomanip>
#include <sstream>
#include <stdexcept>

namespace demlab::assembly {

namespace {
std::vector<std::string_view> split_lines(std::string_view text) {
    std::vector<std::string_view> lines;
    while (!text.empty()) {
        const auto nl = text.find('\n');
        std::string_view line = text.substr(0, nl);
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        lines.push_back(line);
        if (nl == std::string_view::npos) break;
        text.remove_prefix(nl + 1);
    }
    return lines;
}

std::vector<double> numbers(std::string_view line, std::size_t lineno, std::size_t want) {
    std::vector<double> out;
    std::size_t i = 0;
    while (i < line.size()) {
        while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
        if (i >= line.size() || line[i] == '#') break;
        double v = 0.0;
        const auto [ptr, ec] = std::from_chars(line.data() + i, line.data() + line.size(), v);
        if (ec != std::errc())
            throw std::invalid_argument("line " + std::to_string(lineno) + ": not a number: '" +
                                        std::string(line.substr(i, 20)) + "'");
        out.push_back(v);
        i = static_cast<std::size_t>(ptr - line.data());
    }
    if (want && out.size() < want)
        throw std::invalid_argument("line " + std::to_string(lineno) + ": expected " +
                                    std::to_string(want) + " numbers, found " +
                                    std::to_string(out.size()));
    return out;
}

std::string_view trim(std::string_view s) {
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
    return s;
}

void check_disks(const std::vector<dem::Disk>& disks, const dem::Cell& cell) {
    if (!(cell.l1() > 0.0 && cell.l2() > 0.0))
        throw std::invalid_argument("box: lengths must be > 0");
    if (disks.size() < 2) throw std::invalid_argument("particles: need at least 2 disks");
    for (std::size_t i = 0; i < disks.size(); ++i)
        if (!(disks[i].r > 0.0) || !std::isfinite(disks[i].x) || !std::isfinite(disks[i].y))
            throw std::invalid_argument("particle " + std::to_string(i + 1) +
                                        ": radius must be > 0 and coordinates finite");
}

// Disks sorted by id, positions unwrapped into the reduced cell.
std::vector<std::pair<std::int32_t, dem::Disk>> by_id(const dem::Simulation& sim) {
    std::vector<std::pair<std::int32_t, dem::Disk>> out(sim.size());
    for (std::size_t i = 0; i < sim.size(); ++i) {
        const dem::Vec2 x = sim.position(i);
        out[sim.ids()[i]] = {sim.ids()[i], {x.x, x.y, sim.radius(i)}};
    }
    return out;
}
}  // namespace

std::string to_xyr(const dem::Simulation& sim) {
    std::ostringstream os;
    os << std::setprecision(17);
    os << "# demlab xyr 1\n";
    os << "box " << sim.cell().l1() << ' ' << sim.cell().l2() << ' ' << sim.cell().shear() << '\n';
    os << "particles " << sim.size() << '\n';
    for (const auto& [id, d] : by_id(sim)) os << d.x << ' ' << d.y << ' ' << d.r << '\n';
    return os.str();
}

ImportedAssembly from_xyr(std::string_view text) {
    const auto lines = split_lines(text);
    ImportedAssembly a;
    bool have_box = false;
    long expected = -1;
    for (std::size_t k = 0; k < lines.size(); ++k) {
        const std::string_view line = trim(lines[k]);
        if (line.empty() || line.front() == '#') continue;
        if (line.starts_with("box")) {
            const auto v = numbers(line.substr(3), k + 1, 2);
            a.cell = dem::Cell(v[0], v[1], v.size() > 2 ? v[2] : 0.0);
            have_box = true;
        } else if (line.starts_with("particles")) {
            expected = static_cast<long>(numbers(line.substr(9), k + 1, 1)[0]);
        } else {
            const auto v = numbers(line, k + 1, 3);
            a.disks.push_back({v[0], v[1], v[2]});
        }
    }
    if (!have_box) throw std::invalid_argument("xyr: missing 'box L1 L2 [SHEAR]' line");
    if (expected >= 0 && static_cast<long>(a.disks.size()) != expected)
        throw std::invalid_argument("xyr: 'particles " + std::to_string(expected) + "' but " +
                                    std::to_string(a.disks.size()) + " disk lines");
    check_disks(a.disks, a.cell);
    return a;
}

std::string to_lammps_data(const dem::Simulation& sim, double density) {
    std::ostringstream os;
    os << std::setprecision(17);
    const dem::Cell& c = sim.cell();
    os << "LAMMPS data file written by demlab (2D disks, atom_style sphere)\n\n";
    os << sim.size() << " atoms\n1 atom types\n\n";
    os << "0 " << c.l1() << " xlo xhi\n0 " << c.l2() << " ylo yhi\n-0.5 0.5 zlo zhi\n";
    os << c.offset() << " 0 0 xy xz yz\n\nAtoms # sphere\n\n";
    for (const auto& [id, d] : by_id(sim)) {
        const double rho3 = 3.0 * density / (4.0 * d.r);  // 4/3 pi r^3 rho3 = pi r^2 rho
        os << id + 1 << " 1 " << 2.0 * d.r << ' ' << rho3 << ' ' << d.x << ' ' << d.y << " 0\n";
    }
    return os.str();
}

ImportedAssembly from_lammps_data(std::string_view text) {
    const auto lines = split_lines(text);
    double xlo = 0, xhi = 0, ylo = 0, yhi = 0, xy = 0;
    bool have_x = false, have_y = false;
    long natoms = -1;
    ImportedAssembly a;
    std::vector<std::pair<long, dem::Disk>> atoms;
    for (std::size_t k = 1; k < lines.size(); ++k) {  // line 1 is a title
        const std::string_view line = trim(lines[k]);
        if (line.empty() || line.front() == '#') continue;
        if (line.ends_with("atoms")) {
            natoms = static_cast<long>(numbers(line.substr(0, line.find("atoms")), k + 1, 1)[0]);
        } else if (line.find("xlo xhi") != std::string_view::npos) {
            const auto v = numbers(line.substr(0, line.find("xlo")), k + 1, 2);
            xlo = v[0];
            xhi = v[1];
            have_x = true;
        } else if (line.find("ylo yhi") != std::string_view::npos) {
            const auto v = numbers(line.substr(0, line.find("ylo")), k + 1, 2);
            ylo = v[0];
            yhi = v[1];
            have_y = true;
        } else if (line.find("xy xz yz") != std::string_view::npos) {
            xy = numbers(line.substr(0, line.find("xy")), k + 1, 3)[0];
        } else if (line.starts_with("Atoms")) {
            if (line.find('#') != std::string_view::npos &&
                line.find("sphere") == std::string_view::npos)
                throw std::invalid_argument("lammps-data: only 'Atoms # sphere' is supported");
            for (++k; k < lines.size(); ++k) {
                const std::string_view row = trim(lines[k]);
                if (row.empty()) {
                    if (!atoms.empty()) break;
                    continue;
                }
                if (std::isalpha(static_cast<unsigned char>(row.front()))) break;
                const auto v = numbers(row, k + 1, 6);  // id type diameter density x y [z]
                atoms.push_back({static_cast<long>(v[0]), {v[4] - xlo, v[5] - ylo, 0.5 * v[2]}});
            }
        }
    }
    if (!have_x || !have_y) throw std::invalid_argument("lammps-data: missing xlo xhi / ylo yhi");
    if (natoms >= 0 && static_cast<long>(atoms.size()) != natoms)
        throw std::invalid_argument("lammps-data: header says " + std::to_string(natoms) +
                                    " atoms, Atoms section has " + std::to_string(atoms.size()));
    std::sort(atoms.begin(), atoms.end(),
              [](const auto& p, const auto& q) { return p.first < q.first; });
    for (const auto& [id, d] : atoms) a.disks.push_back(d);
    const double l2 = yhi - ylo;
    a.cell = dem::Cell(xhi - xlo, l2, xy / l2);
    check_disks(a.disks, a.cell);
    return a;
}

}  // namespace demlab::assembly
