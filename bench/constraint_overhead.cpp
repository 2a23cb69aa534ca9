// What the body-force constraint and the recorded measurements add to a step (issue: at most 15%).
// Runs, interleaved and on one cached assembly, the same number of steps as
//   core      the bare DEM loop (Simulation::run, the runner's cell control, no outputs)
//   I         `demlab run` of Series I (no constraint; time series and profiles recorded)
//   II        Series II (controller on, B = 0)
//   III       Series III, n = 8 (controller on, the sinusoid driven)
// and prints the median wall time of each with its ratio to `core` and to Series I.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "bench/bench_common.hpp"
#include "run/runner.hpp"

using namespace demlab;

namespace {
class Silent : public run::Control {
  public:
    void on_progress(const run::Progress&) override {}
    bool cancel_requested() const override { return false; }
};

nlohmann::json spec_of(const std::string& series, std::int64_t particles, double gamma, int threads,
                       int slices) {
    nlohmann::json s = {
        {"schema_version", 1},
        {"series", series},
        {"seed", 1},
        {"assembly", {{"generate", {{"particles", particles}, {"relaxation", "local_damping"}}}}},
        {"loading", {{"gamma_max", gamma}}},
        {"outputs",
         {{"slices", slices},
          {"profile_interval", gamma / 4},
          {"timeseries_interval", gamma / 20}}},
        {"numerics", {{"threads", threads}}}};
    if (series == "III") s["loading"]["n"] = 8;
    return spec::canonicalize_experiment(s);
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}
}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"body-force constraint and measurement overhead"};
    std::int64_t particles = 10020;
    double gamma = 0.002;
    int repeats = 3, threads = 1, slices = 128;
    std::string cache = "build/assembly-cache", workdir = "build/constraint-overhead";
    app.add_option("--particles", particles, "assembly size")->check(CLI::Range(100, 100000));
    app.add_option("--gamma", gamma, "strain of each run")->check(CLI::Range(1e-4, 0.05));
    app.add_option("--repeats", repeats, "interleaved repeats (median reported)")
        ->check(CLI::Range(1, 20));
    app.add_option("--threads", threads, "force-loop threads")->check(CLI::Range(1, 64));
    app.add_option("--slices", slices, "profile slices")->check(CLI::Range(4, 1024));
    app.add_option("--cache", cache, "assembly cache directory");
    app.add_option("--workdir", workdir, "where the payloads go");
    CLI11_PARSE(app, argc, argv);
    std::filesystem::create_directories(workdir);

    Silent silent;
    std::map<std::string, std::vector<double>> wall;
    std::int64_t steps = 0;
    double dt = 0.0;
    const std::vector<std::string> variants = {"I", "core", "II",
                                               "III"};  // I first: it sets the steps
    for (int r = 0; r < repeats; ++r) {
        for (const auto& v : variants) {
            if (v == "core") {
                const auto t0 = std::chrono::steady_clock::now();
                dem::Simulation sim = bench::cached_assembly(particles, 1, cache, threads);
                dem::ContactLaw law = sim.contact_law();
                law.friction = 0.5;
                law.lammps_conventions = false;
                sim.set_contact_law(law);
                sim.set_local_damping(0.1);
                sim.set_time_step(dt);
                sim.set_reference();
                bench::uniform_shear(sim, 1e-4);
                sim.run(steps);
                wall[v].push_back(seconds_since(t0));
                continue;
            }
            run::Options o;
            o.payload = std::filesystem::path(workdir) / ("series_" + v + ".h5");
            o.assembly_cache = cache;
            o.resume = false;
            std::filesystem::remove(o.payload);
            const auto t0 = std::chrono::steady_clock::now();
            const auto result =
                run::execute(spec_of(v, particles, gamma, threads, slices), o, silent);
            wall[v].push_back(seconds_since(t0));
            if (v == "I" && steps == 0) {
                steps = result.summary["steps"].get<std::int64_t>();
                dt = result.summary["dt"].get<double>();
            }
        }
    }
    const double core = median(wall["core"]), series_i = median(wall["I"]);
    std::printf(
        "constraint_overhead: %lld particles, %lld steps per run (gamma %.4g), %d thread(s), %d "
        "slices, "
        "medians of %d interleaved runs\n",
        static_cast<long long>(particles), static_cast<long long>(steps), gamma, threads, slices,
        repeats);
    std::printf("%-6s %10s %12s %10s %12s\n", "run", "wall s", "ns/p-step", "vs core",
                "vs Series I");
    for (const std::string v : {"core", "I", "II", "III"}) {
        const double m = median(wall[v]);
        std::printf("%-6s %10.3f %12.1f %9.1f%% %11.1f%%\n", v.c_str(), m,
                    1e9 * m / (static_cast<double>(steps) * static_cast<double>(particles)),
                    100.0 * (m / core - 1.0), 100.0 * (m / series_i - 1.0));
    }
    std::printf(
        "reproduce: build/bench/constraint_overhead --particles %lld --gamma %g --threads %d "
        "--slices %d "
        "--repeats %d\n",
        static_cast<long long>(particles), gamma, threads, slices, repeats);
}
