#pragma once
// A fresh directory per test, removed afterwards (kept when the test failed, for inspection).

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "store/payload_writer.hpp"

namespace demlab::store::testing {

class TempDir {
  public:
    TempDir() {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        std::string name = "demlab_store_";
        if (info != nullptr) name += std::string(info->test_suite_name()) + "_" + info->name();
        name += '_';
        name += std::to_string(::getpid());
        for (char& c : name) {
            if (c == '/') c = '_';
        }
        path_ = std::filesystem::temp_directory_path() / name;
        std::filesystem::remove_all(path_);
        std::filesystem::create_directories(path_);
    }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
    ~TempDir() {
        if (!::testing::Test::HasFailure()) {
            std::error_code ec;
            std::filesystem::remove_all(path_, ec);
        }
    }
    const std::filesystem::path& path() const { return path_; }
    std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

  private:
    std::filesystem::path path_;
};

/// Root attributes for tests.
inline RootInfo sample_info() {
    RootInfo info;
    info.spec = R"({"series":"III","seed":7})";
    info.spec_hash = "sha256:0123abcd";
    info.seed = 7;
    info.code_version = "0.1.0+test";
    info.series = "III";
    info.created_at = "2026-12-12T08:30:00Z";
    return info;
}

}  // namespace demlab::store::testing
