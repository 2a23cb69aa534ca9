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

void refuse_coincident_centres(const ImportedAssembly& a) {
    const std::size_t n = a.disks.size();
    if (n < 2) return;
    const dem::Cell& cell = a.cell;
    double r_max = 0.0;
    for (const auto& d : a.disks) r_max = std::max(r_max, d.r);
    // Pairs that matter are closer than r_max. In reduced coordinates that is at most
    // r_max / l2 vertically and (r_max + |offset| r_max / l2) / l1 horizontally, |offset| <= l1/2.
    const double reach1 = (r_max + 0.5 * cell.l1() * r_max / cell.l2()) / cell.l1();
    const double reach2 = r_max / cell.l2();
    const int nb1 = std::max(1, static_cast<int>(1.0 / reach1));
    const int nb2 = std::max(1, static_cast<int>(1.0 / reach2));
    std::vector<double> s1(n), s2(n);
    std::vector<std::vector<std::size_t>> bins(static_cast<std::size_t>(nb1) * nb2);
    auto bin_of = [&](double s, int nb) { return std::min(nb - 1, static_cast<int>(s * nb)); };
    for (std::size_t i = 0; i < n; ++i) {
        const dem::Vec2 r = cell.to_reduced(a.disks[i].x, a.disks[i].y);
        s1[i] = r.x - std::floor(r.x);
        s2[i] = r.y - std::floor(r.y);
        bins[static_cast<std::size_t>(bin_of(s2[i], nb2)) * nb1 + bin_of(s1[i], nb1)].push_back(i);
    }
    auto check = [&](std::size_t i, std::size_t j) {
        double d1 = s1[j] - s1[i], d2 = s2[j] - s2[i];
        d1 -= std::round(d1);
        d2 -= std::round(d2);
        const dem::Vec2 d = cell.to_real(d1, d2);
        const double limit = 0.5 * (a.disks[i].r + a.disks[j].r);
        if (d.x * d.x + d.y * d.y < limit * limit)
            throw std::invalid_argument(
                "disks " + std::to_string(std::min(i, j) + 1) + " and " +
                std::to_string(std::max(i, j) + 1) + " have centres " +
                std::to_string(std::hypot(d.x, d.y)) +
                " apart, less than half the sum of their radii (" + std::to_string(limit) +
                "): coincident or nearly coincident centres cannot be equilibrated");
    };
    // Each bin against itself and the bins above and to its right (and the diagonals), each
    // neighbouring pair of bins once; with fewer than three bins along an axis, all along it.
    for (int b2 = 0; b2 < nb2; ++b2)
        for (int b1 = 0; b1 < nb1; ++b1) {
            const auto& here = bins[static_cast<std::size_t>(b2) * nb1 + b1];
            std::vector<int> others;
            for (int o2 = (nb2 < 3 ? -b2 : -1); o2 <= (nb2 < 3 ? nb2 - 1 - b2 : 1); ++o2)
                for (int o1 = (nb1 < 3 ? -b1 : -1); o1 <= (nb1 < 3 ? nb1 - 1 - b1 : 1); ++o1) {
                    const int q2 = ((b2 + o2) % nb2 + nb2) % nb2,
                              q1 = ((b1 + o1) % nb1 + nb1) % nb1;
                    const int q = q2 * nb1 + q1, self = b2 * nb1 + b1;
                    if (q > self) others.push_back(q);
                }
            for (std::size_t x = 0; x < here.size(); ++x) {
                for (std::size_t y = x + 1; y < here.size(); ++y) check(here[x], here[y]);
                for (const int q : others)
                    for (const std::size_t j : bins[static_cast<std::size_t>(q)]) check(here[x], j);
            }
        }
}

}  // namespace demlab::assembly
