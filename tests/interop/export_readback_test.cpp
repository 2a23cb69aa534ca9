// demlab's exports read back by other readers: the LAMMPS dump by LAMMPS itself (read_dump, then
// LAMMPS' own box values and write_dump), extended XYZ, CSV and the XDMF sidecar by
// check_exports.py (h5py + xml.etree, comparing with the payload), the vtk export by VTK's
// readers (check_vtk.py, where python3-vtk9 is installed). On a hand-made payload with strongly
// sheared cells, a hand-made Series III one (gamma 0, lambda the time), and short real Series I
// and III runs.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

#include "interop/export.hpp"
#include "interop/snapshot.hpp"
#include "subprocess.hpp"
#include "support/run_support.hpp"
#include "synthetic_payload.hpp"
#include "unit/store/temp_dir.hpp"

namespace demlab::interop {
namespace {

const std::filesystem::path kLmp = "/usr/bin/lmp";
const std::filesystem::path kPython = "/usr/bin/python3";
const std::string kChecker = std::string(DEMLAB_SOURCE_DIR) + "/tests/interop/check_exports.py";
const std::string kVtkChecker = std::string(DEMLAB_SOURCE_DIR) + "/tests/interop/check_vtk.py";
constexpr int kSkipped = 77;  // check_vtk.py without python3-vtk9

std::string slurp(const std::filesystem::path& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

int run(const std::vector<std::string>& argv, const std::filesystem::path& dir,
        std::string* output = nullptr) {
    const auto log = dir / "child.log";
    std::filesystem::remove(log);
    const int rc = crosscheck::run_child(argv, dir, log).exit_code;
    if (output != nullptr) *output = slurp(log);
    if (rc != 0) ADD_FAILURE() << argv[0] << " exited " << rc << ":\n" << slurp(log);
    return rc;
}

struct LammpsFrame {
    double xlo, xhi, ylo, yhi, xy;
    long atoms;
    std::map<long, std::array<double, 3>> pos;  ///< LAMMPS id -> x, y, z as LAMMPS holds them
};

// Has LAMMPS read every frame of `dump` and report its box (its own xlo, xhi, ylo, yhi, xy) and
// write the atoms back with write_dump.
std::vector<LammpsFrame> lammps_read_back(const std::filesystem::path& dump,
                                          const std::vector<Snapshot>& snaps,
                                          const std::filesystem::path& dir) {
    std::ostringstream in;
    in << "units lj\ndimension 2\nboundary p p p\natom_style sphere\n"
       << "region cell prism 0 1 0 1 -0.5 0.5 0 0 0\ncreate_box 1 cell\n";
    for (std::size_t k = 0; k < snaps.size(); ++k) {
        // No z field: LAMMPS refuses it in 2-D (the dump's z column is 0 anyway).
        in << "read_dump " << dump.string() << " " << snaps[k].step << " x y box yes add keep\n"
           << "print \"BOX $(xlo:%.17g) $(xhi:%.17g) $(ylo:%.17g) $(yhi:%.17g) $(xy:%.17g) "
              "$(count(all))\" append box.txt screen no\n"
           << "write_dump all custom back" << k
           << ".dump id x y z modify sort id format float %.17g\n";
    }
    std::ofstream(dir / "in.readback") << in.str();
    std::filesystem::remove(dir / "box.txt");
    if (run({kLmp.string(), "-in", "in.readback", "-log", "none"}, dir) != 0) return {};

    std::vector<LammpsFrame> out;
    std::istringstream box(slurp(dir / "box.txt"));
    std::string tag;
    for (std::size_t k = 0; k < snaps.size(); ++k) {
        LammpsFrame f{};
        box >> tag >> f.xlo >> f.xhi >> f.ylo >> f.yhi >> f.xy >> f.atoms;
        std::istringstream atoms(slurp(dir / ("back" + std::to_string(k) + ".dump")));
        std::string line;
        while (std::getline(atoms, line) && line.rfind("ITEM: ATOMS", 0) != 0) {
        }
        long id;
        double x, y, z;
        while (atoms >> id >> x >> y >> z) f.pos[id] = {x, y, z};
        out.push_back(std::move(f));
    }
    return out;
}

void expect_lammps_agrees(const std::filesystem::path& payload, const std::filesystem::path& dir) {
    ExportRequest req{payload, Format::lammps_dump, dir / "out.dump", std::nullopt};
    ASSERT_EQ(export_payload(req), std::vector<std::filesystem::path>{req.out});
    const auto reader = store::PayloadReader::open(payload);
    std::vector<Snapshot> snaps;
    for (int k : snapshot_indices(reader)) snaps.push_back(read_snapshot(reader, k));
    ASSERT_FALSE(snaps.empty());
    const auto frames = lammps_read_back(req.out, snaps, dir);
    ASSERT_EQ(frames.size(), snaps.size());
    for (std::size_t k = 0; k < snaps.size(); ++k) {
        const auto& s = snaps[k];
        const auto& f = frames[k];
        const double tol = 1e-12 * s.cell.l1;
        EXPECT_NEAR(f.xlo, 0.0, tol);
        EXPECT_NEAR(f.xhi, s.cell.l1, tol);
        EXPECT_NEAR(f.ylo, 0.0, tol);
        EXPECT_NEAR(f.yhi, s.cell.l2, tol);
        EXPECT_NEAR(f.xy, s.cell.offset, tol);
        ASSERT_EQ(f.atoms, static_cast<long>(s.size()));
        ASSERT_EQ(f.pos.size(), s.size());
        const auto &id = s.column("id").values, &x = s.column("x").values,
                   &y = s.column("y").values;
        for (std::size_t i = 0; i < s.size(); ++i) {
            const auto it = f.pos.find(static_cast<long>(id[i]) + 1);
            ASSERT_NE(it, f.pos.end()) << "particle " << id[i];
            // Any difference means LAMMPS remapped the disk: the box does not hold it.
            EXPECT_NEAR(it->second[0], x[i], tol) << "frame " << k << " particle " << id[i];
            EXPECT_NEAR(it->second[1], y[i], tol) << "frame " << k << " particle " << id[i];
            EXPECT_EQ(it->second[2], 0.0);
        }
    }
}

// check_vtk.py reads the vtk export with VTK; without python3-vtk9 it exits 77 and only the
// text-level checks of the tests below remain (the ctest interop_vtk_readback then skips too).
void expect_vtk_agrees(const std::filesystem::path& payload, const std::filesystem::path& dir) {
    ExportRequest req{payload, Format::vtk, dir / "vtk", std::nullopt};
    export_payload(req);
    const auto log = dir / "vtk.log";
    const int rc =
        crosscheck::run_child({kPython.string(), kVtkChecker, payload.string(), req.out.string()},
                              dir, log)
            .exit_code;
    if (rc == kSkipped) {
        std::cout << "check_vtk.py skipped: " << slurp(log);
        return;
    }
    EXPECT_EQ(rc, 0) << slurp(log);
    EXPECT_NE(slurp(log).find("vtk ok"), std::string::npos) << slurp(log);
}

void expect_python_agrees(const std::filesystem::path& payload, const std::filesystem::path& dir) {
    const std::vector<std::pair<Format, std::string>> formats{
        {Format::xyz, "out.xyz"}, {Format::csv, "csv"}, {Format::xdmf, "sub/out.xdmf"}};
    for (const auto& [format, name] : formats) {
        ExportRequest req{payload, format, dir / name, std::nullopt};
        export_payload(req);
        const std::string kind = format_names()[static_cast<std::size_t>(format)];
        std::string out;
        run({kPython.string(), kChecker, kind, payload.string(), req.out.string()}, dir, &out);
        EXPECT_NE(out.find(kind + " ok"), std::string::npos) << out;
    }
    expect_vtk_agrees(payload, dir);
}

// The number after each `marker` in `text`, in order (`timestep="`, `<Time Value="`, ` time=`).
std::vector<double> numbers_after(const std::string& text, const std::string& marker) {
    std::vector<double> out;
    for (auto at = text.find(marker); at != std::string::npos; at = text.find(marker, at + 1))
        out.push_back(std::strtod(text.c_str() + at + marker.size(), nullptr));
    return out;
}

// The times every time-carrying export gives the snapshots of `payload`: the particles' and the
// cell's .pvd, the XDMF Time and the xyz header's time, each of which must be `want`; and every
// snapshot_NNNN.vtp has one point and one vertex per particle.
void expect_times(const std::filesystem::path& payload, const std::filesystem::path& dir,
                  const std::vector<double>& want, std::size_t particles) {
    export_payload({payload, Format::vtk, dir / "t_vtk", std::nullopt});
    export_payload({payload, Format::xdmf, dir / "t.xdmf", std::nullopt});
    export_payload({payload, Format::xyz, dir / "t.xyz", std::nullopt});
    EXPECT_EQ(numbers_after(slurp(dir / "t_vtk/particles.pvd"), "timestep=\""), want);
    EXPECT_EQ(numbers_after(slurp(dir / "t_vtk/cell.pvd"), "timestep=\""), want);
    EXPECT_EQ(numbers_after(slurp(dir / "t.xdmf"), "<Time Value=\""), want);
    EXPECT_EQ(numbers_after(slurp(dir / "t.xyz"), " time="), want);
    const auto reader = store::PayloadReader::open(payload);
    for (int k : snapshot_indices(reader)) {
        const auto vtp = slurp(dir / "t_vtk" / ("snapshot_000" + std::to_string(k) + ".vtp"));
        const auto n = static_cast<double>(particles);
        EXPECT_EQ(numbers_after(vtp, "NumberOfPoints=\""), std::vector<double>{n}) << k;
        EXPECT_EQ(numbers_after(vtp, "NumberOfVerts=\""), std::vector<double>{n}) << k;
        EXPECT_EQ(numbers_after(vtp, "<DataArray type=\"Int32\" Name=\"id\"").size(), 1u) << k;
    }
}

TEST(ExportReadBack, LammpsReadsTheShearedBoxAndPositions) {
    if (!std::filesystem::exists(kLmp)) GTEST_SKIP() << kLmp << " not installed (package lammps)";
    store::testing::TempDir dir;
    test::write_synthetic_payload(dir / "p.h5");
    expect_lammps_agrees(dir / "p.h5", dir.path());
}

TEST(ExportReadBack, PythonReadsXyzCsvAndXdmf) {
    store::testing::TempDir dir;
    test::write_synthetic_payload(dir / "p.h5");
    expect_python_agrees(dir / "p.h5", dir.path());
}

TEST(ExportReadBack, PythonAndVtkReadASeriesIIIPayload) {
    store::testing::TempDir dir;
    test::write_synthetic_series_iii_payload(dir / "p3.h5");
    expect_python_agrees(dir / "p3.h5", dir.path());
}

TEST(ExportReadBack, TimeMeasureFollowsTheSeries) {
    store::testing::TempDir dir;
    test::write_synthetic_payload(dir / "p.h5");
    test::write_synthetic_series_iii_payload(dir / "p3.h5");
    EXPECT_EQ(time_measure(store::PayloadReader::open(dir / "p.h5")), TimeMeasure::gamma);
    EXPECT_EQ(time_measure(store::PayloadReader::open(dir / "p3.h5")), TimeMeasure::lambda);
    const auto s = read_snapshot(store::PayloadReader::open(dir / "p3.h5"), 2);
    EXPECT_EQ(s.gamma, 0.0);
    EXPECT_EQ(s.time(), test::synthetic_series_iii_cells()[2].lambda);
}

TEST(ExportReadBack, SeriesIIIFramesCarryLambdaAsTimeOthersGamma) {
    store::testing::TempDir dir;
    test::write_synthetic_series_iii_payload(dir / "p3.h5", 25);
    std::vector<double> lambdas;
    for (const auto& c : test::synthetic_series_iii_cells()) lambdas.push_back(c.lambda);
    expect_times(dir / "p3.h5", dir.path(), lambdas, 25);

    test::write_synthetic_payload(dir / "p.h5");
    std::vector<double> gammas;
    for (const auto& c : test::synthetic_cells()) gammas.push_back(c.gamma);
    expect_times(dir / "p.h5", dir.path(), gammas, 40);
}

TEST(ExportReadBack, ARealSeriesIRunExportsAndReadsBack) {
    // 400 disks, a very short strain: the point is a payload as a run writes it.
    auto spec = test::example("series_I");
    spec["loading"]["gamma_max"] = 0.0004;
    spec["outputs"]["timeseries_interval"] = 0.0001;
    spec["outputs"]["profile_interval"] = 0.0002;
    spec["outputs"]["slices"] = 8;
    spec["outputs"]["snapshots"] = {0.0, 0.0002};
    test::QuietControl c;
    store::testing::TempDir dir;
    const auto payload = dir / "run.h5";
    test::run_spec(test::canonical(spec), payload, c);
    const auto reader = store::PayloadReader::open(payload);
    ASSERT_EQ(snapshot_indices(reader), (std::vector<int>{0, 1}));
    EXPECT_GT(read_snapshot(reader, 1).cell.offset, read_snapshot(reader, 0).cell.offset);
    if (std::filesystem::exists(kLmp)) expect_lammps_agrees(payload, dir.path());
    expect_python_agrees(payload, dir.path());
}

TEST(ExportReadBack, ARealSeriesIIIRunCarriesLambdaAsTime) {
    // Series III holds the cell's shear (gamma stays 0) while the peak strain lambda advances:
    // the exports' frames must be told apart by lambda.
    auto spec = test::example("series_III_n8");
    spec["loading"]["n"] = 2;
    spec["loading"]["gamma_max"] = 0.0003;
    spec["outputs"]["timeseries_interval"] = 0.0001;
    spec["outputs"]["profile_interval"] = 0.0001;
    spec["outputs"]["slices"] = 8;
    spec["outputs"]["snapshots"] = {0.0, 0.0001, 0.0002};
    test::QuietControl c;
    store::testing::TempDir dir;
    const auto payload = dir / "run3.h5";
    test::run_spec(test::canonical(spec), payload, c);
    const auto reader = store::PayloadReader::open(payload);
    ASSERT_EQ(snapshot_indices(reader), (std::vector<int>{0, 1, 2}));
    ASSERT_EQ(time_measure(reader), TimeMeasure::lambda);
    std::vector<double> lambdas;
    for (int k : snapshot_indices(reader)) {
        const auto s = read_snapshot(reader, k);
        EXPECT_NEAR(s.gamma, 0.0, 1e-12) << k;
        if (!lambdas.empty()) {
            EXPECT_GT(s.lambda, lambdas.back()) << k;
        }
        lambdas.push_back(s.lambda);
    }
    expect_times(payload, dir.path(), lambdas, read_snapshot(reader, 0).size());
    expect_python_agrees(payload, dir.path());
}

TEST(ExportReadBack, OneSnapshotOnly) {
    store::testing::TempDir dir;
    test::write_synthetic_payload(dir / "p.h5");
    ExportRequest req{dir / "p.h5", Format::xyz, dir / "one.xyz", 1};
    export_payload(req);
    const std::string text = slurp(req.out);
    EXPECT_EQ(text.rfind("40\n", 0), 0u);
    EXPECT_NE(text.find("step=2000 "), std::string::npos);
    EXPECT_EQ(text.find("step=1000 "), std::string::npos);

    ExportRequest vtk{dir / "p.h5", Format::vtk, dir / "one_vtk", 1};
    const auto files = export_payload(vtk);
    const std::vector<std::filesystem::path> want{vtk.out / "snapshot_0001.vtp",
                                                  vtk.out / "cell_0001.vtp",
                                                  vtk.out / "particles.pvd", vtk.out / "cell.pvd"};
    EXPECT_EQ(files, want);
    EXPECT_EQ(numbers_after(slurp(vtk.out / "particles.pvd"), "timestep=\""),
              std::vector<double>{test::synthetic_cells()[1].gamma});
}

}  // namespace
}  // namespace demlab::interop
