#include "dem/simulation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "dem/floor_int.hpp"
#include "dem/pair_kernel.hpp"
#include "dem/thread_team.hpp"

namespace demlab::dem {

namespace {
double clamp_abs(double v, double cap) { return std::max(-cap, std::min(cap, v)); }
}  // namespace

Simulation::Simulation(std::span<const Disk> disks, const Cell& cell, const ContactLaw& law,
                       const Numerics& numerics, double density)
    : cell_(cell), law_(law), numerics_(numerics), density_(density) {
    validate_and_init(disks, density);
    rebuild_neighbours();
}

Simulation::~Simulation() = default;
Simulation::Simulation(Simulation&&) noexcept = default;
Simulation& Simulation::operator=(Simulation&&) noexcept = default;

double Simulation::contact_time() const {
    double m_min = std::numeric_limits<double>::max();
    for (double m : mass_) m_min = std::min(m_min, m);
    return law_.contact_time(m_min);
}

void Simulation::validate_and_init(std::span<const Disk> disks, double density) {
    auto fail = [](const std::string& what) { throw std::invalid_argument(what); };
    if (disks.size() < 2) fail("particles: need at least 2 disks");
    kernel::selected_kernels();  // a bad DEMLAB_ISA fails here, before any step
    if (disks.size() > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max() / 4))
        fail("particles: too many disks");
    if (!(cell_.l1() > 0.0) || !(cell_.l2() > 0.0)) fail("cell: l1 and l2 must be > 0");
    if (!(density > 0.0)) fail("density must be > 0");
    if (!(law_.kn > 0.0) || !(law_.kt > 0.0)) fail("material: kn and kt must be > 0");
    if (!(law_.friction >= 0.0)) fail("material.friction must be >= 0");
    if (!(law_.normal_damping >= 0.0) || (!law_.lammps_conventions && law_.normal_damping > 1.0))
        fail("numerics.viscous_damping must be in [0, 1] (fraction of critical)");
    if (!(numerics_.local_damping >= 0.0 && numerics_.local_damping < 1.0))
        fail("numerics.local_damping must be in [0, 1)");
    if (!(numerics_.skin > 0.0)) fail("numerics.skin must be > 0");
    if (numerics_.threads < 1 || numerics_.threads > 256)
        fail("numerics.threads must be in 1..256");

    const std::size_t n = disks.size();
    kin_.resize(n);
    mass_.resize(n);
    id_.resize(n);
    theta_.assign(n, 0.0);
    imx_.assign(n, 0);
    imy_.assign(n, 0);
    double m_min = std::numeric_limits<double>::max();
    r_max_ = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        const Disk& d = disks[i];
        if (!(d.r > 0.0) || !std::isfinite(d.x) || !std::isfinite(d.y))
            fail("particles[" + std::to_string(i) + "]: radius must be > 0 and position finite");
        const double m = density * M_PI * d.r * d.r;
        const Vec2 s = cell_.to_reduced(d.x, d.y);
        kin_[i] = {s.x, s.y, 0.0, 0.0, 0.0, d.r, 1.0 / m, 2.0 / (m * d.r * d.r)};
        mass_[i] = m;
        id_[i] = static_cast<std::int32_t>(i);
        m_min = std::min(m_min, m);
        r_max_ = std::max(r_max_, d.r);
    }
    const double dt_crit = law_.critical_time_step(m_min);
    if (!(numerics_.dt > 0.0) || numerics_.dt >= dt_crit)
        fail("numerics.dt = " + std::to_string(numerics_.dt) + " is not in (0, critical step " +
             std::to_string(dt_crit) +
             ") of the stiffest, lightest contact: lower time_step_fraction");
    max_cutoff_ = 2.0 * r_max_ + numerics_.skin;
    fx_.assign(n, 0.0);
    fy_.assign(n, 0.0);
    tq_.assign(n, 0.0);
    set_reference();
    team_ = std::make_unique<ThreadTeam>(numerics_.threads);
}

void Simulation::set_contact_law(const ContactLaw& law) {
    double m_min = std::numeric_limits<double>::max();
    for (double m : mass_) m_min = std::min(m_min, m);
    if (numerics_.dt >= law.critical_time_step(m_min))
        throw std::invalid_argument("material: new stiffness makes the time step unstable");
    law_ = law;
}

