// `demlab export` as a user runs it: good requests write the files, bad ones (format, snapshot,
// payload without snapshots, missing file) exit non-zero with a message naming the option and
// what is allowed, and write nothing.
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <sstream>

#include "interop/export.hpp"
#include "subprocess.hpp"
#include "synthetic_payload.hpp"
#include "unit/store/temp_dir.hpp"

namespace demlab::interop {
namespace {

struct Outcome {
    int rc;
    std::string output;
};

Outcome demlab(const std::vector<std::string>& args, const std::filesystem::path& dir) {
    std::vector<std::string> argv{DEMLAB_CLI, "export"};
    argv.insert(argv.end(), args.begin(), args.end());
    const auto log = dir / "cli.log";
    std::filesystem::remove(log);
    const int rc = crosscheck::run_child(argv, dir, log).exit_code;
    std::ifstream in(log);
    std::stringstream ss;
    ss << in.rdbuf();
    return {rc, ss.str()};
}

TEST(ExportCli, WritesEachFormat) {
    store::testing::TempDir dir;
    test::write_synthetic_payload(dir / "p.h5");
    for (const auto& f : format_names()) {
        const auto r = demlab({"p.h5", "--format", f}, dir.path());
        EXPECT_EQ(r.rc, 0) << f << ": " << r.output;
    }
    EXPECT_TRUE(std::filesystem::exists(dir / "p.dump"));
    EXPECT_TRUE(std::filesystem::exists(dir / "p.xyz"));
    EXPECT_TRUE(std::filesystem::exists(dir / "p.xdmf"));
    EXPECT_TRUE(std::filesystem::exists(dir / "p_csv/timeseries.csv"));
    EXPECT_TRUE(std::filesystem::exists(dir / "p_csv/profile_u1.csv"));
    EXPECT_TRUE(std::filesystem::exists(dir / "p_csv/snapshot_0001.csv"));
    EXPECT_TRUE(std::filesystem::exists(dir / "p_vtk/particles.pvd"));
    EXPECT_TRUE(std::filesystem::exists(dir / "p_vtk/cell.pvd"));
    EXPECT_TRUE(std::filesystem::exists(dir / "p_vtk/snapshot_0001.vtp"));
    EXPECT_TRUE(std::filesystem::exists(dir / "p_vtk/cell_0001.vtp"));
}

TEST(ExportCli, VtkGoesWhereOutSays) {
    store::testing::TempDir dir;
    test::write_synthetic_payload(dir / "p.h5");
    const auto r = demlab({"p.h5", "--format", "vtk", "-o", "sub/frames"}, dir.path());
    EXPECT_EQ(r.rc, 0) << r.output;
    EXPECT_NE(r.output.find("particles.pvd"), std::string::npos) << r.output;
    EXPECT_TRUE(std::filesystem::exists(dir / "sub/frames/particles.pvd"));
    EXPECT_TRUE(std::filesystem::exists(dir / "sub/frames/snapshot_0000.vtp"));
    EXPECT_FALSE(std::filesystem::exists(dir / "p_vtk"));
}

TEST(ExportCli, UnknownFormatNamesTheAllowedValues) {
    store::testing::TempDir dir;
    test::write_synthetic_payload(dir / "p.h5");
    const auto r = demlab({"p.h5", "--format", "vtu"}, dir.path());
    EXPECT_EQ(r.rc, 3);
    EXPECT_NE(r.output.find("--format"), std::string::npos) << r.output;
    for (const auto& f : format_names()) EXPECT_NE(r.output.find(f), std::string::npos) << r.output;
    EXPECT_THROW(parse_format("vtu"), ExportError);
    EXPECT_EQ(parse_format("vtk"), Format::vtk);
}

TEST(ExportCli, SnapshotOutOfRangeListsTheSnapshots) {
    store::testing::TempDir dir;
    test::write_synthetic_payload(dir / "p.h5");
    for (const auto& f : {"lammps-dump", "xyz", "xdmf", "csv", "vtk"}) {
        const auto r = demlab({"p.h5", "--format", f, "--snapshot", "7", "-o", "x"}, dir.path());
        EXPECT_EQ(r.rc, 3) << f << ": " << r.output;
        EXPECT_NE(r.output.find("--snapshot 7 is out of range"), std::string::npos) << r.output;
        EXPECT_NE(r.output.find("has snapshots 0, 1"), std::string::npos) << r.output;
        EXPECT_FALSE(std::filesystem::exists(dir / "x")) << f;
    }
    const auto neg = demlab({"p.h5", "--format", "xyz", "--snapshot", "-1"}, dir.path());
    EXPECT_EQ(neg.rc, 3) << neg.output;
    EXPECT_NE(neg.output.find("--snapshot"), std::string::npos) << neg.output;
}

// --ascii chooses the vtk arrays' encoding; the other formats are text already, so it is refused
// there (naming the option) before anything is written.
TEST(ExportCli, AsciiIsForVtkOnly) {
    store::testing::TempDir dir;
    test::write_synthetic_payload(dir / "p.h5");
    const auto r = demlab({"p.h5", "--format", "csv", "--ascii"}, dir.path());
    EXPECT_EQ(r.rc, 3) << r.output;
    EXPECT_NE(r.output.find("--ascii applies to --format vtk only"), std::string::npos) << r.output;
    EXPECT_FALSE(std::filesystem::exists(dir / "p_csv"));
    ASSERT_EQ(demlab({"p.h5", "--format", "vtk", "--ascii"}, dir.path()).rc, 0);
    std::ifstream in(dir / "p_vtk/snapshot_0001.vtp");
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_NE(text.find("format=\"ascii\""), std::string::npos);
    EXPECT_EQ(text.find("format=\"binary\""), std::string::npos);
}

TEST(ExportCli, SnapshotFormatsNeedSnapshots) {
    store::testing::TempDir dir;
    test::write_synthetic_payload(dir / "p.h5", /*snapshots=*/false);
    for (const auto& f : {"lammps-dump", "xyz", "vtk"}) {
        const auto r = demlab({"p.h5", "--format", f}, dir.path());
        EXPECT_EQ(r.rc, 3) << f << ": " << r.output;
        EXPECT_NE(r.output.find("has no snapshots"), std::string::npos) << r.output;
    }
    EXPECT_FALSE(std::filesystem::exists(dir / "p_vtk"));
    // Profiles alone make a sidecar, and the CSV needs no snapshots.
    EXPECT_EQ(demlab({"p.h5", "--format", "xdmf"}, dir.path()).rc, 0);
    EXPECT_EQ(demlab({"p.h5", "--format", "csv"}, dir.path()).rc, 0);
    EXPECT_FALSE(std::filesystem::exists(dir / "p_csv/snapshot_0000.csv"));
}

TEST(ExportCli, MissingOrBadSourceFailsCleanly) {
    store::testing::TempDir dir;
    const auto missing = demlab({"nope/p.h5", "--format", "csv"}, dir.path());
    EXPECT_EQ(missing.rc, 3) << missing.output;
    EXPECT_NE(missing.output.find("no payload file"), std::string::npos) << missing.output;
    std::ofstream(dir / "junk.h5") << "not hdf5";
    const auto junk = demlab({"junk.h5", "--format", "csv"}, dir.path());
    EXPECT_EQ(junk.rc, 1) << junk.output;
    EXPECT_NE(junk.output.find("junk.h5"), std::string::npos) << junk.output;
}

}  // namespace
}  // namespace demlab::interop
