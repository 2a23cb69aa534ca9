#include "assembly/generator.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <type_traits>
#include <utility>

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

// One compaction at a given friction: its result is the equilibrated frictional-stage simulation.
struct Attempt {
    double friction;  // during compaction
    double rate;      // cap on the isotropic compaction strain rate
    std::uint64_t placement_seed;
    Relaxation relaxation;
};

// equilibrate()'s loop, for a stage that began at step `start`: `going_on` is called after every
// check that does not end it, `progress` after the one that does.
void relax(dem::Simulation& sim, double max_unbalanced, std::int64_t max_steps, std::int64_t start,
           const std::string& stage, const std::function<void()>& going_on,
           const GenerateProgress& progress) {
    for (;;) {
        sim.run(kCheckInterval);
        if (at_rest(sim, max_unbalanced)) {
            if (progress) progress(stage, sim.steps());
            return;
        }
        if (sim.steps() - start > max_steps)
            throw std::runtime_error("assembly: '" + stage + "' did not reach equilibrium within " +
                                     std::to_string(max_steps) + " steps");
        going_on();
    }
}

// The stages of one attempt, in order. A generation stops and resumes only inside their loops.
enum class Stage : std::uint32_t {
    compaction,              // gas to p0 at fixed aspect
    compaction_equilibrium,  // each axis on its own servo
    stiffening,              // rounds of kn x 4 up to the target, each re-equilibrated
    calibration,             // rounds of kn scaled to the indentation target
    friction,                // the test friction, equilibrated by local damping
};

// What the control flow holds besides the simulation: which attempt, which stage, which round.
struct Cursor {
    std::int32_t attempt_number = 1;
    // Attempts that came out too loose at the bracket's lowest friction (a new placement each).
    std::int32_t loose_attempts = 0;
    double lo = 0.0, hi = 0.5;  // bracket of the compaction friction
    Attempt attempt{};
    std::int64_t spent = 0;  // steps of the simulations this generation has finished with
    Stage stage = Stage::compaction;
    std::int32_t calibration_round = 0;
    dem::ContactLaw law{};         // the attempt's law, as the stages change it
    std::int64_t stage_start = 0;  // sim.steps() when the current stage's loop began
};

// Fixed-layout bytes of a resume state (native byte order: a state is resumed on the machine
// kind that made it, as the DEM state is).
class StateWriter {
  public:
    template <class T>
    void put(const T& v) {
        static_assert(std::is_trivially_copyable_v<T>);
        const auto* b = reinterpret_cast<const std::byte*>(&v);
        out_.insert(out_.end(), b, b + sizeof v);
    }
    void put_bytes(std::span<const std::byte> bytes) {
        put(static_cast<std::uint64_t>(bytes.size()));
        out_.insert(out_.end(), bytes.begin(), bytes.end());
    }
    std::vector<std::byte> take() { return std::move(out_); }

  private:
    std::vector<std::byte> out_;
};

class StateReader {
  public:
    explicit StateReader(std::span<const std::byte> in) : in_(in) {}
    template <class T>
    T get() {
        static_assert(std::is_trivially_copyable_v<T>);
        T v;
        std::memcpy(&v, take(sizeof v).data(), sizeof v);
        return v;
    }
    std::span<const std::byte> get_bytes() {
        return take(static_cast<std::size_t>(get<std::uint64_t>()));
    }
    bool done() const { return pos_ == in_.size(); }

  private:
    std::span<const std::byte> take(std::size_t n) {
        if (in_.size() - pos_ < n) throw StaleGenerationState("generation state truncated");
        const auto out = in_.subspan(pos_, n);
        pos_ += n;
        return out;
    }
    std::span<const std::byte> in_;
    std::size_t pos_ = 0;
};

