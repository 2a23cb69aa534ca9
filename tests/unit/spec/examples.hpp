#pragma once
// Loading the request examples of proto/examples/ in tests.

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

namespace demlab::spec::test {

inline std::filesystem::path examples_dir() {
    return std::filesystem::path(DEMLAB_SOURCE_DIR) / "proto" / "examples";
}

inline std::string read_text(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
}

inline nlohmann::json read_json(const std::filesystem::path& path) {
    return nlohmann::json::parse(read_text(path));
}

/// The request files of examples/<sub>/ (not the .expected.json files), sorted.
inline std::vector<std::filesystem::path> example_files(const std::string& sub) {
    std::vector<std::filesystem::path> files;
    for (const auto& entry : std::filesystem::directory_iterator(examples_dir() / sub)) {
        const std::string name = entry.path().filename().string();
        if (entry.path().extension() == ".json" && name.find(".expected.") == std::string::npos) {
            files.push_back(entry.path());
        }
    }
    std::sort(files.begin(), files.end());
    return files;
}

inline bool is_campaign(const nlohmann::json& request) {
    return request.is_object() && request.contains("campaign");
}

}  // namespace demlab::spec::test
