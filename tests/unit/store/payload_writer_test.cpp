#include "store/payload_writer.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "store/error.hpp"
#include "store/payload_reader.hpp"
#include "temp_dir.hpp"

namespace demlab::store {
namespace {

using testing::sample_info;
using testing::TempDir;

const Meta kSigma{"p0", "slice shear stress sigma21 / p0; rows = output steps, cols = slices"};

std::vector<double> row_of(int step, int width) {
    std::vector<double> row(static_cast<std::size_t>(width));
    for (int c = 0; c < width; ++c) row[static_cast<std::size_t>(c)] = step * 100.0 + c + 0.25;
    return row;
}

template <typename Fn>
void expect_error(const std::string& code, Fn&& fn, const std::string& needle = "") {
    try {
        fn();
        ADD_FAILURE() << "expected an Error with code " << code;
    } catch (const Error& e) {
        EXPECT_EQ(e.code(), code) << e.what();
        if (!needle.empty()) {
            EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
        }
    }
}

TEST(PayloadWriter, RoundTripOfArraysTablesAndAttributes) {
    TempDir dir;
    const auto final_path = dir / "payload.h5";
    auto w = PayloadWriter::create(final_path, sample_info());
    EXPECT_TRUE(std::filesystem::exists(partial_path_for(final_path)));
    EXPECT_FALSE(std::filesystem::exists(final_path));

    const std::vector<double> xy{0.0, 1.5, 2.0, 3.5, 4.0, 5.5};
    w.write_array("/assembly/positions", xy, {3, 2}, {"D50", "disk centres x, y"});
    const std::vector<std::int32_t> ids{4, -5, 6};
    w.write_array("assembly/ids", ids, {3}, {"1", "disk ids"});
    const std::vector<std::int64_t> big{std::int64_t{1} << 40, -3};
    w.write_array("/snapshots/0003/contacts", big, {2}, {"1", "contact pair keys"});

    w.create_table("/timeseries/gamma", 1, {"1", "cell shear strain"});
    w.create_table("/profiles/sigma21", 5, kSigma);
    const int n = 3000;  // more than one chunk
    for (int s = 0; s < n; ++s) {
        const double g = s * 1e-4;
        w.append_row("/timeseries/gamma", std::span<const double>(&g, 1));
        w.append_row("/profiles/sigma21", row_of(s, 5));
    }
    EXPECT_EQ(w.rows("/timeseries/gamma"), n);
    EXPECT_EQ(w.rows("profiles/sigma21"), n);
    w.set_attribute("/profiles/sigma21", "slice_height", 2.5);
    w.set_attribute("/profiles", "n_slices", std::int64_t{5});
    w.set_attribute("/", "note", "hello");
    w.set_attribute("/profiles/sigma21", "slice_centres", std::vector<double>{0.5, 1.5, 2.5});
    w.set_attribute("/", "note", "replaced");
    w.finalize(
        12.5, 4000,
        {{"peak_sigma21", 0.61}, {"label", "run a"}, {"tags", {1, 2}}, {"nested", {{"k", true}}}});
    EXPECT_FALSE(w.is_open());
    EXPECT_TRUE(std::filesystem::exists(final_path));
    EXPECT_FALSE(std::filesystem::exists(partial_path_for(final_path)));

    const auto r = PayloadReader::open(final_path);
    EXPECT_TRUE(r.complete());
    const auto root = r.root_attributes();
    EXPECT_EQ(root["format_version"], kFormatVersion);
    EXPECT_EQ(root["complete"], 1);
    EXPECT_EQ(root["spec"], sample_info().spec);
    EXPECT_EQ(root["spec_hash"], "sha256:0123abcd");
    EXPECT_EQ(root["seed"], 7);
    EXPECT_EQ(root["code_version"], "0.1.0+test");
    EXPECT_EQ(root["series"], "III");
    EXPECT_EQ(root["created_at"], "2026-12-12T08:30:00Z");
    EXPECT_EQ(root["wall_time_s"], 12.5);
    EXPECT_EQ(root["steps"], 4000);
    EXPECT_EQ(root["peak_sigma21"], 0.61);
    EXPECT_EQ(root["label"], "run a");
    EXPECT_EQ(root["tags"], nlohmann::json({1.0, 2.0}));
    EXPECT_EQ(root["nested"], R"({"k":true})");
    EXPECT_EQ(root["note"], "replaced");

    const auto pos = r.read("/assembly/positions");
    EXPECT_EQ(pos.dims, (std::vector<hsize_t>{3, 2}));
    EXPECT_EQ(pos.data, xy);
    EXPECT_EQ(r.read("/assembly/ids").data, (std::vector<double>{4, -5, 6}));
    EXPECT_EQ(r.read("/snapshots/0003/contacts").data[0], std::ldexp(1.0, 40));
    EXPECT_EQ(r.info("/assembly/ids").dtype, "int32");
    EXPECT_EQ(r.info("/snapshots/0003/contacts").dtype, "int64");

    const auto gamma = r.read("/timeseries/gamma");
    ASSERT_EQ(gamma.dims, (std::vector<hsize_t>{static_cast<hsize_t>(n)}));
    for (int s = 0; s < n; ++s) ASSERT_EQ(gamma.data[static_cast<std::size_t>(s)], s * 1e-4);
    const auto sigma = r.read("/profiles/sigma21");
    ASSERT_EQ(sigma.dims, (std::vector<hsize_t>{static_cast<hsize_t>(n), 5}));
    for (int s = 0; s < n; s += 97) {
        for (int c = 0; c < 5; ++c) {
            ASSERT_EQ(sigma.data[static_cast<std::size_t>(s * 5 + c)], row_of(s, 5)[c]);
        }
    }
    const auto attrs = r.attributes("/profiles/sigma21");
    EXPECT_EQ(attrs["units"], "p0");
    EXPECT_EQ(attrs["slice_height"], 2.5);
    EXPECT_EQ(attrs["slice_centres"], nlohmann::json({0.5, 1.5, 2.5}));
    EXPECT_EQ(r.attributes("/profiles")["n_slices"], 5);
    EXPECT_EQ(r.string_attribute("/profiles/sigma21", "description"), kSigma.description);
}

TEST(PayloadWriter, EveryDatasetCarriesUnitsAndDescription) {
    TempDir dir;
    auto w = PayloadWriter::create(dir / "p.h5", sample_info());
    const std::vector<double> v{1, 2};
    expect_error(
        codes::invalid_argument,
        [&] {
            w.write_array("/a", v, {2}, {"1", ""});
        },
        "description");
    expect_error(
        codes::invalid_argument,
        [&] {
            w.write_array("/a", v, {2}, {"", "x"});
        },
        "units");
    expect_error(
        codes::invalid_argument,
        [&] {
            w.create_table("/t", 2, {"1", ""});
        },
        "description");
    w.write_array("/assembly/radius", v, {2}, {"D50", "disk radii"});
    w.create_table("/timeseries/p", 1, {"p0", "mean stress"});
    w.write_blob("/assembly/blob", std::vector<std::byte>(3, std::byte{7}), {"1", "opaque"});
    w.finalize(1.0, 1);
    const auto r = PayloadReader::open(dir / "p.h5");
    ASSERT_EQ(r.list().size(), 3u);
    for (const auto& d : r.list()) {
        EXPECT_FALSE(d.units.empty()) << d.path;
        EXPECT_FALSE(d.description.empty()) << d.path;
    }
}

TEST(PayloadWriter, RefusesBadInput) {
    TempDir dir;
    RootInfo bad = sample_info();
    bad.spec = "{not json";
    expect_error(
        codes::invalid_argument, [&] { PayloadWriter::create(dir / "x.h5", bad); }, "spec");
    bad = sample_info();
    bad.spec_hash.clear();
    expect_error(
        codes::invalid_argument, [&] { PayloadWriter::create(dir / "x.h5", bad); }, "spec_hash");

    auto w = PayloadWriter::create(dir / "p.h5", sample_info());
    const std::vector<double> v{1, 2, 3};
    expect_error(
        codes::invalid_argument,
        [&] {
            w.write_array("/a", v, {2, 2}, kSigma);
        },
        "4 elements");
    expect_error(codes::bad_path, [&] { w.write_array("/a/../b", v, {3}, kSigma); });
    w.create_table("/t", 2, kSigma);
    expect_error(
        codes::invalid_argument, [&] { w.append_row("/t", v); }, "row_width 2");
    expect_error(
        codes::invalid_argument, [&] { w.append_row("/nope", v); }, "/nope");
    expect_error(
        codes::invalid_argument, [&] { w.create_table("/t", 3, kSigma); }, "row_width");
    expect_error(
        codes::invalid_argument, [&] { w.write_array("/t", v, {3}, kSigma); }, "table");
    expect_error(
        codes::invalid_argument, [&] { w.create_table("/u", 0, kSigma); }, "row_width");
    expect_error(
        codes::not_found, [&] { w.set_attribute("/missing", "a", 1.0); }, "/missing");
    expect_error(codes::invalid_argument, [&] { w.set_attribute("/", "bad name", 1.0); });
    expect_error(
        codes::invalid_argument,
        [&] {
            w.finalize(1.0, 1, {{"complete", 0}});
        },
        "reserved");
    expect_error(
        codes::invalid_argument, [&] { w.finalize(-1.0, 1); }, "wall_time_s");
    w.create_table("/t", 2, kSigma);  // same width: no-op
    w.finalize(1.0, 1);
    expect_error(
        codes::invalid_argument, [&] { w.append_row("/t", v); }, "closed");
    expect_error(
        codes::invalid_argument, [&] { w.flush(); }, "closed");
}

TEST(PayloadWriter, WriteArrayReplacesAnExistingArray) {
    TempDir dir;
    auto w = PayloadWriter::create(dir / "p.h5", sample_info());
    w.write_array("/snapshots/0001/x", std::vector<double>{1, 2, 3}, {3}, kSigma);
    w.write_array("/snapshots/0001/x", std::vector<double>{9, 8}, {2}, kSigma);
    w.finalize(0.0, 0);
    EXPECT_EQ(PayloadReader::open(dir / "p.h5").read("/snapshots/0001/x").data,
              (std::vector<double>{9, 8}));
}

TEST(PayloadWriter, CreateTruncatesAnOldPartial) {
    TempDir dir;
    {
        auto w = PayloadWriter::create(dir / "p.h5", sample_info());
        w.create_table("/timeseries/old", 1, kSigma);
    }
    auto w = PayloadWriter::create(dir / "p.h5", sample_info());
    w.finalize(0.0, 0);
    EXPECT_TRUE(PayloadReader::open(dir / "p.h5").list().empty());
}

TEST(PayloadWriter, FlushMakesRowsVisibleInThePartialFile) {
    TempDir dir;
    auto w = PayloadWriter::create(dir / "p.h5", sample_info());
    w.create_table("/timeseries/e", 1, kSigma);
    for (int s = 0; s < 10; ++s) {
        const double v = s;
        w.append_row("/timeseries/e", std::span<const double>(&v, 1));
    }
    w.flush();
    // Another handle on the same file (same process) sees the flushed rows.
    const auto r = PayloadReader::open(w.partial_path());
    EXPECT_FALSE(r.complete());
    EXPECT_EQ(r.info("/timeseries/e").dims, (std::vector<hsize_t>{10}));
    EXPECT_EQ(r.read("/timeseries/e").data[9], 9.0);
}

TEST(PayloadWriter, ReopenTruncatesToTheCheckpointAndContinues) {
    TempDir dir;
    const auto final_path = dir / "p.h5";
    std::map<std::string, std::int64_t> at_checkpoint;
    {
        auto w = PayloadWriter::create(final_path, sample_info());
        w.create_table("/timeseries/e", 1, kSigma);
        w.create_table("/profiles/u1", 4, kSigma);
        for (int s = 0; s < 50; ++s) {
            const double v = s;
            w.append_row("/timeseries/e", std::span<const double>(&v, 1));
            w.append_row("/profiles/u1", row_of(s, 4));
        }
        w.flush();
        at_checkpoint = w.row_counts();
        // Work after the checkpoint that the resumed run redoes.
        for (int s = 50; s < 70; ++s) {
            const double v = -1;
            w.append_row("/timeseries/e", std::span<const double>(&v, 1));
            w.append_row("/profiles/u1", row_of(-1, 4));
        }
        w.create_table("/timeseries/late", 1, kSigma);
        w.flush();
    }
    EXPECT_EQ(at_checkpoint,
              (std::map<std::string, std::int64_t>{{"/profiles/u1", 50}, {"/timeseries/e", 50}}));
    auto w = PayloadWriter::reopen(final_path, at_checkpoint);
    EXPECT_EQ(w.rows("/timeseries/e"), 50);
    EXPECT_EQ(w.row_counts(), at_checkpoint);
    w.create_table("/profiles/u1", 4, kSigma);      // the resumed run may call it again
    w.create_table("/timeseries/late", 1, kSigma);  // deleted by reopen, created afresh
    for (int s = 50; s < 60; ++s) {
        const double v = s;
        w.append_row("/timeseries/e", std::span<const double>(&v, 1));
        w.append_row("/profiles/u1", row_of(s, 4));
    }
    w.finalize(2.0, 60);

    const auto r = PayloadReader::open(final_path);
    const auto e = r.read("/timeseries/e");
    ASSERT_EQ(e.dims, (std::vector<hsize_t>{60}));
    for (int s = 0; s < 60; ++s) EXPECT_EQ(e.data[static_cast<std::size_t>(s)], s);
    const auto u = r.read("/profiles/u1");
    ASSERT_EQ(u.dims, (std::vector<hsize_t>{60, 4}));
    for (int s = 0; s < 60; ++s)
        EXPECT_EQ(u.data[static_cast<std::size_t>(s * 4 + 3)], row_of(s, 4)[3]);
    EXPECT_EQ(r.info("/timeseries/late").dims, (std::vector<hsize_t>{0}));
}

TEST(PayloadWriter, ReopenRefusesUnusablePartials) {
    TempDir dir;
    const auto final_path = dir / "p.h5";
    expect_error(
        codes::partial_unusable, [&] { PayloadWriter::reopen(final_path, {}); }, "does not exist");

    {
        auto w = PayloadWriter::create(final_path, sample_info());
        w.create_table("/timeseries/e", 1, kSigma);
        const double v = 1;
        w.append_row("/timeseries/e", std::span<const double>(&v, 1));
        w.flush();
    }
    // More rows recorded than the file holds, or a table that is not there.
    expect_error(
        codes::partial_unusable,
        [&] {
            PayloadWriter::reopen(final_path, {{"/timeseries/e", 2}});
        },
        "holds 1");
    expect_error(
        codes::partial_unusable,
        [&] {
            PayloadWriter::reopen(final_path, {{"/timeseries/x", 0}});
        },
        "missing");
    EXPECT_NO_THROW(PayloadWriter::reopen(final_path, {{"/timeseries/e", 1}}));

    // Garbage and a truncated HDF5 file.
    const auto partial = partial_path_for(final_path);
    const auto size = std::filesystem::file_size(partial);
    std::filesystem::resize_file(partial, size / 2);
    expect_error(
        codes::partial_unusable,
        [&] {
            PayloadWriter::reopen(final_path, {{"/timeseries/e", 1}});
        },
        "H5Fopen");
    std::ofstream(partial, std::ios::trunc) << "this is not an HDF5 file";
    try {
        PayloadWriter::reopen(final_path, {});
        ADD_FAILURE() << "reopened garbage";
    } catch (const PartialUnusable& e) {
        EXPECT_NE(std::string(e.what()).find(partial.string()), std::string::npos);
    }
}

TEST(PayloadWriter, InterruptedFlushMarkerMakesReopenRefuse) {
    TempDir dir;
    const auto final_path = dir / "p.h5";
    const auto marker = std::filesystem::path(partial_path_for(final_path).string() + ".flushing");
    {
        auto w = PayloadWriter::create(final_path, sample_info());
        w.create_table("/timeseries/e", 1, kSigma);
        w.flush();
        EXPECT_FALSE(std::filesystem::exists(marker));  // only present while create() writes
    }
    EXPECT_FALSE(std::filesystem::exists(marker));
    std::ofstream(marker).put('x');  // as left by a kill inside create()
    expect_error(
        codes::partial_unusable,
        [&] {
            PayloadWriter::reopen(final_path, {{"/timeseries/e", 0}});
        },
        "interrupted");
    // Starting afresh clears the stale marker.
    auto w = PayloadWriter::create(final_path, sample_info());
    EXPECT_FALSE(std::filesystem::exists(marker));
    w.finalize(0.0, 0);
    EXPECT_FALSE(std::filesystem::exists(marker));
}

TEST(PayloadWriter, DestructorKeepsThePartialForResume) {
    TempDir dir;
    {
        auto w = PayloadWriter::create(dir / "p.h5", sample_info());
        w.create_table("/timeseries/e", 1, kSigma);
        const double v = 3;
        w.append_row("/timeseries/e", std::span<const double>(&v, 1));
        PayloadWriter moved = std::move(w);  // move-only; the moved-to object owns the file
        EXPECT_TRUE(moved.is_open());
    }
    EXPECT_FALSE(std::filesystem::exists(dir / "p.h5"));
    const auto r = PayloadReader::open(partial_path_for(dir / "p.h5"));
    EXPECT_FALSE(r.complete());
    EXPECT_EQ(r.read("/timeseries/e").data, std::vector<double>{3});
}

}  // namespace
}  // namespace demlab::store