constexpr std::uint64_t kStateMagic = 0x314e4547424c4d44ULL;  // "DMLBGEN1"
constexpr std::uint32_t kStateVersion = 2;
constexpr int kMaxAttempts = 8;
// A too-loose attempt compacts the next placement at half the rate, down to this fraction of the
// first local-damping attempt's: slower compaction packs denser on large packings, but on small
// ones the placement dominates (100 disks, seed 1: e 0.178-0.190 over seven attempts with no trend
// in the rate), and each halving doubled the steps until one attempt ran out of max_steps.
constexpr double kSlowestRateFraction = 1.0 / 8.0;
// A FIRE attempt too loose at the lowest friction tries new placements by FIRE this many times
// before the slow way (local damping's creep packs denser). One 1,000-disk FIRE attempt takes
// about 0.5 s and came out too loose for 0.172 + 0.005 on one seed of 16 (seed 2), where the
// damped attempt that replaced it took 5.8 s; placed again by FIRE it takes 1.2 s.
constexpr int kFirePlacements = 2;
// Frictionless packings of few disks are looser than the target (the finite size of a periodic
// cell: 100 disks reach e ~ 0.183, 10,020 disks 0.172). Below kFiniteSizeParticles, each
// too-loose frictionless attempt widens the upper side of the accepted band by one
// void_ratio_tolerance, at most kMaxWidening times, so that a small packing ends as dense as its
// placements allow instead of failing. Larger packings keep the band target +- tolerance. The
// packing's e is in its metadata.
constexpr std::int64_t kFiniteSizeParticles = 1000;
constexpr int kMaxWidening = 2;
double accepted_upper_void_ratio(const GenerateParams& p, int loose_attempts) {
    const int widening =
        p.particles < kFiniteSizeParticles ? std::min(loose_attempts, kMaxWidening) : 0;
    return p.target_void_ratio + p.void_ratio_tolerance * (1 + widening);
}

// Every parameter that shapes the packing (not the thread count: results do not depend on it).
std::vector<std::byte> parameter_bytes(const GenerateParams& p) {
    StateWriter w;
    w.put(p.particles);
    for (double v : {p.d_min, p.d_max, p.aspect, p.target_void_ratio, p.void_ratio_tolerance,
                     p.compaction_friction, p.compaction_rate, p.max_unbalanced, p.friction,
                     p.kt_over_kn, p.kn_over_p0, p.indentation, p.time_step_fraction, p.skin})
        w.put(v);
    w.put(static_cast<std::uint32_t>(p.relaxation));
    w.put(static_cast<std::uint32_t>(p.sizes));
    w.put(p.seed);
    w.put(p.max_steps);
    return w.take();
}

// A generation run as a state machine over (attempt, stage, round), so that it can be saved at
// any check of its loops and continued from there in another process.
class Generation {
  public:
    Generation(const GenerateParams& p, const GenerateProgress& progress,
               const GenerationCheckpoint& checkpoint);
    /// Continues from a saved state. Throws StaleGenerationState.
    void resume(std::span<const std::byte> state);
    Assembly run();

  private:
    // FIRE over one stage's loop when the attempt relaxes by FIRE; a resumed one first.
    class Relaxing {
      public:
        explicit Relaxing(Generation& g);
        ~Relaxing() { g_.fire_.reset(); }
        Relaxing(const Relaxing&) = delete;
        Relaxing& operator=(const Relaxing&) = delete;

      private:
        Generation& g_;
    };

    void start_attempt();
    void compact();
    void compaction();
    void stiffening();
    void calibration();
    void settle(const std::string& stage);
    void restiffen(const std::string& stage);
    void next_attempt(double void_ratio);
    void begin(Stage stage);
    void pause(const std::string& stage);
    std::int64_t total_steps() const { return cur_.spent + (sim_ ? sim_->steps() : 0); }
    double servo_rate() const { return std::min(cur_.attempt.rate, kEquilibriumRate); }
    double first_rate() const {
        return p_.compaction_rate > 0.0            ? p_.compaction_rate
               : p_.relaxation == Relaxation::fire ? kFireCompactionRate
                                                   : kDampedCompactionRate;
    }
    // The slowest compaction of a too-loose placement (by local damping, FIRE's fallback).
    double slowest_rate() const {
        return kSlowestRateFraction *
               (p_.compaction_rate > 0.0 ? p_.compaction_rate : kDampedCompactionRate);
    }
    std::vector<std::byte> save() const;

