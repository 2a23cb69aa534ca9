// ns per particle-step of the uniform-shear stage at constant sigma22 (the paper's scene).
// Usage: core_speed [--particles 2000,10020] [--threads 1,2] [--steps 4000] [--repeats 5]
#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <sstream>
#include <thread>

#include "bench/bench_common.hpp"

namespace {
double cpu_seconds() {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}
double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

// Nanoseconds for a cache line written on one core to be seen on the other: two threads bounce
// a counter. On a virtual machine this depends on where the host put the two vCPUs (it has
// changed from hour to hour here), and so does a team's speed-up: the particles near the
// threads' boundary and the reaction slots move between the caches every step. Quoted beside
// the speed-ups, it says which placement a figure was measured on.
constexpr int kTransferRounds = 200000, kTransferRepeats = 3;
double line_transfer_ns() {
    std::vector<double> ns;
    for (int r = 0; r < kTransferRepeats; ++r) {
        alignas(64) std::atomic<int> turn{0};
        auto bounce = [&](int me) {
            for (int k = 0; k < kTransferRounds; ++k) {
                // With one free core the other thread must be let in, or each turn waits for
                // the scheduler's time slice.
                for (int polls = 0; turn.load(std::memory_order_acquire) != 2 * k + me; ++polls)
                    if (polls > 4096) std::this_thread::yield();
                turn.store(2 * k + me + 1, std::memory_order_release);
            }
        };
        const auto t0 = std::chrono::steady_clock::now();
        std::thread other(bounce, 1);
        bounce(0);
        other.join();
        ns.push_back(std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0)
                         .count() /
                     (2.0 * kTransferRounds));
    }
    return median(ns);
}
}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"demlab core speed: uniform shear at constant sigma22"};
    std::vector<std::int64_t> sizes{2000, 10020};
    std::vector<int> threads{1, 2};
    std::int64_t steps = 4000;
    int repeats = 5;
    double inertial = 1e-4;
    std::string cache = "build/assembly-cache";
    double skin = 0.0;
    app.add_option("--particles", sizes, "assembly sizes")->delimiter(',');
    app.add_option("--threads", threads, "thread counts")->delimiter(',');
    app.add_option("--steps", steps, "timed steps per run");
    app.add_option("--repeats", repeats, "runs per setting (median reported)");
    app.add_option("--inertial", inertial, "inertial number of the shear");
    app.add_option("--cache", cache, "assembly cache directory");
    app.add_option("--skin", skin, "Verlet skin in D50 (0: the packing's own)");
    CLI11_PARSE(app, argc, argv);

    std::printf("# command: core_speed --particles");
    for (auto n : sizes) std::printf(" %lld", static_cast<long long>(n));
    std::printf(" --threads");
    for (int t : threads) std::printf(" %d", t);
    std::printf(" --steps %lld --repeats %d", static_cast<long long>(steps), repeats);
    if (skin > 0.0) std::printf(" --skin %g", skin);
    std::printf("\n");
    if (std::any_of(threads.begin(), threads.end(), [](int t) { return t > 1; }))
        std::printf("# a cache line between two threads: %.0f ns one way (median of %d x %d)\n",
                    line_transfer_ns(), kTransferRepeats, kTransferRounds);
    std::printf("%8s %7s %12s %12s %12s %10s %8s\n", "disks", "threads", "ns/p-step", "min",
                "cpu-ns/p-st", "B/particle", "rebuilds");
    for (std::int64_t n : sizes) {
        auto packing = demlab::bench::cached_assembly(n, 1, cache, 1);
        if (skin > 0.0) packing = demlab::bench::with_skin(packing, skin);
        const auto base = packing.save_state();
        for (int t : threads) {
            std::vector<double> wall, cpu;
            double bytes = 0.0;
            std::int64_t rebuilds = 0;
            for (int r = 0; r < repeats; ++r) {
                auto sim = demlab::dem::Simulation::restore_state(base, t);
                demlab::bench::uniform_shear(sim, inertial);
                sim.run(200);  // warm caches and the team
                const auto r0 = sim.neighbour_rebuilds();
                const double c0 = cpu_seconds();
                const auto w0 = std::chrono::steady_clock::now();
                sim.run(steps);
                const double w =
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
                const double c = cpu_seconds() - c0;
                wall.push_back(w * 1e9 / (static_cast<double>(steps) * static_cast<double>(n)));
                cpu.push_back(c * 1e9 / (static_cast<double>(steps) * static_cast<double>(n)) / t);
                bytes = sim.bytes_per_particle();
                rebuilds = sim.neighbour_rebuilds() - r0;
            }
            std::printf("%8lld %7d %12.2f %12.2f %12.2f %10.0f %8lld\n", static_cast<long long>(n),
                        t, median(wall), *std::min_element(wall.begin(), wall.end()), median(cpu),
                        bytes, static_cast<long long>(rebuilds));
            std::fflush(stdout);
        }
    }
}
