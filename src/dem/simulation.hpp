#pragma once
// dem::Simulation: frictional disks in a stress-controlled, sheared periodic cell.
//
// Integration is leap-frog (velocities at half steps), so the relative displacement of two contact
// points between steps n-1 and n is exactly v(n-1/2) dt: the tangential spring is incremented with
// that, which keeps it consistent with the trajectory. Velocities are fluctuations about the cell's
// affine field (the field itself comes from the cell change, see cell.hpp); local damping acts on
// the net force of each particle relative to that field.
//
// Determinism: the force loop runs over fixed blocks of particles; each block owns the rows of a
// half neighbour list (pairs stored once) and accumulates its own rows' forces in registers. The
// partner's share is added straight onto the partner when the partner's forces all come from rows
// of the same thread (the one-thread order); otherwise it goes to a slot of the pair's own that a
// second pass gathers in that same order. Block sums (stress) are added in block order. Results are
// therefore bitwise independent of the thread count.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <stdexcept>
#include <utility>
#include <vector>

#include "dem/cell.hpp"
#include "dem/contact_law.hpp"
#include "dem/pair_kernel.hpp"

namespace demlab::dem {

class ThreadTeam;

/// The cell became narrower than twice the largest pair cut-off (at its current shear offset):
/// periodic images would interact. Its own type so that callers can name the cause (too few
/// particles for their sizes) instead of filing it with the other invalid arguments.
class CellTooSmall : public std::invalid_argument {
  public:
    using std::invalid_argument::invalid_argument;
};

/// Initial description of one disk, real coordinates in D50.
struct Disk {
    double x = 0.0;
    double y = 0.0;
    double r = 0.5;
};

/// Symmetric and antisymmetric parts are both kept: s21 = (1/A) sum d2 f1 is the traction on
/// horizontal planes (what the paper calls sigma21), s12 = (1/A) sum d1 f2. Tension positive.
struct Stress {
    double s11 = 0.0, s12 = 0.0, s21 = 0.0, s22 = 0.0;
    double pressure() const { return -0.5 * (s11 + s22); }
};

enum class AxisMode {
    fixed,   ///< length held
    rate,    ///< prescribed strain rate
    stress,  ///< servo on the normal stress of that axis
};

/// How the cell moves each step.
struct CellControl {
    AxisMode mode11 = AxisMode::fixed;
    AxisMode mode22 = AxisMode::stress;
    /// Servo both axes with one strain rate on the mean stress (isotropic compaction, aspect kept).
    bool isotropic = false;
    double target11 = -1.0;                ///< target sigma11 (stress mode), compression negative
    double target22 = -1.0;                ///< target sigma22 (stress mode)
    double rate11 = 0.0;                   ///< strain rate of l1 (rate mode)
    double rate22 = 0.0;                   ///< strain rate of l2 (rate mode)
    double shear_rate = 0.0;               ///< dA/dt (shear_mode rate)
    AxisMode shear_mode = AxisMode::rate;  ///< rate, or stress: servo A on sigma21 -> target21
    double target21 = 0.0;                 ///< target sigma21 (shear_mode stress)
    double gain = 0.05;      ///< fraction of the deadbeat correction applied per step, (0, 1]
    double max_rate = 1e-3;  ///< cap on |servo strain rate| (1/time)
    bool operator==(const CellControl&) const = default;
};

struct Numerics {
    double dt = 0.0;             ///< time step (time units); must be below the critical step
    double local_damping = 0.1;  ///< Cundall local damping coefficient, 0..<1
    double skin = 0.1;           ///< Verlet skin (D50)
    int threads = 1;             ///< threads of the force loop (results do not depend on it)
    bool operator==(const Numerics&) const = default;
};

/// Diagnostics of the contact network: geometry at the current positions; forces and sliding as
/// applied in the last step.
struct ContactStats {
    std::int64_t contacts = 0;  ///< pairs in contact
    std::int64_t sliding = 0;   ///< contacts at the Coulomb limit
    double mean_overlap = 0.0;  ///< D50
    double max_overlap = 0.0;   ///< D50
    double coordination = 0.0;  ///< 2 C / N over all particles
    double coordination_no_rattlers =
        0.0;  ///< after removing particles with < 2 contacts, repeatedly
    std::int64_t rattlers = 0;
    double mean_contact_force = 0.0;
};

class Simulation {
  public:
    /// density: mass per unit area of solid (the unit of mass is rho D50^2). Throws
    /// std::invalid_argument naming the offending parameter (dt above the critical step, cell too
    /// narrow for the largest pair cut-off, non-positive radius, ...).
    Simulation(std::span<const Disk> disks, const Cell& cell, const ContactLaw& law,
               const Numerics& numerics, double density = 1.0);
    ~Simulation();
    Simulation(Simulation&&) noexcept;
    Simulation& operator=(Simulation&&) noexcept;

