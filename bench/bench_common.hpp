#pragma once
// Shared set-up of the core benchmarks: a cached assembly and the uniform-shear scene.
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "assembly/generator.hpp"
#include "dem/simulation.hpp"

namespace demlab::bench {

/// Loads the assembly for (particles, seed) from `cache`, generating and storing it if missing.
inline dem::Simulation cached_assembly(std::int64_t particles, std::uint64_t seed,
                                       const std::filesystem::path& cache, int threads) {
    std::filesystem::create_directories(cache);
    const auto file =
        cache / ("assembly-" + std::to_string(particles) + "-" + std::to_string(seed) + ".ckpt");
    if (std::filesystem::exists(file)) {
        std::ifstream in(file, std::ios::binary);
        std::vector<char> raw((std::istreambuf_iterator<char>(in)),
                              std::istreambuf_iterator<char>());
        return dem::Simulation::restore_state(
            std::span(reinterpret_cast<const std::byte*>(raw.data()), raw.size()), threads);
    }
    assembly::GenerateParams p;
    p.particles = particles;
    p.seed = seed;
    p.threads = threads;
    auto a = assembly::generate(p);
    const auto bytes = a.sim.save_state();
    std::ofstream out(file, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
    return std::move(a.sim);
}

/// The paper's scene: l1 fixed, sigma22 = -p0 servo, shear at inertial number I (d = rho = p = 1).
inline void uniform_shear(dem::Simulation& sim, double inertial_number) {
    dem::CellControl& c = sim.control();
    c.isotropic = false;
    c.mode11 = dem::AxisMode::fixed;
    c.mode22 = dem::AxisMode::stress;
    c.target22 = -1.0;
    c.shear_mode = dem::AxisMode::rate;
    c.shear_rate = inertial_number;
    c.gain = 0.05;
    c.max_rate = 10.0 * inertial_number;
}

}  // namespace demlab::bench
