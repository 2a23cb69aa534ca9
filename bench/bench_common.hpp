#pragma once
// Shared set-up of the core benchmarks: a cached assembly and the uniform-shear scene.
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "assembly/generator.hpp"
#include "dem/simulation.hpp"
#include "run/assembly_source.hpp"
#include "spec/canonical.hpp"

namespace demlab::bench {

/// The assembly a default spec with `particles` and `seed` would use, from the runner's cache
/// (generated and stored there on first use, exactly as `demlab run` would).
inline dem::Simulation cached_assembly(std::int64_t particles, std::uint64_t seed,
                                       const std::filesystem::path& cache, int threads) {
    nlohmann::json raw = {
        {"series", "I"},
        {"seed", seed},
        // Local damping's packing (the default until 2026-12-25), under its old id: the one every
        // figure in bench/results/ was measured on.
        {"assembly", {{"generate", {{"particles", particles}, {"relaxation", "local_damping"}}}}},
        {"loading", {{"gamma_max", 0.01}}}};
    const auto spec = spec::parse_experiment(spec::canonicalize_experiment(raw));
    return run::prepare_assembly(spec, cache, threads, {}).sim;
}

/// The same packing (positions, radii, cell, law) with another Verlet skin; velocities restart
/// at zero, which a relaxed packing barely notices.
inline dem::Simulation with_skin(const dem::Simulation& sim, double skin) {
    std::vector<dem::Disk> disks(sim.size());
    for (std::size_t i = 0; i < sim.size(); ++i) {
        const dem::Vec2 x = sim.position(i);
        disks[i] = {x.x, x.y, sim.radius(i)};
    }
    dem::Numerics numerics = sim.numerics();
    numerics.skin = skin;
    return {disks, sim.cell(), sim.contact_law(), numerics};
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
