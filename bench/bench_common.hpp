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
    nlohmann::json raw = {{"series", "I"},
                          {"seed", seed},
                          {"assembly", {{"generate", {{"particles", particles}}}}},
                          {"loading", {{"gamma_max", 0.01}}}};
    const auto spec = spec::parse_experiment(spec::canonicalize_experiment(raw));
    return run::prepare_assembly(spec, cache, threads, {}).sim;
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
