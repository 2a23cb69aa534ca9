// Runs one experiment spec in-process and prints its summary (a developer's probe; the user-facing
// command is `demlab run`). Usage: run_probe SPEC.json OUT.h5 [key=value ...] (dotted paths).
#include <cstdio>
#include <fstream>
#include <iostream>

#include "run/runner.hpp"
#include "spec/canonical.hpp"

namespace {
class Printer : public demlab::run::Control {
  public:
    void on_progress(const demlab::run::Progress& p) override {
        if (++n_ % 50 == 0)
            std::fprintf(stderr, "\r%-24s %5.1f%%  strain %.5f  %.2e p-steps/s   ", p.stage.c_str(),
                         100 * p.fraction, p.strain, p.particle_steps_per_s);
    }
    bool cancel_requested() const override { return false; }

  private:
    int n_ = 0;
};
}  // namespace

int main(int argc, char** argv) {
    if (argc < 3) {
        std::fprintf(stderr, "usage: run_probe SPEC.json OUT.h5 [a.b.c=json ...]\n");
        return 2;
    }
    std::ifstream in(argv[1]);
    nlohmann::json spec = nlohmann::json::parse(in);
    for (int k = 3; k < argc; ++k) {
        const std::string kv = argv[k];
        const auto eq = kv.find('=');
        std::string path =
            "/";  // built with += : GCC 12 warns falsely (-Wrestrict) on "lit" + string
        path += kv.substr(0, eq);
        for (auto& c : path)
            if (c == '.') c = '/';
        spec[nlohmann::json::json_pointer(path)] = nlohmann::json::parse(kv.substr(eq + 1));
    }
    Printer printer;
    demlab::run::Options o;
    o.payload = argv[2];
    // The build tree's cache whatever the working directory (a relative "build/assembly-cache"
    // made a run from inside build/ generate the 10,020-disk packing again, ~10 min).
    o.assembly_cache = DEMLAB_BUILD_DIR "/assembly-cache";
    o.threads = 0;  // the spec's numerics.threads
    try {
        auto r = demlab::run::execute(demlab::spec::canonicalize_experiment(spec), o, printer);
        std::fprintf(stderr, "\n");
        std::cout << r.summary.dump(1) << std::endl;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "\nerror: %s\n", e.what());
        return 1;
    }
}
