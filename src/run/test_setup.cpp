#include "run/test_setup.hpp"

#include <cmath>
#include <cstdio>

#include "run/runner.hpp"
#include "spec/codes.hpp"

namespace demlab::run {

TestNumerics choose_test_numerics(const spec::ExperimentSpec& spec, const dem::Simulation& sim) {
    TestNumerics t;
    const double p0 = 1.0;
    t.sigma22 = spec.loading.sigma22 * p0;
    // With an accuracy target (validation refuses a rate or time step given alongside it) the
    // calibration picks both; otherwise the canonical spec holds them.
    if (spec.accuracy) t.accuracy = choose_for_accuracy(spec.accuracy->sigma21_abs, spec.series);
    const double inertial = t.accuracy ? t.accuracy->setting.inertial_number
                                       : spec.loading.inertial_number.value_or(1e-4);
    t.rate = spec.loading.strain_rate && !t.accuracy
                 ? *spec.loading.strain_rate
                 : inertial * std::sqrt(std::abs(t.sigma22));  // d = rho = 1
    t.time_step_fraction = t.accuracy ? t.accuracy->setting.time_step_fraction
                                      : spec.numerics.time_step_fraction.value();
    const double m_d50 = M_PI * 0.25;
    t.contact_time = std::sqrt(m_d50 / sim.contact_law().kn);
    return t;
}

void apply_test_numerics(const spec::ExperimentSpec& spec, const TestNumerics& t,
                         dem::Simulation& sim) {
    dem::ContactLaw law = sim.contact_law();
    law.friction = spec.material.friction;
    law.normal_damping = spec.numerics.viscous_damping;
    law.lammps_conventions = false;
    sim.set_contact_law(law);
    sim.set_local_damping(t.accuracy ? t.accuracy->setting.local_damping
                                     : spec.numerics.local_damping.value());
    try {
        sim.set_time_step(t.time_step_fraction * sim.contact_time());
    } catch (const std::invalid_argument& e) {
        throw RunError(std::string(spec::codes::unstable_time_step),
                       std::string("/numerics/time_step_fraction: ") + e.what(), ErrorKind::user);
    }
    dem::CellControl& c = sim.control();
    c.isotropic = false;
    c.mode11 = dem::AxisMode::fixed;
    c.mode22 = dem::AxisMode::stress;
    c.target22 = t.sigma22;
    c.shear_mode = dem::AxisMode::rate;
    c.shear_rate = 0.0;
    c.gain = servo_gain_per_step(spec.numerics.servo_gain, t.time_step_fraction);
    c.max_rate = 10.0 * t.rate;
}

protocol::LoadingParams loading_params(const spec::ExperimentSpec& spec, double rate) {
    protocol::LoadingParams p;
    p.series = spec.series;
    p.rate = rate;
    p.gamma_max = spec.loading.gamma_max.value_or(0.0);
    p.n = spec.loading.n.value_or(1);
    p.phi = spec.loading.phi.value_or(0.0);
    p.gamma_o = spec.loading.gamma_o.value_or(0.0);
    p.condition = spec.loading.condition.value_or(1);
    if (spec.loading.increment) {
        p.sign = spec.loading.increment->sign.value_or(1);
        p.size = spec.loading.increment->size;
        p.gradient_ratio = spec.loading.increment->gradient_ratio.value_or(0.4);
        p.hold = spec.loading.increment->hold;
        p.uniform_control = spec.loading.increment->uniform_control;
    }
    return p;
}

std::optional<protocol::BodyForceController> make_controller(const spec::ExperimentSpec& spec,
                                                             const protocol::Loading& loading,
                                                             const TestNumerics& t,
                                                             const dem::Simulation& sim) {
    if (!loading.constrained()) return std::nullopt;
    const auto& bf = spec.numerics.body_force;
    protocol::ControllerParams cp;
    cp.law = bf.law == spec::BodyForceLaw::pid ? protocol::ControlLaw::pid
                                               : protocol::ControlLaw::projection;
    cp.node_spacing = bf.node_spacing;
    cp.tracking_strain = bf.tracking_strain;
    cp.tracking_time = bf.tracking_time;
    cp.omega_c = bf.omega_c;
    cp.zeta = bf.zeta;
    cp.integral = bf.integral;
    cp.update_interval = bf.update_interval;
    std::optional<protocol::BodyForceController> controller;
    const double inertial_time = 1.0 / std::sqrt(std::abs(t.sigma22));  // D50 sqrt(rho / p0)
    controller.emplace(cp, t.contact_time, inertial_time, sim.reference_cell().l2(), t.rate);
    controller->set_profile(loading.params().n, loading.params().phi);
    return controller;
}

std::vector<std::string> regime_warnings(const TestNumerics& t, const dem::Simulation& sim) {
    // I = 0.1 gave an affine, uncontrolled run (sigma22 off by 39 %, sigma21 0.9999 p0), kn/p0 =
    // 10 mean overlaps of 5.5 % of D50.
    std::vector<std::string> warnings;
    const double inertial_now = t.rate / std::sqrt(std::abs(t.sigma22));  // d = rho = 1
    char buf[256];
    if (inertial_now > 1e-3) {
        std::snprintf(buf, sizeof buf,
                      "/loading/rate: inertial number %.3g is above 1e-3, outside the "
                      "quasi-static regime: stresses and the constraint depend on the rate",
                      inertial_now);
        warnings.emplace_back(buf);
    }
    const double kn_p0 = sim.contact_law().kn / std::abs(t.sigma22);
    if (kn_p0 < 100.0) {
        std::snprintf(buf, sizeof buf,
                      "/material/stiffness: kn/p0 = %.3g gives mean overlaps of ~%.2g D50 "
                      "(the paper's 0.0011): the disks are far from rigid",
                      kn_p0, 0.82 / kn_p0);
        warnings.emplace_back(buf);
    }
    return warnings;
}

}  // namespace demlab::run