    const GenerateParams& p_;
    const GenerateProgress& progress_;
    const GenerationCheckpoint& checkpoint_;
    std::vector<double> diameters_;
    double kn_target_ = 0.0, m_min_ = 0.0;
    Cursor cur_;
    std::int64_t steps_before_ = 0;   // steps a resumed state had run
    bool resumed_mid_round_ = false;  // resumed inside a stiffening or calibration round
    std::optional<FireScope::State> fire_resume_;
    std::optional<dem::Simulation> sim_;
    std::optional<FireScope> fire_;  // after sim_: destroyed before it
};

Generation::Relaxing::Relaxing(Generation& g) : g_(g) {
    if (g.cur_.attempt.relaxation != Relaxation::fire) return;
    if (g.fire_resume_) {
        g.fire_.emplace(*g.sim_, *g.fire_resume_);
        g.fire_resume_.reset();
    } else {
        g.fire_.emplace(*g.sim_);
    }
}

Generation::Generation(const GenerateParams& p, const GenerateProgress& progress,
                       const GenerationCheckpoint& checkpoint)
    : p_(p),
      progress_(progress),
      checkpoint_(checkpoint),
      diameters_(sample_diameters(static_cast<std::size_t>(p.particles), p.d_min, p.d_max, p.seed,
                                  p.sizes)) {
    // Initial stiffness guess from the indentation target (kn/p0 ~ 0.82/indentation in 2D at
    // z ~ 4, see METHOD §0); refined after compaction because the overlaps scale as 1/kn.
    kn_target_ = p.kn_over_p0 > 0.0 ? p.kn_over_p0 : 0.82 / p.indentation;
    const double d_small = *std::min_element(diameters_.begin(), diameters_.end());
    m_min_ = M_PI * 0.25 * d_small * d_small;
    cur_.attempt = {p.compaction_friction, first_rate(), p.seed ^ 0x5eed5eed5eedULL, p.relaxation};
}

std::vector<std::byte> Generation::save() const {
    StateWriter w;
    w.put(kStateMagic);
    w.put(kStateVersion);
    w.put_bytes(parameter_bytes(p_));
    w.put(cur_.attempt_number);
    w.put(cur_.loose_attempts);
    w.put(cur_.lo);
    w.put(cur_.hi);
    w.put(cur_.attempt.friction);
    w.put(cur_.attempt.rate);
    w.put(cur_.attempt.placement_seed);
    w.put(static_cast<std::uint32_t>(cur_.attempt.relaxation));
    w.put(cur_.spent);
    w.put(static_cast<std::uint32_t>(cur_.stage));
    w.put(cur_.calibration_round);
    dem::ContactLaw::for_each_field(cur_.law, [&w](const auto& field) {
        if constexpr (std::is_same_v<std::remove_cvref_t<decltype(field)>, bool>)
            w.put(static_cast<std::uint8_t>(field));
        else
            w.put(field);
    });
    w.put(cur_.stage_start);
    w.put(static_cast<std::uint8_t>(fire_.has_value()));
    if (fire_) {
        const FireScope::State f = fire_->state();
        for (double v : {f.dt0, f.dt_max, f.dt_min, f.damping0, f.dt, f.alpha}) w.put(v);
        w.put(f.positive_steps);
    }
    w.put_bytes(sim_->save_state());
    return w.take();
}

