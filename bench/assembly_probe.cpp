// Makes one assembly and prints its statistics and the time it took.
// Usage: assembly_probe [particles] [seed] [threads] [compaction_friction tolerance [d_min d_max
//        [kn_over_p0]]] (kn_over_p0 0: the default indentation target)
// With a friction and a wide tolerance (e.g. 0.5 1) it reports the void ratio one compaction at
// that friction reaches: the reachable range of target_void_ratio (docs/physics.md).
#include <chrono>
#include <cstdio>
#include <cstdlib>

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
    const auto t0 = std::chrono::steady_clock::now();
    auto a = demlab::assembly::generate(p, [](const std::string& stage, std::int64_t steps) {
        if (steps % 20000 == 0)
            std::fprintf(stderr, "  %s: %lld steps\n", stage.c_str(), (long long)steps);
    });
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
    std::printf("steps %lld  wall %.2f s  (%.1f ns/particle-step)\n", (long long)s.steps, wall,
                wall * 1e9 / (double(s.steps) * double(s.particles)));
}
