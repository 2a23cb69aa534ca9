#pragma once
// Small assemblies shared by the physics tests. ctest runs every test in its own process, so an
// assembly is generated once and kept in the build tree (written atomically: parallel tests may
// both generate it, and either file is the same because generation is deterministic).
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "assembly/generator.hpp"
#include "assembly/random.hpp"

namespace demlab::test {

inline assembly::GenerateParams small_params(std::int64_t particles, std::uint64_t seed) {
    assembly::GenerateParams p;
    p.particles = particles;
    p.seed = seed;
    // Small packings scatter in density: a wider window keeps the first compaction.
    p.target_void_ratio = 0.18;
    p.void_ratio_tolerance = 0.02;
    return p;
}

inline dem::Simulation small_assembly(std::int64_t particles = 400, std::uint64_t seed = 7,
                                      int threads = 1) {
    const std::filesystem::path dir = std::filesystem::path(DEMLAB_TEST_CACHE);
    std::filesystem::create_directories(dir);
    const auto file =
        dir / ("assembly-" + std::to_string(particles) + "-" + std::to_string(seed) + ".ckpt");
    if (std::filesystem::exists(file)) {
        std::ifstream in(file, std::ios::binary);
        std::vector<char> raw((std::istreambuf_iterator<char>(in)),
                              std::istreambuf_iterator<char>());
        try {
            return dem::Simulation::restore_state(
                std::span(reinterpret_cast<const std::byte*>(raw.data()), raw.size()), threads);
        } catch (const std::runtime_error&) {
            // Written by an older build (checkpoint layout changed): make it again.
        }
    }
    auto a = assembly::generate(small_params(particles, seed));
    const auto bytes = a.sim.save_state();
    const auto tmp = file.string() + ".tmp." + std::to_string(::getpid());
    {
        std::ofstream out(tmp, std::ios::binary);
        out.write(reinterpret_cast<const char*>(bytes.data()),
                  static_cast<std::streamsize>(bytes.size()));
    }
    std::filesystem::rename(tmp, file);
    return dem::Simulation::restore_state(bytes, threads);
}

/// l1 fixed, sigma22 = -1 servo, shear at dA/dt = rate (inertial number for d = rho = p0 = 1).
inline void shear_at_constant_sigma22(dem::Simulation& sim, double rate) {
    dem::CellControl& c = sim.control();
    c.isotropic = false;
    c.mode11 = dem::AxisMode::fixed;
    c.mode22 = dem::AxisMode::stress;
    c.target22 = -1.0;
    c.shear_mode = dem::AxisMode::rate;
    c.shear_rate = rate;
    c.gain = 0.05;
    c.max_rate = 10.0 * std::abs(rate);
    sim.set_local_damping(0.1);  // the quasi-static default (assemblies are made with 0.7)
}

/// The golden regression's packing (tests/golden/shear_100.json): 100 disks on a jittered 5 x 20
/// lattice (seed 2024), kn = kt = 800, friction 0.5, in a fixed 5 x 20 cell, at a tenth of the
/// lightest disk's contact time; skin_scale widens the Verlet skin (the physics is the same).
inline dem::Simulation jittered_lattice_100(double skin_scale = 1.0) {
    assembly::Random rng(2024);
    std::vector<dem::Disk> disks;
    for (int j = 0; j < 20; ++j)
        for (int i = 0; i < 5; ++i)
            disks.push_back({1.0 * i + 0.5 + rng.uniform(-0.04, 0.04),
                             1.0 * j + 0.5 + rng.uniform(-0.04, 0.04), rng.uniform(0.48, 0.53)});
    const dem::ContactLaw law{800.0, 800.0, 0.5, 0.0, false};
    dem::Numerics num;
    num.dt = 0.1 * std::sqrt(M_PI * 0.48 * 0.48 / 800.0);
    num.skin *= skin_scale;
    return dem::Simulation(disks, dem::Cell(5.0, 20.0), law, num);
}

}  // namespace demlab::test
