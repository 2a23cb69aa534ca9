// Payloads must be readable by the standard tools: h5dump and Python's h5py (Debian's
// /usr/bin/python3; the first python3 on PATH may lack h5py).

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <fstream>
#include <sstream>

#include "store/payload_writer.hpp"
#include "temp_dir.hpp"

namespace demlab::store {
namespace {

// Runs a shell command; returns its exit status and fills `output` with stdout+stderr.
int run(const std::string& command, std::string& output) {
    output.clear();
    FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
    if (pipe == nullptr) return -1;
    char buf[4096];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, pipe)) > 0) output.append(buf, n);
    const int status = ::pclose(pipe);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::filesystem::path make_payload(const testing::TempDir& dir) {
    const auto path = dir / "tools.h5";
    auto w = PayloadWriter::create(path, testing::sample_info());
    w.create_table("/profiles/sigma21", 3, {"p0", "slice shear stress"});
    for (int r = 0; r < 4; ++r)
        w.append_row("/profiles/sigma21", std::vector<double>{r + 0.0, r + 0.5, r + 0.75});
    w.create_table("/timeseries/gamma", 1, {"1", "cell shear strain"});
    const double g = 0.01;
    w.append_row("/timeseries/gamma", std::span<const double>(&g, 1));
    w.write_array("/assembly/ids", std::vector<std::int32_t>{3, 1, 2}, {3}, {"1", "disk ids"});
    w.finalize(2.5, 10, {{"peak_sigma21", 0.5}});
    return path;
}

TEST(ExternalTools, H5dumpReadsThePayload) {
    if (std::system("command -v h5dump >/dev/null 2>&1") != 0) GTEST_SKIP() << "h5dump missing";
    testing::TempDir dir;
    const auto path = make_payload(dir);
    std::string out;
    ASSERT_EQ(run("h5dump -H '" + path.string() + "'", out), 0) << out;
    EXPECT_NE(out.find("DATASET \"sigma21\""), std::string::npos) << out;
    EXPECT_NE(out.find("ATTRIBUTE \"units\""), std::string::npos) << out;
    EXPECT_NE(out.find("ATTRIBUTE \"format_version\""), std::string::npos) << out;
    EXPECT_NE(out.find("H5S_UNLIMITED"), std::string::npos) << out;
}

TEST(ExternalTools, H5pyReadsThePayload) {
    if (!std::filesystem::exists("/usr/bin/python3") ||
        std::system("/usr/bin/python3 -c 'import h5py' >/dev/null 2>&1") != 0) {
        GTEST_SKIP() << "/usr/bin/python3 with h5py missing";
    }
    testing::TempDir dir;
    const auto path = make_payload(dir);
    const auto script = dir / "check.py";
    std::ofstream(script) << R"PY(
import json, sys
import h5py
with h5py.File(sys.argv[1], "r") as f:
    a = f.attrs
    assert a["format_version"] == 1, a["format_version"]
    assert a["complete"] == 1
    assert json.loads(a["spec"])["series"] == "III"
    assert a["series"] == "III" and isinstance(a["series"], str)
    assert a["steps"] == 10 and a["wall_time_s"] == 2.5 and a["peak_sigma21"] == 0.5
    seen = []
    def visit(name, obj):
        if isinstance(obj, h5py.Dataset):
            assert isinstance(obj.attrs["units"], str) and obj.attrs["units"], name
            assert isinstance(obj.attrs["description"], str) and obj.attrs["description"], name
            seen.append(name)
    f.visititems(visit)
    assert sorted(seen) == ["assembly/ids", "profiles/sigma21", "timeseries/gamma"], seen
    s = f["profiles/sigma21"]
    assert s.shape == (4, 3) and s.maxshape == (None, 3), (s.shape, s.maxshape)
    assert s[2, 1] == 2.5 and s[3, 2] == 3.75
    assert list(f["assembly/ids"][:]) == [3, 1, 2]
    assert f["timeseries/gamma"].shape == (1,)
print("ok")
)PY";
    std::string out;
    ASSERT_EQ(run("/usr/bin/python3 '" + script.string() + "' '" + path.string() + "'", out), 0)
        << out;
    EXPECT_NE(out.find("ok"), std::string::npos) << out;
}

}  // namespace
}  // namespace demlab::store