    /// The law's contact time on the lightest disk (ContactLaw::contact_time): the time-step unit
    /// the spec's time_step_fraction multiplies.
    double contact_time() const;
    /// Largest pair cut-off (2 r_max + skin): the cell must exceed twice it at every shear offset.
    double pair_cutoff() const { return max_cutoff_; }

    /// Advances n steps. Calls the pre-integration hook every step when one is set. The per-pair
    /// diagnostics (each pair's partner force and slide flag, read by contact_forces(),
    /// contact_stats().sliding and a checkpoint) describe the last step; with keep_pair_data
    /// false they are not refreshed, and describe the last step that kept them. Only the pairs
    /// that touch are then visited after the contact kernel: a loop that reads the diagnostics
    /// at some steps only (ExperimentRun's) keeps them on those.
    void run(std::int64_t n, bool keep_pair_data = true);
    void step(bool keep_pair_data = true) { run(1, keep_pair_data); }

    // ---- control -------------------------------------------------------------------------
    CellControl& control() { return control_; }
    const CellControl& control() const { return control_; }
    void set_contact_law(const ContactLaw& law);
    const ContactLaw& contact_law() const { return law_; }
    const Numerics& numerics() const { return numerics_; }
    void set_local_damping(double lambda) { numerics_.local_damping = lambda; }
    /// Changes the time step; throws std::invalid_argument at or above the critical step.
    void set_time_step(double dt);
    /// Body forces: allocates per-particle arrays (zero) that the hook fills each step.
    void enable_body_forces();
    bool body_forces_enabled() const { return !bx_.empty(); }
    std::span<double> body_force_x() { return bx_; }
    std::span<double> body_force_y() { return by_; }
    std::span<const double> body_force_x() const { return bx_; }
    /// With body forces: 1 for each particle that a contact pushed in the last integrated step,
    /// 0 for one that none touched (a rattler, free in its cage); 1 for all before the first step.
    std::span<const double> touching() const { return touching_; }
    /// Called every step after the contact forces and before the integration, with the state at
    /// the start of the step (positions n, velocities n-1/2). Used by the body-force controller.
    void set_pre_integration_hook(std::function<void(Simulation&)> hook) {
        hook_ = std::move(hook);
    }
    bool has_pre_integration_hook() const { return static_cast<bool>(hook_); }

    // ---- parallel work over the particles (for the hook) ---------------------------------
    /// The force loop's particle blocks, fixed by size() alone: a quantity summed within each
    /// block and then over the blocks in block order has the same bits for any thread count.
    /// Membership changes only at neighbour-list rebuilds (the spatial sort).
    std::size_t particle_blocks() const { return blocks(); }
    /// Particles [first, second) of block b.
    std::pair<std::size_t, std::size_t> particle_block(std::size_t b) const {
        return {block_begin(b), block_begin(b + 1)};
    }
    /// Runs work(b) for every block b on the force loop's threads, each thread its own stretch of
    /// blocks as in the force loop, and waits. work must touch only block b's particles and its
    /// own per-block results.
    void for_each_particle_block(const std::function<void(std::size_t)>& work) const;

