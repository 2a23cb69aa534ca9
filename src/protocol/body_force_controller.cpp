#include "protocol/body_force_controller.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "measure/bin_average.hpp"

namespace demlab::protocol {

BodyForceController::BodyForceController(const ControllerParams& params, double t_c, double l2)
    : params_(params), omega_(params.omega_c / t_c) {
    if (!(params.node_spacing >= 0.25))
        throw std::invalid_argument("numerics.body_force.node_spacing must be >= 0.25");
    if (params.update_interval < 1) throw std::invalid_argument("numerics.body_force.update_interval must be >= 1");
    const int nodes = std::max(4, static_cast<int>(std::lround(l2 / params.node_spacing)));
    integral_.assign(static_cast<std::size_t>(nodes), 0.0);
}

void BodyForceController::accumulate(const dem::Simulation& sim) const {
    const int m = static_cast<int>(integral_.size());
    const std::size_t n = sim.size();
    sum_m_.assign(m, 0.0);
    sum_mu_.assign(m, 0.0);
    sum_mv_.assign(m, 0.0);
    sum_m_touching_.assign(m, 0.0);
    node_of_.resize(n);
    weight_.resize(n);
    height_.resize(n);
    u_.resize(n);
    v_.resize(n);
    // The cell carries A x2: only the displacement relative to the cell's affine map counts.
    sim.horizontal_fluctuations(height_, u_, v_);
    const auto touching = sim.touching();  // empty until the body forces are enabled
    for (std::size_t i = 0; i < n; ++i) {
        const double s = height_[i] * m;  // in [0, m)
        const int lo =
            static_cast<int>(std::floor(s - 0.5));  // nodes at (j + 0.5) / m: lo in [-1, m-1]
        const double w_hi = s - 0.5 - lo;           // weight of node lo + 1
        const int j0 = lo < 0 ? m - 1 : lo;
        const int j1 = j0 + 1 == m ? 0 : j0 + 1;
        node_of_[i] = j0;
        weight_[i] = w_hi;
        const double mi = sim.mass(i);
        const double m0 = (1.0 - w_hi) * mi, m1 = w_hi * mi;
        sum_m_[j0] += m0;
        sum_m_[j1] += m1;
        sum_mu_[j0] += m0 * u_[i];
        sum_mu_[j1] += m1 * u_[i];
        // The velocity error is the damping term: it counts the particles the forces act on (see
        // apply()).
        const double t = touching.empty() ? 1.0 : touching[i];
        sum_m_touching_[j0] += t * m0;
        sum_m_touching_[j1] += t * m1;
        sum_mv_[j0] += t * m0 * v_[i];
        sum_mv_[j1] += t * m1 * v_[i];
    }
    // A rigid translation of the whole periodic packing (local damping does not conserve momentum)
    // is not part of the profile and could not be corrected by forces that sum to zero: measure
    // displacements and velocities relative to their means.
    double tm = 0.0, tu = 0.0, tv = 0.0, tm_touching = 0.0;
    for (int j = 0; j < m; ++j) {
        tm += sum_m_[j];
        tm_touching += sum_m_touching_[j];
        tu += sum_mu_[j];
        tv += sum_mv_[j];
    }
    mean_u_ = tu / tm;
    mean_v_ = tm_touching > 0.0 ? tv / tm_touching : 0.0;
}

double BodyForceController::node_shape(int j) const {
    // The nodes measure hat-weighted means: their set point is the hat mean of the target, so that
    // the field itself, not its filtered image, has the amplitude B.
    const int m = static_cast<int>(integral_.size());
    const double sj = (j + 0.5) / m;
    return measure::hat_average_factor(n_, m) * std::cos(2.0 * M_PI * n_ * sj - phi_);
}

double BodyForceController::node_tracking_error(const dem::Simulation& sim, double B) const {
    accumulate(sim);
    double worst = 0.0;
    for (int j = 0; j < static_cast<int>(integral_.size()); ++j)
        if (sum_m_[j] > 0.0)
            worst =
                std::max(worst, std::abs(B * node_shape(j) - (sum_mu_[j] / sum_m_[j] - mean_u_)));
    return worst;
}

void BodyForceController::apply(dem::Simulation& sim, double B, double B_rate) {
    // Zero-order hold between updates; the step count decides, so a resumed run updates on the
    // same steps as an uninterrupted one (the held forces travel in the DEM checkpoint).
    const int every = params_.update_interval;
    if (every > 1 && sim.body_forces_enabled() && sim.steps() % every != 0) return;
    sim.enable_body_forces();
    const int m = static_cast<int>(integral_.size());
    const std::size_t n = sim.size();
    accumulate(sim);
    accel_.assign(m, 0.0);
    const double dt = sim.dt() * every;  // the time this update's forces are held
    const double w2 = omega_ * omega_;
    const double mean_u = mean_u_, mean_v = mean_v_;
    max_error_ = 0.0;
    for (int j = 0; j < m; ++j) {
        if (sum_m_[j] <= 0.0) continue;
        const double c = node_shape(j);
        const double e = B * c - (sum_mu_[j] / sum_m_[j] - mean_u);
        const double de = sum_m_touching_[j] > 0.0
                              ? B_rate * c - (sum_mv_[j] / sum_m_touching_[j] - mean_v)
                              : 0.0;
        integral_[j] += e * dt;
        accel_[j] = w2 * e + 2.0 * params_.zeta * omega_ * de +
                    params_.integral * omega_ * w2 * integral_[j];
        max_error_ = std::max(max_error_, std::abs(e));
    }
    // Only particles in contact are pushed. A rattler took the command's step-to-step noise as a
    // random walk in velocity, bouncing elastically in its cage: pushed, the rattlers of a
    // quasi-static Series II on 2,000 disks held 100 times the kinetic energy of Series I, and the
    // fastest of them set the neighbour-list rebuilds (626 against 7 over 2 %). The mean
    // displacement still counts every particle (it is the constrained measure, and a rattler
    // follows its cage on average); the velocity error counts those pushed, so that the
    // skeleton is not made to absorb a free particle's momentum.
    const auto touching = sim.touching();
    auto bx = sim.body_force_x();
    double total = 0.0, pushed_mass = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        const int j0 = node_of_[i], j1 = j0 + 1 == m ? 0 : j0 + 1;
        const double mi = touching[i] * sim.mass(i);
        bx[i] = mi * ((1.0 - weight_[i]) * accel_[j0] + weight_[i] * accel_[j1]);
        total += bx[i];
        pushed_mass += mi;
    }
    // No net force: a rigid drift of the whole periodic packing is not part of the target.
    const double mean_accel = pushed_mass > 0.0 ? total / pushed_mass : 0.0;
    net_force_ = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        bx[i] -= touching[i] * sim.mass(i) * mean_accel;
        net_force_ += bx[i];
    }
}

// The integral per node, then the diagnostics of the last application (a branch from a stored
// state reports them before it applies forces itself).
std::vector<double> BodyForceController::save() const {
    std::vector<double> s = integral_;
    s.push_back(max_error_);
    s.push_back(net_force_);
    return s;
}

void BodyForceController::restore(std::span<const double> state) {
    if (state.size() != integral_.size() + 2)
        throw std::runtime_error("body-force controller checkpoint does not match the node count");
    integral_.assign(state.begin(), state.end() - 2);
    max_error_ = state[state.size() - 2];
    net_force_ = state[state.size() - 1];
}

}  // namespace demlab::protocol
