#include "assembly/fire.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace demlab::assembly {

FireScope::FireScope(dem::Simulation& sim, const FireParams& params)
    : sim_(sim),
      params_(params),
      dt0_(sim.dt()),
      damping0_(sim.numerics().local_damping),
      dt_(sim.dt()),
      alpha_(params.alpha_start) {
    if (sim.has_pre_integration_hook())
        throw std::logic_error("FireScope: the simulation already has a pre-integration hook");
    double m_min = std::numeric_limits<double>::max();
    for (std::size_t i = 0; i < sim.size(); ++i) m_min = std::min(m_min, sim.mass(i));
    const double half_critical = 0.5 * sim.contact_law().critical_time_step(m_min);
    dt_max_ = std::max(dt0_, std::min(params.max_step_factor * dt0_, half_critical));
    dt_min_ = params.min_step_factor * dt0_;
    sim.set_local_damping(0.0);
    sim.set_pre_integration_hook([this](dem::Simulation& s) { on_step(s); });
}

FireScope::FireScope(dem::Simulation& sim, const State& saved, const FireParams& params)
    : sim_(sim),
      params_(params),
      dt0_(saved.dt0),
      dt_max_(saved.dt_max),
      dt_min_(saved.dt_min),
      damping0_(saved.damping0),
      dt_(saved.dt),
      alpha_(saved.alpha),
      positive_steps_(saved.positive_steps) {
    if (sim.has_pre_integration_hook())
        throw std::logic_error("FireScope: the simulation already has a pre-integration hook");
    sim.set_pre_integration_hook([this](dem::Simulation& s) { on_step(s); });
}

FireScope::State FireScope::state() const {
    return {dt0_, dt_max_, dt_min_, damping0_, dt_, alpha_, positive_steps_};
}

FireScope::~FireScope() {
    sim_.set_pre_integration_hook({});
    sim_.set_time_step(dt0_);
    sim_.set_local_damping(damping0_);
}

void FireScope::on_step(dem::Simulation& sim) {
    const dem::Simulation::PowerSums p = sim.power_sums();
    if (p.velocity2 == 0.0) return;  // at rest (the first step): nothing to steer yet
    double dt = dt_;
    if (p.power > 0.0) {
        // v <- (1 - alpha) v + alpha |v| F / |F|
        const double toward = p.force2 > 0.0 ? alpha_ * std::sqrt(p.velocity2 / p.force2) : 0.0;
        sim.mix_velocities(1.0 - alpha_, toward);
        if (++positive_steps_ > params_.delay_steps) {
            dt = std::min(dt_ * params_.grow, dt_max_);
            alpha_ *= params_.alpha_decay;
        }
    } else {
        // Uphill: stop, and start again along the force with a shorter step.
        positive_steps_ = 0;
        dt = std::max(dt_ * params_.shrink, dt_min_);
        alpha_ = params_.alpha_start;
        sim.zero_velocities();
    }
    if (dt != dt_) {
        dt_ = dt;
        sim.set_time_step(dt);
    }
}

}  // namespace demlab::assembly