    // ---- state ---------------------------------------------------------------------------
    std::size_t size() const { return kin_.size(); }
    const Cell& cell() const { return cell_; }
    std::int64_t steps() const { return steps_; }
    double time() const { return time_; }
    double dt() const { return numerics_.dt; }
    /// Particle order changes at neighbour-list rebuilds (spatial sort); ids are stable (input
    /// order).
    std::span<const std::int32_t> ids() const { return id_; }
    double radius(std::size_t i) const { return kin_[i].r; }
    double mass(std::size_t i) const { return mass_[i]; }
    /// Wrapped real position (inside the reduced cell).
    Vec2 position(std::size_t i) const;
    /// Reduced coordinate s2 in [0,1) (normalised height) of particle i, wrapped.
    double height_fraction(std::size_t i) const;
    /// Unwrapped real position (continuous across periodic images).
    Vec2 unwrapped_position(std::size_t i) const;
    /// Fluctuation velocity (relative to the affine field) at the last half step.
    Vec2 velocity(std::size_t i) const { return {kin_[i].vx, kin_[i].vy}; }
    double spin(std::size_t i) const { return kin_[i].w; }
    double rotation(std::size_t i) const { return theta_[i]; }
    /// Sets the reference state (gamma = 0): displacements and rotations are measured from here.
    void set_reference();
    Vec2 displacement(std::size_t i) const;
    /// Displacement relative to the affine map of the cell since the reference:
    /// x(t) - F X_ref with F = h(t) h_ref^-1 (shear counted in total, not reduced).
    Vec2 fluctuation_displacement(std::size_t i) const;
    /// In one pass over all particles (spans of size()): the normalised height s2 in [0,1), the x1
    /// component of fluctuation_displacement and of the fluctuation velocity. The body-force
    /// controller needs these every step; per-particle calls cost as much as the force loop.
    void horizontal_fluctuations(std::span<double> s2, std::span<double> u1,
                                 std::span<double> v1) const;
    /// The body-force controller's node sums over particle block b (kernel::HatBatch: the same u1
    /// and v1 as horizontal_fluctuations, the touching flags once body forces are enabled), with
    /// each particle's lower node and weight into node[i], weight[i] for i in the block.
    /// with_forces: also the touching particles' x1 contact forces of this step (NodeSums::mf),
    /// complete inside the pre-integration hook.
    kernel::NodeRange hat_node_sums(std::size_t block, int nodes, std::span<std::int32_t> node,
                                    std::span<double> weight, std::span<kernel::NodeSums> sums,
                                    bool with_forces = false) const;
    /// The cell when set_reference() was called (gamma = 0 of the experiment).
    const Cell& reference_cell() const { return ref_cell_; }
    double rotation_from_reference(std::size_t i) const { return theta_[i] - ref_theta_[i]; }
    /// Sets all velocities and spins to zero (used between preparation stages).
    void zero_velocities();
    /// Sets the fluctuation velocity and spin of particle i (tests, initial conditions).
    void set_velocity(std::size_t i, Vec2 v, double spin) {
        kin_[i].vx = v.x;
        kin_[i].vy = v.y;
        kin_[i].w = spin;
    }
    /// Sums over every degree of freedom (translations and spins, fluctuation velocities) of the
    /// power F.v, |F|^2 and |v|^2, with this step's contact forces and torques and the velocities
    /// at n-1/2: what FIRE steers by. Valid inside the pre-integration hook; summed in index order.
    struct PowerSums {
        double power = 0.0, force2 = 0.0, velocity2 = 0.0;
    };
    PowerSums power_sums() const;
    /// v <- keep v + toward_force F on every degree of freedom (FIRE's velocity mixing).
    void mix_velocities(double keep, double toward_force);
    /// Velocity gradient of the affine field used in the last step.
    const VelocityGradient& velocity_gradient() const { return lgrad_; }

    // ---- observables ---------------------------------------------------------------------
    /// Contact stress (Love–Weber, branch vectors) at the start of the last step.
    const Stress& contact_stress() const { return stress_; }
    /// Kinetic part -(1/A) sum m v v of the fluctuation velocities.
    Stress kinetic_stress() const;
    Stress total_stress() const;
    double kinetic_energy() const;  ///< translational + rotational, fluctuation velocities
    double elastic_energy() const;  ///< normal + tangential springs at the current positions
    /// mean |net force| / mean contact force, from the last force evaluation (body forces
    /// included).
    double unbalanced_force_ratio() const;
    ContactStats contact_stats() const;
    std::int64_t neighbour_rebuilds() const { return rebuilds_; }
    /// Wall seconds spent in neighbour-list rebuilds by this object (not state: not checkpointed).
    double neighbour_search_seconds() const { return rebuild_seconds_; }
    std::size_t neighbour_pairs() const { return pair_j_.size(); }
    /// Contact force on particle id_i from id_j as applied in the last step, for every pair that
    /// carried force: normal and tangential magnitudes (on id_i along -n and t = (-ny, nx)) and the
    /// unit normal from id_i to id_j at the current positions.
    struct ContactForce {
        std::int32_t id_i, id_j;
        double fn, ft, nx, ny;
    };
    std::vector<ContactForce> contact_forces() const;
    /// One loaded contact as applied in the last step, with geometry at the current positions:
    /// i, j are current indices, (dx, dy) = x_j - x_i (nearest image), li, lj the lever arms to
    /// the contact point along n and -n, (fx, fy) the force on i from j.
    struct ContactVisit {
        std::size_t i, j;
        double dx, dy, li, lj, fx, fy;
    };
    template <class F>
    void visit_contacts(F&& visit) const;
    /// Net force of the last step on particle i (contacts + body force, before damping).
    Vec2 net_force(std::size_t i) const;

