#include "protocol/body_force_controller.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "measure/bin_average.hpp"

namespace demlab::protocol {

BodyForceController::BodyForceController(const ControllerParams& params, double t_c,
                                         double inertial_time, double l2, double strain_rate)
    : params_(params), omega_(params.omega_c / t_c) {
    if (!(params.node_spacing >= 0.25))
        throw std::invalid_argument("numerics.body_force.node_spacing must be >= 0.25");
    if (!(params.tracking_strain > 0.0))
        throw std::invalid_argument("numerics.body_force.tracking_strain must be > 0");
    if (!(params.tracking_time > 0.0) || !(inertial_time > 0.0) || !std::isfinite(inertial_time))
        throw std::invalid_argument("numerics.body_force.tracking_time must be > 0");
    if (!(strain_rate > 0.0) || !std::isfinite(strain_rate))
        throw std::invalid_argument("the body-force controller needs a positive loading rate");
    // The bound applies only where it is tighter by more than rounding: at the default rate the
    // two times are equal, and a last-bit difference must not change a run that it does not
    // concern (a sheared packing amplifies any difference).
    relax_rate_ = strain_rate / params.tracking_strain;
    const double slowest = 1.0 / (params.tracking_time * inertial_time);
    if (relax_rate_ < slowest * (1.0 - 1e-9)) relax_rate_ = slowest;
    if (params.update_interval < 1)
        throw std::invalid_argument("numerics.body_force.update_interval must be >= 1");
    const int nodes = std::max(4, static_cast<int>(std::lround(l2 / params.node_spacing)));
    integral_.assign(static_cast<std::size_t>(nodes), 0.0);
    set_profile(0, 0.0);
}

void BodyForceController::set_profile(int n, double phi) {
    n_ = n;
    phi_ = phi;
    // The nodes measure hat-weighted means: their set point is the hat mean of the target, so that
    // the field itself, not its filtered image, has the amplitude B.
    const int m = nodes();
    shape_.resize(integral_.size());
    sin_.resize(integral_.size());
    for (int j = 0; j < m; ++j) {
        const double theta = 2.0 * M_PI * n_ * ((j + 0.5) / m) - phi_;
        const double hat = measure::hat_average_factor(n_, m);
        shape_[static_cast<std::size_t>(j)] = hat * std::cos(theta);
        sin_[static_cast<std::size_t>(j)] = hat * std::sin(theta);
    }
}

void BodyForceController::accumulate(const dem::Simulation& sim, bool with_forces) const {
    const std::size_t m = integral_.size();
    const std::size_t n = sim.size();
    node_of_.resize(n);
    weight_.resize(n);
    parts_.resize(sim.particle_blocks());
    for (BlockPart& part : parts_)
        if (part.node.size() != m) part.node.assign(m, NodeSums{});
    // Each block sums its own particles in order, on the force loop's threads; the blocks' sums
    // are then added in block order. With one block (up to 256 particles) that is the serial sum.
    // The cell carries A x2: only the displacement relative to the cell's affine map counts.
    sim.for_each_particle_block([&](std::size_t b) {
        BlockPart& part = parts_[b];
        const auto [lo, hi] =
            sim.hat_node_sums(b, static_cast<int>(m), node_of_, weight_, part.node, with_forces);
        part.lo = lo;
        part.hi = hi;
    });
    sums_.assign(m, NodeSums{});
    for (BlockPart& part : parts_) {
        for (int j = part.lo; j <= part.hi; ++j) {
            NodeSums& x = part.node[static_cast<std::size_t>(j)];
            NodeSums& total = sums_[static_cast<std::size_t>(j)];
            total.m += x.m;
            total.mu += x.mu;
            total.m_touching += x.m_touching;
            total.mv += x.mv;
            total.mf += x.mf;
            x = NodeSums{};  // left zero for the next accumulation
        }
    }
    // A rigid translation of the whole periodic packing (local damping does not conserve momentum)
    // is not part of the profile and could not be corrected by forces that sum to zero: measure
    // displacements and velocities relative to their means.
    double tm = 0.0, tu = 0.0, tv = 0.0, tm_touching = 0.0;
    for (const NodeSums& x : sums_) {
        tm += x.m;
        tm_touching += x.m_touching;
        tu += x.mu;
        tv += x.mv;
    }
    mean_u_ = tu / tm;
    mean_v_ = tm_touching > 0.0 ? tv / tm_touching : 0.0;
}

double BodyForceController::node_tracking_error(const dem::Simulation& sim, double B) const {
    accumulate(sim);
    double worst = 0.0;
    for (int j = 0; j < nodes(); ++j) {
        const NodeSums& x = sums_[static_cast<std::size_t>(j)];
        if (x.m > 0.0)
            worst = std::max(
                worst, std::abs(B * shape_[static_cast<std::size_t>(j)] - (x.mu / x.m - mean_u_)));
    }
    return worst;
}

void BodyForceController::apply(dem::Simulation& sim, double B, double B_rate) {
    // Zero-order hold between updates; the step count decides, so a resumed run updates on the
    // same steps as an uninterrupted one (the held forces travel in the DEM checkpoint).
    const int every = params_.update_interval;
    if (every > 1 && sim.body_forces_enabled() && sim.steps() % every != 0) return;
    sim.enable_body_forces();
    const bool projection = params_.law == ControlLaw::projection;
    accumulate(sim, projection);
    accel_.assign(integral_.size(), 0.0);
    const double hold = sim.dt() * every;  // the time this update's forces are held
    dt_ = sim.dt();
    max_error_ = 0.0;
    if (projection)
        projection_commands(B, B_rate, hold);
    else
        pid_commands(B, B_rate, hold);
    distribute(sim);
}

void BodyForceController::integrate_modal_error(double B, double hold) {
    // The imposed mode's share of the node errors (mass-weighted least squares on cos and sin of
    // 2 pi n s - phi), integrated over time. Particles that move between nodes smooth the nodes'
    // mean profile (a per-time loss, so it grew as the loading slowed: Series III's amplitude read
    // 2.4 % short at I = 1e-5, condition 3's dgamma'' 4-9 % short at 1e-4); the integral removes
    // that lag along the mode alone. Integrated per node it also fought the nodes' own
    // particle-scale structure and heated Series II (kinetic energy 11x Series I's at 1e-5).
    if (n_ == 0) return;
    double cc = 0.0, ss = 0.0, cs = 0.0, ec = 0.0, es = 0.0;
    for (std::size_t j = 0; j < integral_.size(); ++j) {
        const NodeSums& x = sums_[j];
        if (x.m <= 0.0) continue;
        const double e = B * shape_[j] - (x.mu / x.m - mean_u_);
        cc += x.m * shape_[j] * shape_[j], ss += x.m * sin_[j] * sin_[j];
        cs += x.m * shape_[j] * sin_[j];
        ec += x.m * e * shape_[j], es += x.m * e * sin_[j];
    }
    const double det = cc * ss - cs * cs;
    if (!(det > 0.0)) return;
    modal_[0] += hold * (ec * ss - es * cs) / det;
    modal_[1] += hold * (es * cc - ec * cs) / det;
}

void BodyForceController::projection_commands(double B, double B_rate, double hold) {
    integrate_modal_error(B, hold);
    // Per node: the velocity W the node should have, the target's rate plus the displacement
    // error relaxed over tracking_strain (and the modal integral). The command cancels the
    // node's mean contact force and moves the node over the hold of k steps as far as W would:
    // constant acceleration 2 (W - v) / ((k + 1) dt) (aiming at W by the end of the hold, the
    // nodes lagged by half the deviation each update: condition 3's dgamma'' read 12 % short).
    // The velocity then overshoots W by (k - 1) / (k + 1) of the deviation, which the next update
    // takes back. The hat weights' lumped mass stands for their consistent mass matrix: smooth
    // modes are corrected in full, a mode alternating from node to node by at least a third, so
    // each update multiplies a node's deviation by a factor in (-1, 1): no growth for any k <= 20.
    // A node without particles in contact takes no command.
    for (std::size_t j = 0; j < integral_.size(); ++j) {
        const NodeSums& x = sums_[j];
        if (x.m <= 0.0) continue;
        const double c = shape_[j];
        const double e = B * c - (x.mu / x.m - mean_u_);
        max_error_ = std::max(max_error_, std::abs(e));
        if (x.m_touching <= 0.0) continue;
        const double velocity = x.mv / x.m_touching - mean_v_;
        const double wanted =
            B_rate * c + relax_rate_ * e +
            0.25 * relax_rate_ * relax_rate_ * (modal_[0] * shape_[j] + modal_[1] * sin_[j]);
        accel_[j] = 2.0 * (wanted - velocity) / (hold + dt_) - x.mf / x.m_touching;
    }
}

void BodyForceController::pid_commands(double B, double B_rate, double hold) {
    const double w2 = omega_ * omega_;
    for (std::size_t j = 0; j < integral_.size(); ++j) {
        const NodeSums& x = sums_[j];
        if (x.m <= 0.0) continue;
        const double c = shape_[j];
        const double e = B * c - (x.mu / x.m - mean_u_);
        const double de = x.m_touching > 0.0 ? B_rate * c - (x.mv / x.m_touching - mean_v_) : 0.0;
        integral_[j] += e * hold;
        accel_[j] = w2 * e + 2.0 * params_.zeta * omega_ * de +
                    params_.integral * omega_ * w2 * integral_[j];
        max_error_ = std::max(max_error_, std::abs(e));
    }
}

void BodyForceController::distribute(dem::Simulation& sim) {
    const int m = static_cast<int>(integral_.size());
    // Only particles in contact are pushed. A rattler took the command's step-to-step noise as a
    // random walk in velocity, bouncing elastically in its cage: pushed, the rattlers of a
    // quasi-static Series II on 2,000 disks held 100 times the kinetic energy of Series I, and the
    // fastest of them set the neighbour-list rebuilds (626 against 7 over 2 %). The mean
    // displacement still counts every particle (it is the constrained measure, and a rattler
    // follows its cage on average); the velocity error counts those pushed, so that the
    // skeleton is not made to absorb a free particle's momentum.
    //
    // No net force: a rigid drift of the whole periodic packing is not part of the target. The
    // pushed mass at node j is its hat-weighted sum m_touching (the same weights the forces below
    // interpolate with), so removing the mass-weighted mean command from the nodes makes the
    // forces sum to zero, up to round-off, in the one pass that applies them.
    double pushed_mass = 0.0, pushed_command = 0.0;
    for (int j = 0; j < m; ++j) {
        const double mj = sums_[static_cast<std::size_t>(j)].m_touching;
        pushed_mass += mj;
        pushed_command += mj * accel_[j];
    }
    const double mean_accel = pushed_mass > 0.0 ? pushed_command / pushed_mass : 0.0;
    for (double& a : accel_) a -= mean_accel;
    const auto touching = sim.touching();
    auto bx = sim.body_force_x();
    sim.for_each_particle_block([&](std::size_t b) {
        const auto [first, last] = sim.particle_block(b);
        double net = 0.0;
        for (std::size_t i = first; i < last; ++i) {
            const int j0 = node_of_[i], j1 = j0 + 1 == m ? 0 : j0 + 1;
            bx[i] = touching[i] * sim.mass(i) *
                    ((1.0 - weight_[i]) * accel_[j0] + weight_[i] * accel_[j1]);
            net += bx[i];
        }
        parts_[b].net_force = net;
    });
    net_force_ = 0.0;  // in block order: the same bits for any thread count
    for (const BlockPart& part : parts_) net_force_ += part.net_force;
}

// The integral per node (pid), the modal integral (projection), then the diagnostics of the last
// application (a branch from a stored
// state reports them before it applies forces itself).
std::vector<double> BodyForceController::save() const {
    std::vector<double> s = integral_;
    s.push_back(modal_[0]);
    s.push_back(modal_[1]);
    s.push_back(max_error_);
    s.push_back(net_force_);
    return s;
}

void BodyForceController::restore(std::span<const double> state) {
    if (state.size() != integral_.size() + 4)
        throw std::runtime_error("body-force controller checkpoint does not match the node count");
    integral_.assign(state.begin(), state.end() - 4);
    modal_ = {state[state.size() - 4], state[state.size() - 3]};
    max_error_ = state[state.size() - 2];
    net_force_ = state[state.size() - 1];
}

}  // namespace demlab::protocol
