#pragma once
// What a test is run with, chosen from its spec before the first step: the loading rate and
// numerics (the spec's, or the accuracy calibration's), the cell's boundary control, the loading
// schedule's parameters, the body-force controller of the constrained series (II-IV), and the
// warnings a run outside the quasi-static regime gets.
#include <optional>
#include <string>
#include <vector>

#include "dem/simulation.hpp"
#include "protocol/body_force_controller.hpp"
#include "protocol/loading.hpp"
#include "run/accuracy.hpp"
#include "spec/experiment_spec.hpp"

namespace demlab::run {

struct TestNumerics {
    std::optional<AccuracyChoice> accuracy;  ///< set with an accuracy target
    double sigma22 = -1.0;                   ///< the vertical stress held (p0 = 1)
    double rate = 0.0;                       ///< shear strain rate
    double time_step_fraction = 0.0;
    double contact_time = 0.0;  ///< sqrt(m_D50 / kn), the controller's time unit
};

/// The rate and numerics of `spec` on the packing `sim` (its stiffness sets the contact time).
TestNumerics choose_test_numerics(const spec::ExperimentSpec& spec, const dem::Simulation& sim);

/// Puts a fresh packing under the test: friction, damping and the time step, l1 fixed, sigma22
/// held by the servo, shear at rate 0 until the loading sets it. A resumed run's state carries
/// these already. Throws RunError (unstable_time_step) naming /numerics/time_step_fraction.
void apply_test_numerics(const spec::ExperimentSpec& spec, const TestNumerics& numerics,
                         dem::Simulation& sim);

protocol::LoadingParams loading_params(const spec::ExperimentSpec& spec, double rate);

/// The body-force controller of a constrained series, empty for Series I.
std::optional<protocol::BodyForceController> make_controller(const spec::ExperimentSpec& spec,
                                                             const protocol::Loading& loading,
                                                             const TestNumerics& numerics,
                                                             const dem::Simulation& sim);

/// Where the run leaves the quasi-static regime the experiments assume: the messages (the run
/// goes on: a rate or stiffness study may want it).
std::vector<std::string> regime_warnings(const TestNumerics& numerics, const dem::Simulation& sim);

}  // namespace demlab::run