    // ---- checkpoint ----------------------------------------------------------------------
    /// Complete state (particles, cell, controls, neighbour list with contact history): a run of
    /// 2N steps equals N steps, save, restore (in a new Simulation), N steps — to the bit.
    std::vector<std::byte> save_state() const;
    /// threads > 0 overrides the saved thread count.
    static Simulation restore_state(std::span<const std::byte> bytes, int threads = 0);

    /// Bytes of memory the simulation holds per particle (arrays and neighbour list).
    double bytes_per_particle() const;

  private:
    /// F = h h_ref^-1's first row (f11, f12): x1 of the affine image of a reference position.
    std::pair<double, double> affine_x1_map() const;
    template <class IO, class Sim>
    friend void checkpoint_fields(IO& io, Sim& s, std::uint32_t version);
    Simulation() = default;
    /// Particles per force-loop block, nominally. Blocks are the unit of thread work and of the
    /// stress sums' grouping, fixed by the particle count alone so that results do not depend on
    /// the thread count; their sizes are near-equal (block_begin) so that whole blocks split evenly
    /// between threads.
    static constexpr std::size_t kBlock = 256;
    struct Kinematics {  // the hot per-particle record, one cache line (kernel::ParticleBatch)
        double sx, sy, vx, vy, w, r, inv_m, inv_i;
    };
    struct PairTopo {
        std::int32_t j;
        std::int16_t shx, shy;  // image shift added to s_j - s_i
    };
    struct PartnerForce {
        double fx, fy, t;
    };
    struct BlockSums {
        double s11, s12, s21, s22, k11, k22, k21, kiso, max_disp2;
    };

    void validate_and_init(std::span<const Disk> disks, double density);
    /// The Verlet list, from scratch: the steps below, in this order (neighbours.cpp).
    void rebuild_neighbours();
    /// The cell-grid the pair search runs on, in reduced coordinates.
    struct SearchGrid {
        int n1 = 1, n2 = 1;
        bool brute = true;                     // too few cells for 3x3 stencils: all pairs
        std::vector<std::int32_t> cell_of;     // each particle's cell
        std::vector<std::int32_t> cell_start;  // CSR: particles of cell c, once sorted
        int cell_at(double sx, double sy) const;
    };
    void reduce_and_wrap();
    SearchGrid search_grid() const;
    /// Every per-particle array follows `order` (the particles sorted by grid cell).
    void sort_particles(const std::vector<std::int32_t>& order);
    void find_candidate_pairs(const SearchGrid& grid);
    void build_partner_lists();
    void reset_rebuild_references();
    /// `scatter`: one thread adds each pair's reaction straight onto j (fx_ etc. zeroed first);
    /// otherwise each goes to pair_target_: j itself, or for a particle in gathered_ the pair's
    /// own slot, which particle_pass gathers in the one-thread order.
    /// `record`: keep every pair's force and slide flag for the contact diagnostics.
    void pair_pass(std::size_t block, bool scatter, bool record);
    void particle_pass(std::size_t block, double l1n, double l2n, double offn, bool gather);
    /// The gather of particle_pass alone: block's particles' forces made whole.
    void gather_forces(std::size_t block);
    void index_partner_rows();
    void update_cell_rates(double& r11, double& r22, double& shear_rate) const;
    bool needs_rebuild() const;
    std::size_t blocks() const;
    /// The first particle of block b (block_begin(blocks()) == size()). Boundaries are multiples
    /// of 8 (the widest SIMD lane count); a block holds at most kBlock + 8 particles.
    std::size_t block_begin(std::size_t b) const;
    /// The blocks [first, second) that thread t of `threads` runs.
    std::pair<std::size_t, std::size_t> thread_blocks(int t, int threads) const;

    Cell cell_;
    ContactLaw law_;
    Numerics numerics_;
    CellControl control_;
    double density_ = 1.0;

