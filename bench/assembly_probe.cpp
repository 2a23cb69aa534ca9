// Makes one assembly and prints its statistics and the time it took.
// Usage: assembly_probe [particles] [seed] [threads] [compaction_friction tolerance [d_min d_max
//        [kn_over_p0]]] (kn_over_p0 0: the default indentation target)
// DEMLAB_RELAXATION=fire selects FIRE relaxation (default: local_damping, the library's default;
// a spec's default is FIRE).
// Prints the steps and seconds of each stage.
// With a friction and a wide tolerance (e.g. 0.5 1) it reports the void ratio one compaction at
// that friction reaches: the reachable range of target_void_ratio (docs/physics.md).
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "assembly/generator.hpp"

int main(int argc, char** argv) {
    demlab::assembly::GenerateParams p;
    if (argc > 1) p.particles = std::atoll(argv[1]);
    if (argc > 2) p.seed = std::strtoull(argv[2], nullptr, 10);
    if (argc > 3) p.threads = std::atoi(argv[3]);
    if (argc > 5) {
        p.compaction_friction = std::atof(argv[4]);
        p.void_ratio_tolerance = std::atof(argv[5]);
    }
    if (argc > 7) {
        p.d_min = std::atof(argv[6]);
        p.d_max = std::atof(argv[7]);
    }
    if (argc > 8) p.kn_over_p0 = std::atof(argv[8]);
    if (const char* r = std::getenv("DEMLAB_RELAXATION"); r && std::string(r) == "fire")
        p.relaxation = demlab::assembly::Relaxation::fire;
    const auto t0 = std::chrono::steady_clock::now();
    std::string last;
    std::int64_t last_steps = 0;
    auto tl = t0;  // a new stage, or a new compaction (steps restart), closes the last one
    auto a = demlab::assembly::generate(p, [&](const std::string& stage, std::int64_t steps) {
        if (!last.empty() && (stage != last || steps < last_steps)) {
            const auto now = std::chrono::steady_clock::now();
            std::fprintf(stderr, "  %-22s ended at %9lld steps, %.2f s\n", last.c_str(),
                         (long long)last_steps, std::chrono::duration<double>(now - tl).count());
            tl = now;
            last = stage;
        }
        if (last.empty()) last = stage;
        last_steps = steps;
    });
    std::fprintf(stderr, "  %-22s ended at %9lld steps\n", last.c_str(), (long long)last_steps);
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto& s = a.stats;
    std::printf("particles %lld  l1 %.3f l2 %.3f  e %.4f  z %.3f  z_nr %.3f (rattlers %lld)\n",
                (long long)s.particles, s.l1, s.l2, s.void_ratio, s.coordination,
                s.coordination_no_rattlers, (long long)s.rattlers);
    std::printf(
        "mean overlap %.5f  kn/p0 %.1f  s11 %.5f s22 %.5f s21 %.2e  unbalanced %.2e  mu_c %.3f\n",
        s.mean_overlap, s.kn_over_p0, s.sigma11, s.sigma22, s.sigma21, s.unbalanced_force_ratio,
        s.compaction_friction);
    // Fabric anisotropy 2 |dev F| / tr F of F = <n n> over the contacts (0: isotropic).
    double f11 = 0.0, f22 = 0.0, f12 = 0.0;
    for (const auto& c : a.sim.contact_forces()) {
        f11 += c.nx * c.nx;
        f22 += c.ny * c.ny;
        f12 += c.nx * c.ny;
    }
    const double fabric = 2.0 * std::hypot(0.5 * (f11 - f22), f12) / (f11 + f22);
    std::printf("fabric anisotropy %.4f\n", fabric);
    // FNV-1a of the whole saved state: two builds that make the same packing print the same.
    std::uint64_t digest = 1469598103934665603ULL;
    for (const std::byte b : a.sim.save_state())
        digest = (digest ^ static_cast<std::uint64_t>(b)) * 1099511628211ULL;
    std::printf("state digest %016llx\n", static_cast<unsigned long long>(digest));
    std::printf("steps %lld  wall %.2f s  (%.1f ns/particle-step)\n", (long long)s.steps, wall,
                wall * 1e9 / (double(s.steps) * double(s.particles)));
}
