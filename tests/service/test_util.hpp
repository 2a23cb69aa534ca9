#pragma once
// Shared helpers of the service unit tests: temp directories and tiny specs.
#include <filesystem>
#include <random>
#include <string>

#include <nlohmann/json.hpp>

namespace demlab::test {

/// A fresh directory under the system temp dir, removed at scope exit.
class TempDir {
public:
    TempDir() {
        std::random_device rd;
        path_ = std::filesystem::temp_directory_path() /
                ("demlab-svc-" + std::to_string(rd()) + std::to_string(rd()));
        std::filesystem::create_directories(path_);
    }
    ~TempDir() {
        std::error_code ec;
        std::filesystem::remove_all(path_, ec);
    }
    const std::filesystem::path& path() const { return path_; }

private:
    std::filesystem::path path_;
};

/// A very small experiment (the service never runs physics in unit tests; the integration
/// tests use the same shape). Distinct seeds give distinct spec hashes.
inline nlohmann::json tiny_spec(int seed, const std::string& series = "III", int n = 8) {
    return {{"series", series}, {"n", n}, {"seed", seed}, {"particles", 64}, {"gamma_max", 0.002}};
}

}  // namespace demlab::test