    std::vector<Kinematics> kin_;
    std::vector<double> mass_;
    /// Net contact force and torque on each particle (first size() entries); with several
    /// threads, followed by one slot per pair in gathered_slots_.
    std::vector<double> fx_, fy_, tq_;
    std::vector<double> theta_;
    std::vector<std::int32_t> id_;
    std::vector<std::int32_t> imx_, imy_;  // image counters (unwrapped = h (s + im))
    std::vector<double> s0x_, s0y_;        // reduced coordinates at the last rebuild
    std::vector<double> refx_, refy_, ref_theta_;
    Cell ref_cell_;
    std::vector<double> bx_, by_;
    std::vector<double> touching_;  // with body forces only, see touching()

    // half neighbour list, CSR by row owner; partner lists transposed for the gather
    std::vector<std::int32_t> row_start_;
    std::vector<PairTopo> pair_j_;
    std::vector<double> pair_ft_;           // contact history: tangential force on the row particle
    std::vector<std::uint8_t> pair_slide_;  // 1 while at the Coulomb limit (diagnostics)
    std::vector<PartnerForce> partner_;
    std::vector<std::int32_t> partner_start_;
    std::vector<std::int32_t> partner_pair_;
    /// Per particle k: the first partner entry whose row is after k. Forces on k are summed in row
    /// order (rows before k, k's own row, rows after k), which is the order of a one-thread
    /// scatter, so that results do not depend on the thread count. Derived from the lists.
    std::vector<std::int32_t> partner_split_;
    /// Row (particle i) of each pair: lets the force loop's gather run flat over pairs, without a
    /// hard-to-predict loop exit per row. Derived from the lists, like partner_split_.
    std::vector<std::int32_t> pair_owner_;
    /// For numerics_.threads > 1, ascending: the particles onto which rows of another thread's
    /// blocks add forces, so that their sums need the gather; all others are summed in place by
    /// their own thread. Derived from the lists and the thread count's split of the blocks.
    std::vector<std::int32_t> gathered_;
    /// Per pair, for numerics_.threads > 1: the index in fx_ (fy_, tq_) that receives the
    /// reaction on j: j itself, or size() + k for the k-th pair onto a gathered particle. One
    /// unconditional store per pair, where a test of gathered_ per pair cost ~4 % of the step.
    std::vector<std::int32_t> pair_target_;
    /// Per thread t, the slots fx_[gathered_slots_[t] .. gathered_slots_[t + 1]) belong to its
    /// rows' pairs (slots follow pair order, and a thread's rows are one stretch of pairs).
    std::vector<std::size_t> gathered_slots_;

    std::vector<BlockSums> block_sums_;
    /// Per block, the second largest squared displacement since the last rebuild (the largest is
    /// in block_sums_; BlockSums is part of the checkpoint layout through totals_).
    std::vector<double> block_second_disp2_;
    BlockSums totals_{};  // stress and stiffness sums of the last force evaluation
    Stress stress_;
    VelocityGradient lgrad_;
    Cell cell_at_rebuild_;
    double max_cutoff_ = 0.0;
    double r_max_ = 0.0;
    double step_max_disp2_ = 0.0;
    double step_second_disp2_ = 0.0;
    std::int64_t steps_ = 0;
    double time_ = 0.0;
    std::int64_t rebuilds_ = 0;
    double rebuild_seconds_ = 0.0;
    bool rebuild_pending_ = false;

    std::function<void(Simulation&)> hook_;
    std::unique_ptr<ThreadTeam> team_;
};

template <class F>
void Simulation::visit_contacts(F&& visit) const {
    const double l1 = cell_.l1(), l2 = cell_.l2(), off = cell_.offset();
    for (std::size_t i = 0; i < size(); ++i) {
        for (std::int32_t p = row_start_[i]; p < row_start_[i + 1]; ++p) {
            const PartnerForce& f = partner_[p];
            if (f.fx == 0.0 && f.fy == 0.0) continue;
            const PairTopo pt = pair_j_[p];
            const double dsx = kin_[pt.j].sx - kin_[i].sx + pt.shx;
            const double dsy = kin_[pt.j].sy - kin_[i].sy + pt.shy;
            const double dx = l1 * dsx + off * dsy, dy = l2 * dsy;
            const double dist = std::sqrt(dx * dx + dy * dy);
            const double half_overlap = 0.5 * (kin_[i].r + kin_[pt.j].r - dist);
            visit(ContactVisit{i, static_cast<std::size_t>(pt.j), dx, dy, kin_[i].r - half_overlap,
                               kin_[pt.j].r - half_overlap, -f.fx, -f.fy});
        }
    }
}

}  // namespace demlab::dem