void Generation::resume(std::span<const std::byte> state) {
    StateReader r(state);
    if (r.get<std::uint64_t>() != kStateMagic || r.get<std::uint32_t>() != kStateVersion)
        throw StaleGenerationState("not a generation state of this version");
    const auto params = r.get_bytes();
    const auto mine = parameter_bytes(p_);
    if (!std::equal(params.begin(), params.end(), mine.begin(), mine.end()))
        throw StaleGenerationState("the generation state belongs to other parameters");
    Cursor c;
    c.attempt_number = r.get<std::int32_t>();
    c.loose_attempts = r.get<std::int32_t>();
    c.lo = r.get<double>();
    c.hi = r.get<double>();
    c.attempt.friction = r.get<double>();
    c.attempt.rate = r.get<double>();
    c.attempt.placement_seed = r.get<std::uint64_t>();
    const auto relaxation = r.get<std::uint32_t>();
    c.spent = r.get<std::int64_t>();
    const auto stage = r.get<std::uint32_t>();
    c.calibration_round = r.get<std::int32_t>();
    dem::ContactLaw::for_each_field(c.law, [&r](auto& field) {
        if constexpr (std::is_same_v<std::remove_cvref_t<decltype(field)>, bool>)
            field = r.get<std::uint8_t>() != 0;
        else
            field = r.get<double>();
    });
    c.stage_start = r.get<std::int64_t>();
    std::optional<FireScope::State> fire;
    if (r.get<std::uint8_t>() != 0) {
        FireScope::State f;
        for (double* v : {&f.dt0, &f.dt_max, &f.dt_min, &f.damping0, &f.dt, &f.alpha})
            *v = r.get<double>();
        f.positive_steps = r.get<std::int32_t>();
        fire = f;
    }
    const auto dem_state = r.get_bytes();
    if (!r.done() || relaxation > static_cast<std::uint32_t>(Relaxation::fire) ||
        stage > static_cast<std::uint32_t>(Stage::friction) || c.attempt_number < 1 ||
        c.attempt_number > kMaxAttempts || c.loose_attempts < 0 ||
        c.loose_attempts >= c.attempt_number || c.calibration_round < 0 || c.calibration_round > 5)
        throw StaleGenerationState("generation state corrupt");
    c.attempt.relaxation = static_cast<Relaxation>(relaxation);
    c.stage = static_cast<Stage>(stage);
    // Only the FIRE stages' loops run with a FIRE in progress.
    if (fire.has_value() !=
        (c.attempt.relaxation == Relaxation::fire && c.stage != Stage::friction))
        throw StaleGenerationState("generation state corrupt: FIRE state");
    try {
        sim_.emplace(dem::Simulation::restore_state(dem_state, p_.threads));
    } catch (const std::exception& e) {
        throw StaleGenerationState(std::string("generation state: ") + e.what());
    }
    if (static_cast<std::int64_t>(sim_->size()) != p_.particles) {
        sim_.reset();
        throw StaleGenerationState("generation state corrupt: particle count");
    }
    cur_ = c;
    fire_resume_ = fire;
    resumed_mid_round_ = c.stage == Stage::stiffening || c.stage == Stage::calibration;
    steps_before_ = total_steps();
}

void Generation::pause(const std::string& stage) {
    if (!checkpoint_) {
        if (progress_) progress_(stage, sim_->steps());
        return;
    }
    GenerationPause at{total_steps() - steps_before_, false, [this] { return save(); }};
    try {
        if (progress_) progress_(stage, sim_->steps());
    } catch (...) {
        // The caller stops the generation: its last chance to keep the work. Its own failure
        // must not replace the stop (a cancel must stay a cancel).
        at.stopping = true;
        try {
            checkpoint_(at);
        } catch (...) {
        }
        throw;
    }
    checkpoint_(at);
}

void Generation::begin(Stage stage) {
    cur_.stage = stage;
    cur_.stage_start = sim_->steps();
}

void Generation::start_attempt() {
    double solid = 0.0;
    for (double d : diameters_) solid += M_PI * 0.25 * d * d;
    const double l1 = std::sqrt(solid / (kStartPacking * p_.aspect));
    const double l2 = p_.aspect * l1;
    Random rng(cur_.attempt.placement_seed);
    const std::vector<dem::Disk> disks = place_randomly(diameters_, l1, l2, rng);
    const double kn = std::min(kn_target_, kStiffestCompaction);
    cur_.law = {kn, kn * p_.kt_over_kn, cur_.attempt.friction, 0.0, false};
    dem::Numerics num;
    num.dt = p_.time_step_fraction * cur_.law.contact_time(m_min_);
    num.local_damping = kCompactionDamping;
    num.skin = p_.skin;
    num.threads = p_.threads;
    sim_.emplace(disks, dem::Cell(l1, l2), cur_.law, num);
    // Gas to jammed at fixed aspect, then each axis on its own servo so that the final state is
    // isotropic in stress (the aspect moves by a fraction of a percent).
    set_servo(*sim_, true, cur_.attempt.rate);
    cur_.calibration_round = 0;
    begin(Stage::compaction);
}

