#include "assembly/generator.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

#include "assembly/fire.hpp"
#include "assembly/random.hpp"
#include "assembly/size_distribution.hpp"

namespace demlab::assembly {

namespace {
constexpr double kStartPacking = 0.40;  // random placement without overlaps (far below RSA jamming)
constexpr double kCompactionDamping = 0.7;
// FIRE removes the kinetic energy of a fast compaction as it goes: ten times the rate of the
// damped protocol reaches the same void ratio and coordination (bench/assembly_relaxation).
constexpr double kFireCompactionRate = 5e-2;
constexpr double kDampedCompactionRate = 5e-3;
// Cap on the servo's strain rate once the packing carries p0 (equilibrium, stiffening); the
// compaction from a gas has its own, GenerateParams::compaction_rate.
constexpr double kEquilibriumRate = 5e-3;
constexpr int kCheckInterval = 200;
// Jamming from a gas takes tens of per cent of strain at a rate capped in physical time, so its
// steps grow as sqrt(kn); and a frictionless packing much stiffer than this never settled near
// jamming (kn/p0 = 1e5, 500 disks: unbalanced force still 1e-2 after 5e6 steps). Stiffer packings
// are jammed at this stiffness and then stiffened under the stress servo.
constexpr double kStiffestCompaction = 1000.0;  // kn/p0
constexpr double kStiffeningFactor = 4.0;       // per re-equilibrated stage

void require(bool ok, const std::string& what) {
    if (!ok) throw std::invalid_argument(what);
}

// Random sequential placement: largest disks first, each at a random free spot.
std::vector<dem::Disk> place_randomly(const std::vector<double>& diameters, double l1, double l2,
                                      Random& rng) {
    std::vector<std::size_t> order(diameters.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return diameters[a] > diameters[b]; });
    const double dmax = diameters[order.front()];
    const int g1 = std::max(1, static_cast<int>(l1 / dmax));
    const int g2 = std::max(1, static_cast<int>(l2 / dmax));
    std::vector<std::vector<std::size_t>> grid(static_cast<std::size_t>(g1) * g2);
    std::vector<dem::Disk> disks(diameters.size());
    auto cell_of = [&](double x, double y) {
        const int cx = std::min(g1 - 1, static_cast<int>(x / l1 * g1));
        const int cy = std::min(g2 - 1, static_cast<int>(y / l2 * g2));
        return std::pair(cx, cy);
    };
    for (std::size_t idx : order) {
        const double r = 0.5 * diameters[idx];
        bool placed = false;
        for (int attempt = 0; attempt < 100000 && !placed; ++attempt) {
            const double x = rng.uniform() * l1, y = rng.uniform() * l2;
            const auto [cx, cy] = cell_of(x, y);
            bool free = true;
            for (int ox = -1; ox <= 1 && free; ++ox) {
                for (int oy = -1; oy <= 1 && free; ++oy) {
                    const int gx = (cx + ox + g1) % g1, gy = (cy + oy + g2) % g2;
                    for (std::size_t j : grid[static_cast<std::size_t>(gy) * g1 + gx]) {
                        double dx = disks[j].x - x, dy = disks[j].y - y;
                        dx -= l1 * std::nearbyint(dx / l1);
                        dy -= l2 * std::nearbyint(dy / l2);
                        const double rs = disks[j].r + r;
                        if (dx * dx + dy * dy < rs * rs) {
                            free = false;
                            break;
                        }
                    }
                }
            }
            if (free) {
                disks[idx] = {x, y, r};
                grid[static_cast<std::size_t>(cy) * g1 + cx].push_back(idx);
                placed = true;
            }
        }
        if (!placed) throw std::runtime_error("assembly.generate: random placement failed");
    }
    return disks;
}

void set_servo(dem::Simulation& sim, bool isotropic, double max_rate) {
    dem::CellControl& c = sim.control();
    c.isotropic = isotropic;
    c.mode11 = dem::AxisMode::stress;
    c.mode22 = dem::AxisMode::stress;
    c.target11 = c.target22 = -1.0;
    c.shear_rate = 0.0;
    c.shear_mode = isotropic ? dem::AxisMode::rate : dem::AxisMode::stress;
    c.target21 = 0.0;
    c.gain = 0.05;
    c.max_rate = max_rate;
}

AssemblyStats measure(const dem::Simulation& sim) {
    AssemblyStats s;
    const dem::ContactStats cs = sim.contact_stats();
    s.particles = static_cast<std::int64_t>(sim.size());
    s.l1 = sim.cell().l1();
    s.l2 = sim.cell().l2();
    s.void_ratio = void_ratio(sim);
    s.coordination = cs.coordination;
    s.coordination_no_rattlers = cs.coordination_no_rattlers;
    s.rattlers = cs.rattlers;
    s.mean_overlap = cs.mean_overlap;
    s.kn_over_p0 = sim.contact_law().kn;
    s.sigma11 = sim.contact_stress().s11;
    s.sigma22 = sim.contact_stress().s22;
    s.sigma21 = sim.contact_stress().s21;
    s.unbalanced_force_ratio = sim.unbalanced_force_ratio();
    s.steps = sim.steps();
    return s;
}

// Rebuilds `sim` with the contact law `law`, keeping positions and cell (the time step follows the
// stiffness), and equilibrates it again under the stress servo.
void restiffen(dem::Simulation& sim, const dem::ContactLaw& law, const GenerateParams& p,
               Relaxation how, double m_min, double max_rate, const GenerateProgress& progress,
               std::int64_t& steps, const std::string& stage) {
    dem::Numerics n2 = sim.numerics();
    n2.dt = p.time_step_fraction * std::sqrt(m_min / std::max(law.kn, law.kt));
    std::vector<dem::Disk> now(sim.size());
    for (std::size_t i = 0; i < sim.size(); ++i) {
        const dem::Vec2 x = sim.position(i);
        now[sim.ids()[i]] = {x.x, x.y, sim.radius(i)};
    }
    dem::Cell cell(sim.cell().l1(), sim.cell().l2(), sim.cell().shear());
    steps += sim.steps();
    sim = dem::Simulation(now, cell, law, n2);
    set_servo(sim, false, max_rate);
    std::optional<FireScope> relaxation;
    if (how == Relaxation::fire) relaxation.emplace(sim);
    equilibrate(sim, p.max_unbalanced, p.max_steps, progress, stage);
}

// One compaction at a given friction: returns the equilibrated frictional-stage simulation.
struct Attempt {
    double friction;  // during compaction
    double rate;      // cap on the isotropic compaction strain rate
    std::uint64_t placement_seed;
    Relaxation relaxation;
};

dem::Simulation compact(const GenerateParams& p, const std::vector<double>& diameters,
                        const Attempt& attempt, const GenerateProgress& progress,
                        std::int64_t& steps) {
    const double compaction_friction = attempt.friction;
    // The local-damping protocol ran every stage at the compaction rate (5e-3).
    const double servo_rate = std::min(attempt.rate, kEquilibriumRate);
    const bool fire = attempt.relaxation == Relaxation::fire;
    double solid = 0.0;
    for (double d : diameters) solid += M_PI * 0.25 * d * d;
    const double l1 = std::sqrt(solid / (kStartPacking * p.aspect));
    const double l2 = p.aspect * l1;
    Random rng(attempt.placement_seed);
    const std::vector<dem::Disk> disks = place_randomly(diameters, l1, l2, rng);

    // Initial stiffness guess from the indentation target (kn/p0 ~ 0.82/indentation in 2D at
    // z ~ 4, see METHOD §0); refined after compaction because the overlaps scale as 1/kn.
    const double kn_target = p.kn_over_p0 > 0.0 ? p.kn_over_p0 : 0.82 / p.indentation;
    const double kn = std::min(kn_target, kStiffestCompaction);
    dem::ContactLaw law{kn, kn * p.kt_over_kn, compaction_friction, 0.0, false};
    double d_small = *std::min_element(diameters.begin(), diameters.end());
    const double m_min = M_PI * 0.25 * d_small * d_small;
    dem::Numerics num;
    num.dt = p.time_step_fraction * std::sqrt(m_min / std::max(law.kn, law.kt));
    num.local_damping = kCompactionDamping;
    num.skin = p.skin;
    num.threads = p.threads;
    dem::Simulation sim(disks, dem::Cell(l1, l2), law, num);
    // Gas to jammed at fixed aspect, then each axis on its own servo so that the final state is
    // isotropic in stress (the aspect moves by a fraction of a percent).
    set_servo(sim, true, attempt.rate);
    {
        std::optional<FireScope> relaxation;
        if (fire) relaxation.emplace(sim);
        while (std::abs(sim.contact_stress().pressure() - 1.0) > 0.02) {
            sim.run(kCheckInterval);
            if (progress) progress("compaction", sim.steps());
            if (sim.steps() > p.max_steps)
                throw std::runtime_error("assembly: compaction did not reach p0 within max_steps");
        }
    }
    set_servo(sim, false, servo_rate);
    {
        std::optional<FireScope> relaxation;
        if (fire) relaxation.emplace(sim);
        equilibrate(sim, p.max_unbalanced, p.max_steps, progress, "compaction equilibrium");
    }
    while (law.kn < kn_target) {
        law.kn = std::min(kn_target, law.kn * kStiffeningFactor);
        law.kt = law.kn * p.kt_over_kn;
        restiffen(sim, law, p, attempt.relaxation, m_min, servo_rate, progress, steps,
                  "stiffening");
    }

    if (p.kn_over_p0 <= 0.0) {
        for (int it = 0; it < 6; ++it) {
            const double overlap = sim.contact_stats().mean_overlap;
            if (std::abs(overlap / p.indentation - 1.0) < 0.02) break;
            law.kn *= overlap / p.indentation;
            law.kt = law.kn * p.kt_over_kn;
            restiffen(sim, law, p, attempt.relaxation, m_min, servo_rate, progress, steps,
                      "stiffness calibration");
        }
    }
    // Test friction, then equilibrium again; quasi-static damping from here on.
    law.friction = p.friction;
    sim.set_contact_law(law);
    sim.set_local_damping(kCompactionDamping);
    equilibrate(sim, p.max_unbalanced, p.max_steps, progress, "friction");
    sim.zero_velocities();
    sim.set_reference();
    steps += sim.steps();
    return sim;
}
}  // namespace

