#pragma once
// Shared helpers of the service unit tests: temp directories and tiny specs.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>
#include <string>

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
/// Shape of proto/schemas/experiment.schema.json (Series III: 64 disks, gamma_max 0.002).
inline nlohmann::json tiny_spec(int seed, const std::string& series = "III", int n = 8) {
    return {
        {"schema_version", 1},
        {"series", series},
        {"seed", seed},
        {"assembly", {{"generate", {{"particles", 64}}}}},
        {"loading",
         {{"gamma_max", 0.002}, {"n", n}, {"phi", 0.0}, {"rate", {{"inertial_number", 1e-3}}}}},
        {"outputs", {{"profile_interval", 0.001}, {"timeseries_interval", 0.0005}, {"slices", 8}}}};
}

/// A Series III campaign over loading.n (product sweep), in the schema's campaign shape.
inline nlohmann::json tiny_campaign(const std::string& name, const std::vector<int>& ns, int seed) {
    nlohmann::json base = tiny_spec(seed);
    base["loading"].erase("n");
    return {
        {"schema_version", 1},
        {"campaign",
         {{"name", name}, {"base", base}, {"sweep", {{"loading.n", ns}}}, {"mode", "product"}}}};
}

}  // namespace demlab::test
