#include "store/payload_reader.hpp"

#include <gtest/gtest.h>
#include <hdf5.h>

#include <fstream>

#include "store/error.hpp"
#include "store/payload_writer.hpp"
#include "temp_dir.hpp"

namespace demlab::store {
namespace {

using testing::sample_info;
using testing::TempDir;

template <typename Fn>
std::string error_of(const std::string& code, Fn&& fn) {
    try {
        fn();
        ADD_FAILURE() << "expected an Error with code " << code;
    } catch (const Error& e) {
        EXPECT_EQ(e.code(), code) << e.what();
        return e.what();
    }
    return "";
}

// A payload with a 6 x 4 table (value = 10 * row + col), a 1-D table of 5 rows and a blob.
std::filesystem::path make_payload(const TempDir& dir) {
    const auto path = dir / "p.h5";
    auto w = PayloadWriter::create(path, sample_info());
    w.create_table("/profiles/sigma21", 4, {"p0", "slice stress"});
    for (int r = 0; r < 6; ++r) {
        std::vector<double> row;
        for (int c = 0; c < 4; ++c) row.push_back(10.0 * r + c);
        w.append_row("/profiles/sigma21", row);
    }
    w.create_table("/timeseries/gamma", 1, {"1", "cell shear strain"});
    for (int r = 0; r < 5; ++r) {
        const double v = 0.5 * r;
        w.append_row("/timeseries/gamma", std::span<const double>(&v, 1));
    }
    std::vector<std::byte> blob{std::byte{0}, std::byte{255}, std::byte{17}};
    w.write_blob("/assembly/state", blob, {"1", "opaque state"});
    w.finalize(0.1, 5);
    return path;
}

// Writes a bare HDF5 file with an optional integer format_version attribute.
void write_foreign_file(const std::filesystem::path& path, const long long* version) {
    const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    if (version != nullptr) {
        const hid_t space = H5Screate(H5S_SCALAR);
        const hid_t a =
            H5Acreate2(f, "format_version", H5T_STD_I64LE, space, H5P_DEFAULT, H5P_DEFAULT);
        H5Awrite(a, H5T_NATIVE_LLONG, version);
        H5Aclose(a);
        H5Sclose(space);
    }
    H5Fclose(f);
}

TEST(PayloadReader, ListsDatasetsWithMetadata) {
    TempDir dir;
    const auto r = PayloadReader::open(make_payload(dir));
    const auto& list = r.list();
    ASSERT_EQ(list.size(), 3u);
    EXPECT_EQ(list[0].path, "/assembly/state");
    EXPECT_EQ(list[0].dtype, "uint8");
    EXPECT_FALSE(list[0].appendable);
    EXPECT_EQ(list[1].path, "/profiles/sigma21");
    EXPECT_EQ(list[1].dims, (std::vector<hsize_t>{6, 4}));
    EXPECT_EQ(list[1].dtype, "float64");
    EXPECT_EQ(list[1].units, "p0");
    EXPECT_EQ(list[1].description, "slice stress");
    EXPECT_TRUE(list[1].appendable);
    EXPECT_EQ(list[2].path, "/timeseries/gamma");
    EXPECT_EQ(list[2].dims, (std::vector<hsize_t>{5}));
    EXPECT_EQ(r.read_blob("/assembly/state"),
              (std::vector<std::byte>{std::byte{0}, std::byte{255}, std::byte{17}}));
}

TEST(PayloadReader, RefusesUnknownOrMissingFormatVersion) {
    TempDir dir;
    const long long seven = 7;
    write_foreign_file(dir / "v7.h5", &seven);
    const auto msg = error_of(codes::format_version, [&] { PayloadReader::open(dir / "v7.h5"); });
    EXPECT_NE(msg.find("payload format_version 7 is not supported by this demlab (supports 1)"),
              std::string::npos)
        << msg;
    write_foreign_file(dir / "none.h5", nullptr);
    const auto msg2 =
        error_of(codes::format_version, [&] { PayloadReader::open(dir / "none.h5"); });
    EXPECT_NE(msg2.find("no format_version"), std::string::npos) << msg2;
}

TEST(PayloadReader, RefusesMissingAndNonHdf5Files) {
    TempDir dir;
    error_of(codes::io, [&] { PayloadReader::open(dir / "absent.h5"); });
    std::ofstream(dir / "text.h5") << "plain text";
    const auto msg = error_of(codes::format, [&] { PayloadReader::open(dir / "text.h5"); });
    EXPECT_NE(msg.find("text.h5"), std::string::npos) << msg;
}

TEST(PayloadReader, PathTraversalIsRefused) {
    TempDir dir;
    const auto r = PayloadReader::open(make_payload(dir));
    EXPECT_TRUE(r.has_dataset("/profiles/sigma21"));
    EXPECT_TRUE(r.has_dataset("profiles/sigma21"));
    for (const char* bad :
         {"/profiles/../profiles/sigma21", "../p.h5", "/profiles", "/", "/profiles/sigma21/",
          "/profiles//sigma21", "/etc/passwd", "/profiles/sigma21\n", "%2e%2e/x", ""}) {
        EXPECT_FALSE(r.has_dataset(bad)) << bad;
    }
    error_of(codes::bad_path, [&] { r.read("/profiles/../timeseries/gamma"); });
    error_of(codes::not_found, [&] { r.read("/profiles"); });  // a group, not a dataset
    error_of(codes::not_found, [&] { r.attributes("/nothing/here"); });
}

TEST(PayloadReader, SlicesWithClamping) {
    TempDir dir;
    const auto r = PayloadReader::open(make_payload(dir));
    auto s = r.read_slice("/profiles/sigma21", 1, 3, 2, 4);
    EXPECT_EQ(s.dims, (std::vector<hsize_t>{2, 2}));
    EXPECT_EQ(s.data, (std::vector<double>{12, 13, 22, 23}));
    s = r.read_slice("/profiles/sigma21", 4, kToEnd, 3, 100);  // ends clamped
    EXPECT_EQ(s.dims, (std::vector<hsize_t>{2, 1}));
    EXPECT_EQ(s.data, (std::vector<double>{43, 53}));
    s = r.read_slice("/profiles/sigma21", 6, 6);  // empty at the end
    EXPECT_EQ(s.dims, (std::vector<hsize_t>{0, 4}));
    EXPECT_TRUE(s.data.empty());
    s = r.read_slice("/timeseries/gamma", 2, 4);
    EXPECT_EQ(s.dims, (std::vector<hsize_t>{2}));
    EXPECT_EQ(s.data, (std::vector<double>{1.0, 1.5}));
}

TEST(PayloadReader, OutOfRangeSlicesAreClearErrors) {
    TempDir dir;
    const auto r = PayloadReader::open(make_payload(dir));
    auto msg = error_of(codes::bad_slice, [&] { r.read_slice("/profiles/sigma21", 7, 9); });
    EXPECT_NE(msg.find("row_begin 7 is beyond the extent 6"), std::string::npos) << msg;
    EXPECT_NE(msg.find("[6, 4]"), std::string::npos) << msg;
    msg = error_of(codes::bad_slice, [&] { r.read_slice("/profiles/sigma21", -1, 2); });
    EXPECT_NE(msg.find("negative"), std::string::npos) << msg;
    msg = error_of(codes::bad_slice, [&] { r.read_slice("/profiles/sigma21", 3, 2); });
    EXPECT_NE(msg.find("before"), std::string::npos) << msg;
    msg = error_of(codes::bad_slice, [&] { r.read_slice("/profiles/sigma21", 0, 1, 5, 6); });
    EXPECT_NE(msg.find("col_begin 5"), std::string::npos) << msg;
    msg = error_of(codes::bad_slice, [&] { r.read_slice("/timeseries/gamma", 0, 1, 1, 2); });
    EXPECT_NE(msg.find("1-D"), std::string::npos) << msg;
}

TEST(PayloadReader, StringAttributes) {
    TempDir dir;
    const auto r = PayloadReader::open(make_payload(dir));
    EXPECT_EQ(r.string_attribute("/", "series"), "III");
    EXPECT_EQ(r.string_attribute("/timeseries/gamma", "units"), "1");
    error_of(codes::not_found, [&] { r.string_attribute("/", "nope"); });
    error_of(codes::format, [&] { r.string_attribute("/", "seed"); });
    error_of(codes::format, [&] { r.read_blob("/profiles/sigma21"); });
}

}  // namespace
}  // namespace demlab::store
