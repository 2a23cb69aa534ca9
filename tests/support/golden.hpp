#pragma once
// Golden files (tests/golden/NAME): a test compares what it computed with the stored file, or,
// with DEMLAB_REGENERATE_GOLDEN set, rewrites the file from what it computed and skips.
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

namespace demlab::test {

struct Golden {
    std::string path;
    bool regenerated = false;              ///< the file was rewritten from `got`: skip the test
    std::optional<nlohmann::json> stored;  ///< the file's content (empty: missing)
};

inline Golden golden_file(const std::string& name, const nlohmann::json& got) {
    Golden g;
    g.path = std::string(DEMLAB_SOURCE_DIR) + "/tests/golden/" + name;
    if (std::getenv("DEMLAB_REGENERATE_GOLDEN")) {
        std::ofstream(g.path) << got.dump(1) << '\n';
        g.regenerated = true;
        return g;
    }
    if (std::ifstream in(g.path); in) g.stored = nlohmann::json::parse(in);
    return g;
}

}  // namespace demlab::test