const char* relaxation_name(Relaxation r) {
    return r == Relaxation::fire ? "fire" : "local_damping";
}

double void_ratio(const dem::Simulation& sim) {
    double solid = 0.0;
    for (std::size_t i = 0; i < sim.size(); ++i) solid += M_PI * sim.radius(i) * sim.radius(i);
    return (sim.cell().area() - solid) / solid;
}

std::int64_t equilibrate(dem::Simulation& sim, double max_unbalanced, std::int64_t max_steps,
                         const GenerateProgress& progress, const std::string& stage) {
    const std::int64_t start = sim.steps();
    const dem::CellControl& c = sim.control();
    for (;;) {
        sim.run(kCheckInterval);
        const dem::Stress& s = sim.contact_stress();
        auto near = [](dem::AxisMode m, double v, double t) {
            return m != dem::AxisMode::stress || std::abs(v - t) < 1e-3;
        };
        const bool stress_ok = near(c.mode11, s.s11, c.target11) &&
                               near(c.mode22, s.s22, c.target22) &&
                               near(c.shear_mode, s.s21, c.target21);
        if (progress) progress(stage, sim.steps());
        if (stress_ok && sim.unbalanced_force_ratio() < max_unbalanced) break;
        if (sim.steps() - start > max_steps)
            throw std::runtime_error("assembly: '" + stage + "' did not reach equilibrium within " +
                                     std::to_string(max_steps) + " steps");
    }
    return sim.steps() - start;
}

