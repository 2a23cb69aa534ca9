#pragma once
// Running experiments from tests: example specs, a quiet Control, temporary payload paths.
#include <atomic>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "run/runner.hpp"
#include "spec/canonical.hpp"
#include "spec/experiment_spec.hpp"

namespace demlab::test {

inline nlohmann::json example(const std::string& name) {
    std::ifstream in(std::string(DEMLAB_SOURCE_DIR) + "/proto/examples/valid/" + name + ".json");
    return nlohmann::json::parse(in);
}

inline nlohmann::json canonical(const nlohmann::json& raw) {
    return spec::canonicalize_experiment(raw);
}

class QuietControl : public run::Control {
  public:
    void on_progress(const run::Progress& p) override {
        ++reports;
        if (p.stage.rfind("assembly", 0) != 0) ++experiment_reports;
        last = p;
        if (cancel_after > 0 && reports >= cancel_after) cancel = true;
        if (cancel_after_experiment > 0 && experiment_reports >= cancel_after_experiment)
            cancel = true;
    }
    bool cancel_requested() const override { return cancel.load(); }
    int reports = 0;
    /// Reports of the experiment itself, not of making its packing: the same whether or not the
    /// packing was in the cache.
    int experiment_reports = 0;
    int cancel_after = 0;
    int cancel_after_experiment = 0;
    std::atomic<bool> cancel{false};
    run::Progress last;
};

inline std::filesystem::path scratch(const std::string& name) {
    const auto dir = std::filesystem::path(DEMLAB_TEST_CACHE) / "runs";
    std::filesystem::create_directories(dir);
    const auto p = dir / (name + "-" + std::to_string(::getpid()) + ".h5");
    std::filesystem::remove(p);
    std::filesystem::remove(p.string() + ".partial");
    std::filesystem::remove(p.string() + ".ckpt");
    return p;
}

inline run::Result run_spec(const nlohmann::json& canonical_spec,
                            const std::filesystem::path& payload, run::Control& control) {
    run::Options o;
    o.payload = payload;
    o.assembly_cache = std::filesystem::path(DEMLAB_TEST_CACHE) / "assemblies";
    return run::execute(canonical_spec, o, control);
}

}  // namespace demlab::test
