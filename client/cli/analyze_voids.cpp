#include "cli/analyze_voids.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "reproduce/void_data.hpp"
#include "store/error.hpp"

namespace demlab::client {
namespace {

// Cells as polygons: a row "ratio,x0,y0,x1,y1,..." per cell, vertices unwrapped from the first
// one by the nearest image of each next one (edges are contacts: far shorter than the cell).
void write_polygons(const reproduce::VoidSnapshot& s, const std::vector<double>& x,
                    const std::vector<double>& y, std::ostream& out) {
    out << "# l1=" << s.l1 << " l2=" << s.l2 << " offset=" << s.offset << " gamma=" << s.gamma_start
        << " increment=" << s.increment << '\n';
    char buf[64];
    for (std::size_t k = 0; k < s.cells.size(); ++k) {
        std::snprintf(buf, sizeof buf, "%.5g", s.cells[k].ratio);
        out << buf;
        double px = 0, py = 0;
        for (auto q = s.vertex_offsets[k]; q < s.vertex_offsets[k + 1]; ++q) {
            const auto id = static_cast<std::size_t>(s.vertex_ids[static_cast<std::size_t>(q)]);
            double vx = x[id], vy = y[id];
            if (q > s.vertex_offsets[k]) {
                double dx = vx - px, dy = vy - py;
                const double n2 = std::round(dy / s.l2);
                dy -= n2 * s.l2;
                dx -= n2 * s.offset;
                dx -= std::round(dx / s.l1) * s.l1;
                vx = px + dx;
                vy = py + dy;
            }
            px = vx;
            py = vy;
            std::snprintf(buf, sizeof buf, ",%.6g,%.6g", vx, vy);
            out << buf;
        }
        out << '\n';
    }
}

constexpr const char* k_script = R"PY(
import sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.collections import PolyCollection
from matplotlib.colors import TwoSlopeNorm

src, stem = sys.argv[1], sys.argv[2]
head = open(src).readline()[2:].split()
meta = {k: float(v) for k, v in (w.split("=") for w in head)}
l1, l2, off = meta["l1"], meta["l2"], meta["offset"]
polys, values = [], []
for line in open(src):
    if line.startswith("#"):
        continue
    f = [float(v) for v in line.split(",")]
    pts = list(zip(f[1::2], f[2::2]))
    # The cell and its periodic neighbours, so that cells across the seams fill the box.
    for a in (-1, 0, 1):
        for b in (-1, 0, 1):
            polys.append([(x + a * l1 + b * off, y + b * l2) for x, y in pts])
            values.append(f[0])
fig, ax = plt.subplots(figsize=(4.0, 4.0 * l2 / l1 + 0.6))
pc = PolyCollection(polys, array=values, cmap="RdBu_r", norm=TwoSlopeNorm(vmin=-3.0, vcenter=1.0, vmax=5.0),
                    edgecolors="0.6", linewidths=0.1)
ax.add_collection(pc)
ax.set_xlim(0, l1)
ax.set_ylim(0, l2)
ax.set_aspect("equal")
ax.set_xlabel("x1 / D50")
ax.set_ylabel("x2 / D50")
ax.set_title("void cells, gamma = %.3g%%, d gamma = %.2g%%" % (100 * meta["gamma"], 100 * meta["increment"]), fontsize=8)
fig.colorbar(pc, ax=ax, shrink=0.6, label="(du1/dx2) / mean")
fig.tight_layout()
for ext in ("png", "svg"):
    fig.savefig(stem + "." + ext, dpi=200)
)PY";

std::string quoted(const std::string& s) {
    std::string out = "'";
    for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return out + "'";
}

bool draw(const VoidsOptions& o, const std::string& file, const reproduce::VoidSnapshot& s,
          const std::string& stem) {
    std::vector<double> x, y;
    reproduce::read_snapshot_positions(file, s.group, x, y);
    const auto dir =
        std::filesystem::temp_directory_path() / ("demlab-voids-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    const auto csv = dir / "cells.csv", script = dir / "voids.py";
    {
        std::ofstream out(csv);
        write_polygons(s, x, y, out);
        std::ofstream(script) << k_script;
    }
    const std::string cmd = quoted(o.python) + " " + quoted(script.string()) + " " +
                            quoted(csv.string()) + " " + quoted(stem);
    const int rc = std::system(cmd.c_str());
    std::filesystem::remove_all(dir);
    return rc == 0 && std::filesystem::exists(stem + ".png");
}

}  // namespace

int analyze_voids(const VoidsOptions& o) {
    try {
        std::cout << "file,snapshot,gamma,increment,vertices,edges,faces,pruned_vertices,"
                     "non_disc_faces,mean_valence,mean_ratio,std_ratio,area_fraction_above_2,"
                     "area_fraction_above_3,spacing_d50,thickness_d50,correlation_fwhm_d50\n";
        for (const auto& f : o.files) {
            const auto snaps = reproduce::read_void_cells(f);
            if (snaps.empty()) {
                std::cerr << "demlab analyze voids: " << f
                          << ": no void cells (run with outputs.void_cells and snapshots)\n";
                return 1;
            }
            for (const auto& s : snaps) {
                analysis::MicrobandOptions mo;
                mo.grid = o.grid;
                const auto m = analysis::microband_measures(s.cells, s.l1, s.l2, s.offset, mo);
                const std::string index = s.group.substr(11, 4);
                char buf[512];
                std::snprintf(buf, sizeof buf,
                              "%s,%s,%.6g,%.4g,%lld,%lld,%lld,%lld,%lld,%.4f,%.4f,%.4f,%.4f,%.4f,"
                              "%.3f,%.3f,%.3f\n",
                              f.c_str(), index.c_str(), s.gamma_start, s.increment,
                              static_cast<long long>(s.vertices), static_cast<long long>(s.edges),
                              static_cast<long long>(s.faces),
                              static_cast<long long>(s.pruned_vertices),
                              static_cast<long long>(s.non_disc_faces), s.mean_valence(),
                              m.mean_ratio, m.std_ratio, m.area_fraction_above[0],
                              m.area_fraction_above[1], m.spacing, m.thickness, m.correlation_fwhm);
                std::cout << buf;
                if (!o.figure.empty()) {
                    const std::string stem = o.figure + "-" + index;
                    if (!draw(o, f, s, stem)) {
                        std::cerr << "demlab analyze voids: " << o.python << " could not draw "
                                  << stem << ".png\n";
                        return 4;
                    }
                    std::cerr << "demlab analyze voids: wrote " << stem << ".png and .svg\n";
                }
            }
        }
        return 0;
    } catch (const store::Error& e) {
        std::cerr << "demlab analyze voids: " << e.what() << "\n";
        return 3;
    } catch (const std::exception& e) {
        std::cerr << "demlab analyze voids: " << e.what() << "\n";
        return 3;
    }
}

}  // namespace demlab::client