void Generation::compaction() {
    Relaxing relaxing(*this);
    while (std::abs(sim_->contact_stress().pressure() - 1.0) > 0.02) {
        sim_->run(kCheckInterval);
        if (sim_->steps() > p_.max_steps)
            throw std::runtime_error("assembly: compaction did not reach p0 within max_steps");
        pause("compaction");
    }
}

// Relaxes the current stage from its start to equilibrium.
void Generation::settle(const std::string& stage) {
    Relaxing relaxing(*this);
    relax(
        *sim_, p_.max_unbalanced, p_.max_steps, cur_.stage_start, stage, [&] { pause(stage); },
        progress_);
}

// Rebuilds the simulation with the attempt's law, keeping positions and cell (the time step
// follows the stiffness), and equilibrates it again under the stress servo.
void Generation::restiffen(const std::string& stage) {
    dem::Numerics n2 = sim_->numerics();
    n2.dt = p_.time_step_fraction * cur_.law.contact_time(m_min_);
    std::vector<dem::Disk> now(sim_->size());
    for (std::size_t i = 0; i < sim_->size(); ++i) {
        const dem::Vec2 x = sim_->position(i);
        now[sim_->ids()[i]] = {x.x, x.y, sim_->radius(i)};
    }
    const dem::Cell cell(sim_->cell().l1(), sim_->cell().l2(), sim_->cell().shear());
    cur_.spent += sim_->steps();
    sim_.emplace(now, cell, cur_.law, n2);
    set_servo(*sim_, false, servo_rate());
    cur_.stage_start = 0;
    settle(stage);
}

void Generation::stiffening() {
    if (std::exchange(resumed_mid_round_, false)) settle("stiffening");
    while (cur_.law.kn < kn_target_) {
        cur_.law.kn = std::min(kn_target_, cur_.law.kn * kStiffeningFactor);
        cur_.law.kt = cur_.law.kn * p_.kt_over_kn;
        restiffen("stiffening");
    }
}

void Generation::calibration() {
    if (p_.kn_over_p0 > 0.0) return;
    if (std::exchange(resumed_mid_round_, false)) {
        settle("stiffness calibration");
        ++cur_.calibration_round;
    }
    for (; cur_.calibration_round < 6; ++cur_.calibration_round) {
        const double overlap = sim_->contact_stats().mean_overlap;
        if (std::abs(overlap / p_.indentation - 1.0) < 0.02) break;
        cur_.law.kn *= overlap / p_.indentation;
        cur_.law.kt = cur_.law.kn * p_.kt_over_kn;
        restiffen("stiffness calibration");
    }
}

// One attempt, from where the cursor is: leaves sim_ at rest with the test friction.
void Generation::compact() {
    if (!sim_) start_attempt();
    if (cur_.stage == Stage::compaction) {
        compaction();
        set_servo(*sim_, false, servo_rate());
        begin(Stage::compaction_equilibrium);
    }
    if (cur_.stage == Stage::compaction_equilibrium) {
        settle("compaction equilibrium");
        begin(Stage::stiffening);
    }
    if (cur_.stage == Stage::stiffening) {
        stiffening();
        cur_.calibration_round = 0;
        begin(Stage::calibration);
    }
    if (cur_.stage == Stage::calibration) {
        calibration();
        // Test friction, then equilibrium again; quasi-static damping from here on.
        cur_.law.friction = p_.friction;
        sim_->set_contact_law(cur_.law);
        sim_->set_local_damping(kCompactionDamping);
        begin(Stage::friction);
    }
    relax(
        *sim_, p_.max_unbalanced, p_.max_steps, cur_.stage_start, "friction",
        [&] { pause("friction"); }, progress_);
    sim_->zero_velocities();
    sim_->set_reference();
    cur_.spent += sim_->steps();
}