void Simulation::set_time_step(double dt) {
    double m_min = std::numeric_limits<double>::max();
    for (double m : mass_) m_min = std::min(m_min, m);
    const double crit = law_.critical_time_step(m_min);
    if (!(dt > 0.0) || dt >= crit)
        throw std::invalid_argument("numerics: time step " + std::to_string(dt) +
                                    " is not below the critical step " + std::to_string(crit) +
                                    ": lower time_step_fraction");
    numerics_.dt = dt;
}

void Simulation::enable_body_forces() {
    if (bx_.empty()) {
        bx_.assign(size(), 0.0);
        by_.assign(size(), 0.0);
        touching_.assign(size(), 1.0);  // until the first integrated step says otherwise
    }
}

Vec2 Simulation::position(std::size_t i) const {
    const double sx = kin_[i].sx - std::floor(kin_[i].sx);
    const double sy = kin_[i].sy - std::floor(kin_[i].sy);
    return cell_.to_real(sx, sy);
}

double Simulation::height_fraction(std::size_t i) const {
    return kin_[i].sy - std::floor(kin_[i].sy);
}

Vec2 Simulation::unwrapped_position(std::size_t i) const {
    return cell_.to_real(kin_[i].sx + imx_[i], kin_[i].sy + imy_[i]);
}

void Simulation::set_reference() {
    const std::size_t n = size();
    refx_.resize(n);
    refy_.resize(n);
    ref_theta_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
        const Vec2 u = unwrapped_position(i);
        refx_[i] = u.x;
        refy_[i] = u.y;
        ref_theta_[i] = theta_[i];
    }
    ref_cell_ = cell_;
}

Vec2 Simulation::fluctuation_displacement(std::size_t i) const {
    const Cell& r = ref_cell_;
    const double f11 = cell_.l1() / r.l1();
    const double f22 = cell_.l2() / r.l2();
    const double f12 = (cell_.shear() * cell_.l2() - f11 * r.shear() * r.l2()) / r.l2();
    const Vec2 u = unwrapped_position(i);
    return {u.x - (f11 * refx_[i] + f12 * refy_[i]), u.y - f22 * refy_[i]};
}

std::pair<double, double> Simulation::affine_x1_map() const {
    const Cell& r = ref_cell_;
    const double f11 = cell_.l1() / r.l1();
    return {f11, (cell_.shear() * cell_.l2() - f11 * r.shear() * r.l2()) / r.l2()};
}

void Simulation::horizontal_fluctuations(std::span<double> s2, std::span<double> u1,
                                         std::span<double> v1) const {
    if (s2.size() != size() || u1.size() != size() || v1.size() != size())
        throw std::invalid_argument("horizontal_fluctuations: spans must have size() elements");
    // The same expressions as height_fraction, unwrapped_position and fluctuation_displacement,
    // with the cell's constants hoisted (the results are the same to the bit).
    const auto [f11, f12] = affine_x1_map();
    const double l1 = cell_.l1(), off = cell_.offset();
    for (std::size_t i = 0; i < size(); ++i) {
        const Kinematics& p = kin_[i];
        s2[i] = p.sy - floor_int(p.sy);  // sy is within a skin of [0, 1)
        const double ux = l1 * (p.sx + imx_[i]) + off * (p.sy + imy_[i]);
        u1[i] = ux - (f11 * refx_[i] + f12 * refy_[i]);
        v1[i] = p.vx;
    }
}

kernel::NodeRange Simulation::hat_node_sums(std::size_t block, int nodes,
                                            std::span<std::int32_t> node, std::span<double> weight,
                                            std::span<kernel::NodeSums> sums,
                                            bool with_forces) const {
    if (node.size() != size() || weight.size() != size() || nodes < 1 ||
        sums.size() != static_cast<std::size_t>(nodes))
        throw std::invalid_argument(
            "hat_node_sums: node and weight need size() elements, sums `nodes` >= 1");
    const auto [first, last] = particle_block(block);
    const std::size_t n = last - first;
    thread_local std::vector<double> u, v;  // per-thread scratch: stays in cache for pass two
    u.resize(n);
    v.resize(n);
    const auto [f11, f12] = affine_x1_map();  // as in horizontal_fluctuations
    const bool flags = !touching_.empty();
    const kernel::HatBatch batch{n,
                                 nodes,
                                 reinterpret_cast<const double*>(kin_.data() + first),
                                 imx_.data() + first,
                                 imy_.data() + first,
                                 refx_.data() + first,
                                 refy_.data() + first,
                                 mass_.data() + first,
                                 flags ? touching_.data() + first : nullptr,
                                 cell_.l1(),
                                 cell_.offset(),
                                 f11,
                                 f12,
                                 with_forces ? fx_.data() + first : nullptr,
                                 u.data(),
                                 v.data(),
                                 node.data() + first,
                                 weight.data() + first,
                                 sums.data()};
    return kernel::selected_kernels().hat_sums[flags ? 1 : 0][with_forces ? 1 : 0](batch);
}