Assembly generate(const GenerateParams& p, const GenerateProgress& progress) {
    require(p.particles >= 16 && p.particles <= 200000,
            "assembly.generate.particles must be in 16..200000");
    require(p.aspect >= 0.2 && p.aspect <= 10.0, "assembly.generate.aspect must be in 0.2..10");
    require(p.target_void_ratio >= 0.16 && p.target_void_ratio <= 0.25,
            "assembly.generate.target_void_ratio must be in 0.16..0.25 (what compaction reaches)");
    require(p.kn_over_p0 > 0.0 || (p.indentation >= 1e-5 && p.indentation <= 0.05),
            "material.stiffness.indentation must be in 1e-5..0.05");
    require(p.compaction_rate >= 0.0, "assembly.generate.compaction_rate must be >= 0");
    require(p.time_step_fraction > 0.0 && p.time_step_fraction <= 0.35,
            "numerics.time_step_fraction must be in (0, 0.35]");
    const std::vector<double> diameters =
        sample_diameters(static_cast<std::size_t>(p.particles), p.d_min, p.d_max, p.seed);

    // Too dense: bisect the compaction friction upwards. Too loose even without friction: small
    // assemblies scatter by +-0.005 in e from placement to placement, so try another placement
    // compacted more slowly (with FIRE: by local damping). Every attempt is derived from the seed:
    // the result is deterministic.
    double lo = 0.0, hi = 0.5;
    const double rate = p.compaction_rate > 0.0            ? p.compaction_rate
                        : p.relaxation == Relaxation::fire ? kFireCompactionRate
                                                           : kDampedCompactionRate;
    Attempt attempt{p.compaction_friction, rate, p.seed ^ 0x5eed5eed5eedULL, p.relaxation};
    std::int64_t spent = 0;
    constexpr int kMaxAttempts = 8;
    for (int k = 1;; ++k) {
        dem::Simulation sim = compact(p, diameters, attempt, progress, spent);
        const double e = void_ratio(sim);
        if (std::abs(e - p.target_void_ratio) <= p.void_ratio_tolerance) {
            AssemblyStats st = measure(sim);
            st.compaction_friction = attempt.friction;
            st.steps = spent;
            return {std::move(sim), st};
        }
        if (k == kMaxAttempts)
            throw std::runtime_error(
                "assembly: void ratio " + std::to_string(e) + " misses target_void_ratio " +
                std::to_string(p.target_void_ratio) + " +- " +
                std::to_string(p.void_ratio_tolerance) + " after " + std::to_string(kMaxAttempts) +
                " compactions (frictionless random packings of these sizes reach e ~ 0.17-0.18)");
        if (e < p.target_void_ratio) {
            lo = attempt.friction;
            attempt.friction = 0.5 * (lo + hi);
        } else if (attempt.friction > lo) {
            hi = attempt.friction;
            attempt.friction = 0.5 * (lo + hi);
        } else {
            attempt.placement_seed =
                attempt.placement_seed * 6364136223846793005ULL + 1442695040888963407ULL;
            if (attempt.relaxation == Relaxation::fire) {
                // FIRE stops at the nearest rest state; the slow creep of local damping packs
                // denser (400 disks, seeds 1-8: e 0.1759 +- 0.0022 against 0.1736 +- 0.0035),
                // and a slower FIRE compaction hardly does. So a packing too loose for the
                // target is made again the slow way.
                attempt.relaxation = Relaxation::local_damping;
                attempt.rate = kDampedCompactionRate;
            } else {
                attempt.rate *= 0.5;
            }
        }
    }
}

}  // namespace demlab::assembly