// Too dense: bisect the compaction friction upwards. Too loose even without friction: small
// assemblies scatter by +-0.005 in e from placement to placement, so try another placement
// compacted more slowly (with FIRE: by local damping). Every attempt is derived from the seed:
// the result is deterministic.
void Generation::next_attempt(double e) {
    Attempt& a = cur_.attempt;
    if (e < p_.target_void_ratio) {
        cur_.lo = a.friction;
        a.friction = 0.5 * (cur_.lo + cur_.hi);
    } else if (a.friction > cur_.lo) {
        cur_.hi = a.friction;
        a.friction = 0.5 * (cur_.lo + cur_.hi);
    } else {
        a.placement_seed = a.placement_seed * 6364136223846793005ULL + 1442695040888963407ULL;
        if (a.relaxation == Relaxation::fire) {
            // FIRE stops at the nearest rest state; the slow creep of local damping packs
            // denser (400 disks, seeds 1-8: e 0.1759 +- 0.0022 against 0.1736 +- 0.0035),
            // and a slower FIRE compaction hardly does. So a packing too loose for the target
            // is placed again and relaxed by FIRE (every loose attempt so far was FIRE's), and
            // made the slow way only after kFirePlacements of them.
            if (cur_.loose_attempts >= kFirePlacements) {
                a.relaxation = Relaxation::local_damping;
                a.rate = kDampedCompactionRate;
            }
        } else {
            a.rate = std::max(0.5 * a.rate, slowest_rate());
        }
        ++cur_.loose_attempts;
    }
    ++cur_.attempt_number;
    sim_.reset();
    cur_.stage = Stage::compaction;
}

Assembly Generation::run() {
    for (;;) {
        compact();
        const double e = void_ratio(*sim_);
        if (e >= p_.target_void_ratio - p_.void_ratio_tolerance &&
            e <= accepted_upper_void_ratio(p_, cur_.loose_attempts)) {
            AssemblyStats st = measure(*sim_);
            st.compaction_friction = cur_.attempt.friction;
            st.steps = cur_.spent;
            return {std::move(*sim_), st, cur_.spent - steps_before_};
        }
        if (cur_.attempt_number == kMaxAttempts)
            throw std::runtime_error(
                "assembly: void ratio " + std::to_string(e) + " misses target_void_ratio " +
                std::to_string(p_.target_void_ratio) + " (accepted " +
                std::to_string(p_.target_void_ratio - p_.void_ratio_tolerance) + " to " +
                std::to_string(accepted_upper_void_ratio(p_, cur_.loose_attempts)) + ") after " +
                std::to_string(kMaxAttempts) +
                " compactions (frictionless random packings of these sizes reach e ~ 0.17-0.18)");
        next_attempt(e);
    }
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

bool at_rest(const dem::Simulation& sim, double max_unbalanced) {
    const dem::CellControl& c = sim.control();
    const dem::Stress& s = sim.contact_stress();
    auto near = [](dem::AxisMode m, double v, double t) {
        return m != dem::AxisMode::stress || std::abs(v - t) < 1e-3;
    };
    return near(c.mode11, s.s11, c.target11) && near(c.mode22, s.s22, c.target22) &&
           near(c.shear_mode, s.s21, c.target21) && sim.unbalanced_force_ratio() < max_unbalanced;
}

std::int64_t equilibrate(dem::Simulation& sim, double max_unbalanced, std::int64_t max_steps,
                         const GenerateProgress& progress, const std::string& stage) {
    const std::int64_t start = sim.steps();
    relax(
        sim, max_unbalanced, max_steps, start, stage,
        [&] {
            if (progress) progress(stage, sim.steps());
        },
        progress);
    return sim.steps() - start;
}

Assembly generate(const GenerateParams& p, const GenerateProgress& progress,
                  const GenerationCheckpoint& checkpoint, std::span<const std::byte> resume_from) {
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
    Generation g(p, progress, checkpoint);
    if (!resume_from.empty()) g.resume(resume_from);
    return g.run();
}

}  // namespace demlab::assembly