Vec2 Simulation::displacement(std::size_t i) const {
    const Vec2 u = unwrapped_position(i);
    return {u.x - refx_[i], u.y - refy_[i]};
}

void Simulation::zero_velocities() {
    for (auto& k : kin_) k.vx = k.vy = k.w = 0.0;
}

std::size_t Simulation::blocks() const { return (size() + kBlock - 1) / kBlock; }

void Simulation::for_each_particle_block(const std::function<void(std::size_t)>& work) const {
    const int threads = team_->size();  // one thread: run() calls the task on this one
    team_->run([&](int t) {
        const auto [b0, b1] = thread_blocks(t, threads);
        for (std::size_t b = b0; b < b1; ++b) work(b);
    });
}

std::size_t Simulation::block_begin(std::size_t b) const {
    const std::size_t nb = blocks();
    if (b >= nb) return size();
    // Equal shares, each start rounded down to a multiple of 8 (so at most kBlock + 8 particles).
    // With 10,020 disks, plain 256-particle blocks left 36 in the last and put 5,120 particles
    // against 4,900 on two threads: one idled 4 % of every step.
    return (b * size() / nb) & ~std::size_t{7};
}

std::pair<std::size_t, std::size_t> Simulation::thread_blocks(int t, int threads) const {
    const std::size_t nb = blocks();
    return {nb * static_cast<std::size_t>(t) / static_cast<std::size_t>(threads),
            nb * static_cast<std::size_t>(t + 1) / static_cast<std::size_t>(threads)};
}

void Simulation::update_cell_rates(double& r11, double& r22, double& shear_rate) const {
    const CellControl& c = control_;
    const double dt = numerics_.dt;
    auto servo = [&](double target, double measured, double stiffness) {
        const double error = target - measured;  // > 0: too compressed -> expand
        if (stiffness <= 0.0) return error > 0.0 ? c.max_rate : -c.max_rate;
        return clamp_abs(c.gain * error / (stiffness * dt), c.max_rate);
    };
    const BlockSums& k = totals_;
    // Shear: a servo on sigma21 moves A (sigma21 rises with A), used to prepare a state with no
    // residual shear stress.
    shear_rate = c.shear_mode == AxisMode::stress ? servo(c.target21, stress_.s21, k.k21)
                 : c.shear_mode == AxisMode::rate ? c.shear_rate
                                                  : 0.0;
    if (c.isotropic) {
        const double rate =
            servo(0.5 * (c.target11 + c.target22), 0.5 * (stress_.s11 + stress_.s22), k.kiso);
        r11 = r22 = rate;
        return;
    }
    r11 = c.mode11 == AxisMode::stress ? servo(c.target11, stress_.s11, k.k11)
          : c.mode11 == AxisMode::rate ? c.rate11
                                       : 0.0;
    r22 = c.mode22 == AxisMode::stress ? servo(c.target22, stress_.s22, k.k22)
          : c.mode22 == AxisMode::rate ? c.rate22
                                       : 0.0;
}

