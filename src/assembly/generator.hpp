#pragma once
// Dense isotropic packings like the paper's: N polydisperse disks, compacted isotropically at a
// reduced friction to the target void ratio, stiffness calibrated to a mean indentation, then
// friction set to its test value and re-equilibrated. The result is the full DEM state (contact
// history included), so a cached assembly restarts exactly.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "assembly/size_distribution.hpp"
#include "dem/simulation.hpp"

namespace demlab::assembly {

/// How the frictionless stages (compaction, equilibrium at p0, stiffening) reach rest.
enum class Relaxation {
    /// Cundall local damping 0.7 throughout, compaction_rate 5e-3: the packings of every result
    /// before 2026-12-25 and of the reproduction (docs/reproduction*.md). The long damped creep
    /// after reaching p0 (most of the steps) also ages the packing.
    local_damping,
    /// FIRE minimisation (assembly/fire.hpp), compaction_rate 5e-2, a spec's default since
    /// 2026-12-25: 7 to 10 times faster at 1,000 and 10,020 disks, the same void ratio,
    /// coordination, fabric, Series I curve and rate convergence within the seed-to-seed spread
    /// (docs/physics.md); quenched, not aged.
    fire,
};
/// "fire" or "local_damping", as the spec names them.
const char* relaxation_name(Relaxation r);

struct GenerateParams {
    std::int64_t particles = 10020;
    double d_min = 0.45;  ///< D50
    double d_max = 1.40;  ///< D50
    SizeLaw sizes = SizeLaw::power_law;
    double aspect = 2.5;  ///< l2 / l1
    /// Reached within void_ratio_tolerance by tuning friction; below 1,000 disks, which pack
    /// looser, the band's upper side widens by up to two tolerances (generator.cpp).
    double target_void_ratio = 0.172;
    double void_ratio_tolerance = 0.005;
    double compaction_friction = 0.0;  ///< starting friction during compaction
    /// Cap on the isotropic strain rate while compacting; 0: the relaxation's own (FIRE 5e-2,
    /// local damping 5e-3).
    double compaction_rate = 0.0;
    /// The library's default stays local damping: the core tests' and benchmarks' packings, on
    /// which their bounds were measured. A spec always sets it (FIRE unless it names another).
    Relaxation relaxation = Relaxation::local_damping;
    double max_unbalanced = 1e-4;  ///< equilibrium criterion at the end of each stage
    double friction = 0.5;         ///< test friction set after compaction
    double kt_over_kn = 1.0;
    double kn_over_p0 = 0.0;          ///< fixed stiffness if > 0 ...
    double indentation = 0.0011;      ///< ... else mean overlap / D50 to calibrate kn for
    double time_step_fraction = 0.1;  ///< dt = fraction * sqrt(m_min / max(kn, kt))
    double skin = 0.1;
    int threads = 1;
    std::uint64_t seed = 1;
    std::int64_t max_steps = 5'000'000;  ///< give up (with an error) beyond this many steps
};

struct AssemblyStats {
    std::int64_t particles = 0;
    double l1 = 0.0, l2 = 0.0;
    double void_ratio = 0.0;
    double coordination = 0.0;
    double coordination_no_rattlers = 0.0;
    std::int64_t rattlers = 0;
    double mean_overlap = 0.0;  ///< D50
    double kn_over_p0 = 0.0;
    double sigma11 = 0.0, sigma22 = 0.0, sigma21 = 0.0;  ///< p0
    double unbalanced_force_ratio = 0.0;
    double compaction_friction = 0.0;  ///< friction the compaction finally used
    std::int64_t steps = 0;            ///< DEM steps spent making it
};

struct Assembly {
    dem::Simulation sim;  ///< at rest, reference set, test friction, sigma = -p0 I
    AssemblyStats stats;
    /// DEM steps this call of generate() ran: stats.steps, less those before a resumed state.
    std::int64_t steps_run = 0;
};

/// Progress callback: (stage name, steps so far). It may throw to stop the generation.
using GenerateProgress = std::function<void(const std::string&, std::int64_t)>;

/// A point where a generation can stop and later go on: every check of its loops (every 200
/// steps), after the progress callback.
struct GenerationPause {
    std::int64_t steps_run = 0;  ///< DEM steps this call of generate() has run so far
    /// The progress callback threw (a cancel, a drain): the generation ends after this call, and
    /// whatever this call throws is dropped for the progress callback's exception.
    bool stopping = false;
    /// The generation's state here, for generate(..., resume_from): the resumed generation ends
    /// with the packing the uninterrupted one makes, to the bit. Costs a copy of the DEM state.
    std::function<std::vector<std::byte>()> state;
};
/// Called at every pause; it saves `state()` when it chooses to.
using GenerationCheckpoint = std::function<void(const GenerationPause&)>;

/// A resume state that is unreadable or belongs to other parameters (nothing has run yet).
class StaleGenerationState : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
};

/// Throws std::invalid_argument naming the field for bad parameters, std::runtime_error when the
/// packing cannot reach equilibrium within max_steps. `resume_from` (empty: from zero) is a
/// GenerationPause::state() of a generation with the same parameters, the thread count aside;
/// throws StaleGenerationState when it is not.
Assembly generate(const GenerateParams& params, const GenerateProgress& progress = {},
                  const GenerationCheckpoint& checkpoint = {},
                  std::span<const std::byte> resume_from = {});

/// Void ratio of a cell: (cell area - solid area) / solid area, overlaps not subtracted.
double void_ratio(const dem::Simulation& sim);

/// Relaxes at constant stress until |sigma - target| < 1e-3 p0 (both axes) and the unbalanced
/// force ratio is below max_unbalanced; returns steps used. Throws after max_steps.
/// `progress` is called after every check, also after the one that finds it at rest.
std::int64_t equilibrate(dem::Simulation& sim, double max_unbalanced, std::int64_t max_steps,
                         const GenerateProgress& progress = {}, const std::string& stage = {});

/// equilibrate's test of the end: at its stress targets and below max_unbalanced. A state saved
/// from the last check's progress call is already at rest, and must not be relaxed further.
bool at_rest(const dem::Simulation& sim, double max_unbalanced);

}  // namespace demlab::assembly