void Simulation::run(std::int64_t n, bool keep_pair_data) {
    const std::size_t nb = blocks();
    const int threads = team_->size();
    // A cap or gain outside its range would not fail loudly: clamp_abs with a negative cap pins
    // the servo at full expansion.
    if (!(control_.max_rate > 0.0))
        throw std::invalid_argument(
            "CellControl.max_rate must be > 0 (it is |servo strain rate|'s cap)");
    if (!(control_.gain > 0.0 && control_.gain <= 1.0))
        throw std::invalid_argument("CellControl.gain must be in (0, 1]");
    // One thread scatters reactions directly (no per-pair buffer to gather); several threads
    // gather them afterwards in the same order, so the bits do not depend on the thread count.
    const bool scatter = threads == 1;
    for (std::int64_t s = 0; s < n; ++s) {
        // Rebuilds happen at the start of a step, so that between steps the neighbour list and the
        // per-pair force buffer describe the last force evaluation (contact diagnostics use them).
        if (rebuild_pending_) {
            const auto t0 = std::chrono::steady_clock::now();  // rare: a few per thousand steps
            rebuild_neighbours();
            rebuild_seconds_ +=
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        }
        // The diagnostics (contact forces, sliding) describe the last step of this call.
        const bool record = keep_pair_data && s + 1 == n;
        if (scatter) {
            std::fill(fx_.begin(), fx_.end(), 0.0);
            std::fill(fy_.begin(), fy_.end(), 0.0);
            std::fill(tq_.begin(), tq_.end(), 0.0);
            for (std::size_t b = 0; b < nb; ++b) pair_pass(b, true, record);
        } else {
            team_->run([&](int t) {
                // A thread's rows add onto its own particles and its slots only, so it zeroes
                // just those.
                const auto [b0, b1] = thread_blocks(t, threads);
                for (auto* f : {&fx_, &fy_, &tq_}) {
                    std::fill(f->begin() + block_begin(b0), f->begin() + block_begin(b1), 0.0);
                    std::fill(f->begin() + gathered_slots_[t], f->begin() + gathered_slots_[t + 1],
                              0.0);
                }
                for (std::size_t b = b0; b < b1; ++b) pair_pass(b, false, record);
            });
        }

        // Reduce block sums in block order (thread-count independent).
        BlockSums tot{};
        for (std::size_t b = 0; b < nb; ++b) {
            const BlockSums& x = block_sums_[b];
            tot.s11 += x.s11;
            tot.s12 += x.s12;
            tot.s21 += x.s21;
            tot.s22 += x.s22;
            tot.k11 += x.k11;
            tot.k22 += x.k22;
            tot.k21 += x.k21;
            tot.kiso += x.kiso;
        }
        const double inv_area = 1.0 / cell_.area();
        stress_ = {tot.s11 * inv_area, tot.s12 * inv_area, tot.s21 * inv_area, tot.s22 * inv_area};
        tot.k11 *= inv_area;
        tot.k22 *= inv_area;
        tot.k21 *= inv_area;
        tot.kiso *= 0.5 * inv_area;
        totals_ = tot;

        double r11 = 0.0, r22 = 0.0, rs = 0.0;
        update_cell_rates(r11, r22, rs);
        const VelocityGradient lnext = cell_.velocity_gradient(r11, r22, rs);
        // The hook sees every particle's whole contact force of this step (the body-force
        // controller cancels the nodes' mean force): with threads, the particles whose reactions
        // sit in other threads' slots are gathered first. Without a hook the gather stays fused
        // with the integration (one pass over the block); the sums are the same either way.
        bool gather = !scatter;
        if (hook_) {
            if (gather) for_each_particle_block([&](std::size_t b) { gather_forces(b); });
            gather = false;
            hook_(*this);
        }
        const double dt = numerics_.dt;  // read after the hook, which may change it (FIRE)
        cell_.advance(r11, r22, rs, dt);
        const double l1n = cell_.l1(), l2n = cell_.l2(), offn = cell_.offset();
        for_each_particle_block([&](std::size_t b) { particle_pass(b, l1n, l2n, offn, gather); });
        double md2 = 0.0, sd2 = 0.0;
        for (std::size_t b = 0; b < nb; ++b) {
            const double t = block_sums_[b].max_disp2, u = block_second_disp2_[b];
            if (t > md2) {
                sd2 = std::max(md2, u);
                md2 = t;
            } else {
                sd2 = std::max(sd2, t);
            }
        }
        step_max_disp2_ = md2;
        step_second_disp2_ = sd2;
        lgrad_ = lnext;
        ++steps_;
        time_ += dt;
        rebuild_pending_ = needs_rebuild();
    }
}

void Simulation::gather_forces(std::size_t block) {
    const std::size_t i0 = block_begin(block);
    const std::size_t i1 = block_begin(block + 1);
    double* __restrict fxa = fx_.data();
    double* __restrict fya = fy_.data();
    double* __restrict tqa = tq_.data();
    {
        const std::int32_t* __restrict pstart = partner_start_.data();
        const std::int32_t* __restrict psplit = partner_split_.data();
        const std::int32_t* __restrict ppair = partner_pair_.data();
        const std::int32_t* __restrict target = pair_target_.data();
        // Only the few gathered particles (the others were summed in place by the force loop);
        // a test per particle instead cost a tenth of this pass.
        const auto first =
            std::lower_bound(gathered_.begin(), gathered_.end(), static_cast<std::int32_t>(i0));
        const auto last = std::lower_bound(first, gathered_.end(), static_cast<std::int32_t>(i1));
        for (auto it = first; it != last; ++it) {
            const auto i = static_cast<std::size_t>(*it);
            // The one-thread scatter's order: reactions from earlier rows, own row, later rows.
            double fx = 0.0, fy = 0.0, t = 0.0;
            auto add = [&](std::int32_t q0, std::int32_t q1) {
                for (std::int32_t q = q0; q < q1; ++q) {
                    const std::int32_t slot = target[ppair[q]];
                    fx += fxa[slot];
                    fy += fya[slot];
                    t += tqa[slot];
                }
            };
            add(pstart[i], psplit[i]);
            fx += fxa[i];
            fy += fya[i];
            t += tqa[i];
            add(psplit[i], pstart[i + 1]);
            fxa[i] = fx;
            fya[i] = fy;
            tqa[i] = t;
        }
    }
}

void Simulation::particle_pass(std::size_t block, double l1n, double l2n, double offn,
                               bool gather) {
    if (gather) gather_forces(block);
    const std::size_t i0 = block_begin(block);
    const std::size_t i1 = block_begin(block + 1);
    double* __restrict fxa = fx_.data();
    double* __restrict fya = fy_.data();
    double* __restrict tqa = tq_.data();
    // The kernel sees each record as kKinStride doubles in this order.
    static_assert(std::is_standard_layout_v<Kinematics> &&
                  sizeof(Kinematics) == kernel::kKinStride * sizeof(double));
    static_assert(offsetof(Kinematics, vx) == 2 * sizeof(double) &&
                  offsetof(Kinematics, w) == 4 * sizeof(double) &&
                  offsetof(Kinematics, inv_m) == 6 * sizeof(double) &&
                  offsetof(Kinematics, inv_i) == 7 * sizeof(double));
    thread_local std::vector<double> disp2;
    disp2.resize(i1 - i0);
    const bool body = !bx_.empty();
    const kernel::StepConstants c{numerics_.dt, numerics_.local_damping, l1n, l2n, offn};
    const kernel::ParticleBatch batch{i1 - i0,
                                      reinterpret_cast<double*>(kin_.data() + i0),
                                      fxa + i0,
                                      fya + i0,
                                      tqa + i0,
                                      body ? bx_.data() + i0 : nullptr,
                                      body ? by_.data() + i0 : nullptr,
                                      body ? touching_.data() + i0 : nullptr,
                                      theta_.data() + i0,
                                      s0x_.data() + i0,
                                      s0y_.data() + i0,
                                      disp2.data()};
    const auto integrate =
        kernel::selected_kernels().integrate[numerics_.local_damping > 0.0 ? 1 : 0][body ? 1 : 0];
    const kernel::DisplacementPeaks peaks = integrate(c, batch);
    block_sums_[block].max_disp2 = peaks.largest;
    block_second_disp2_[block] = peaks.second;
}

bool Simulation::needs_rebuild() const {
    if (cell_.needs_reduction()) return true;
    const Cell& c0 = cell_at_rebuild_;
    // Frobenius norm of (h h0^-1 - I): bounds the affine change of any listed pair vector.
    const double a = cell_.l1() / c0.l1() - 1.0;
    const double b = (cell_.offset() - cell_.l1() * c0.offset() / c0.l1()) / c0.l2();
    const double d = cell_.l2() / c0.l2() - 1.0;
    const double strain = std::sqrt(a * a + b * b + d * d);
    return std::sqrt(step_max_disp2_) + std::sqrt(step_second_disp2_) + strain * max_cutoff_ >=
           numerics_.skin;
}

Vec2 Simulation::net_force(std::size_t i) const { return {fx_[i], fy_[i]}; }

}  // namespace demlab::dem
