#include "run/accuracy.hpp"

#include <algorithm>
#include <cstdio>
#include <string>

#include "protocol/series.hpp"
#include "run/runner.hpp"
#include "spec/codes.hpp"

namespace demlab::run {

namespace {

// Measured by bench/speed_vs_error (see kSource): each setting's max |sigma21/p0 - reference| over
// the hardening branch (up to where the reference first reaches 95 % of its maximum), the
// reference being I = 1e-5 with time-step fraction 0.05 and local damping 0.1.
constexpr std::string_view kSource =
    "/usr/bin/python3 bench/speed_vs_error/run.py --particles 2000 --series II --gamma-max 0.03 "
    "--jobs 2 --seeds 1 2 3 4 5 6 --settings 'default,I=0.001,I=0.0003,I=3e-05' (2026-12-22, "
    "body forces on the particles in contact)";

// Series II, 2,000 disks, six packings (seeds 1-6), each against its own reference. One
// packing's figure is no promise for another (the hardening-branch error scatters by a factor of
// five between packings, more than between rates), so the expected error of a setting is the
// one-sided 95 % prediction bound for a packing outside the calibration, from the six packings'
// mean and standard deviation: mean + t(0.95, 5) sqrt(1 + 1/6) sd.
constexpr double kPredictionFactor = 2.015048 * 1.080123;
constexpr double prediction_bound(double mean, double sd) { return mean + kPredictionFactor * sd; }
// The settings that can be chosen: the default's fraction 0.3 and damping 0.02 at four rates
// (the former default, fraction 0.1 and damping 0.1, erred more at every rate for three times
// the steps, 2026-12-18). I = 3e-4 costs more than I = 1e-3 for no smaller error, so it is never
// chosen; it stays as measured.
constexpr CalibratedSetting kUniformSettings[] = {
    {1e-3, 0.3, 0.02, prediction_bound(0.0353, 0.0252)},
    {3e-4, 0.3, 0.02, prediction_bound(0.0361, 0.0258)},
    {1e-4, 0.3, 0.02, prediction_bound(0.0297, 0.0240)},
    {3e-5, 0.3, 0.02, prediction_bound(0.0208, 0.0137)},
};
constexpr Calibration kUniform{"uniform constrained shear (Series II)", kSource, 2000,
                               kUniformSettings};

double steps_per_strain(const CalibratedSetting& s) {
    return 1.0 / (s.inertial_number * s.time_step_fraction);
}

std::string number(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return buf;
}

}  // namespace

const Calibration* calibration_for(spec::Series series) {
    return protocol::series_plan(series).accuracy_scene() == "uniform" ? &kUniform : nullptr;
}

AccuracyChoice choose_for_accuracy(double sigma21_abs, spec::Series series) {
    const Calibration* found = calibration_for(series);
    if (found == nullptr) {  // validation refuses it first; this keeps the runner safe on its own
        std::string allowed;
        for (const protocol::SeriesPlan* plan : protocol::series_plans())
            if (calibration_for(plan->id()) != nullptr)
                allowed += (allowed.empty() ? "" : ", ") + std::string(plan->name());
        throw RunError(std::string(spec::codes::field_not_for_series),
                       "/accuracy: not calibrated for Series " +
                           std::string(spec::to_string(series)) + " (allowed: Series " + allowed +
                           ")",
                       ErrorKind::user);
    }
    const Calibration& cal = *found;
    const CalibratedSetting* best = nullptr;
    double tightest = cal.settings.front().sigma21_error;
    for (const CalibratedSetting& s : cal.settings) {
        tightest = std::min(tightest, s.sigma21_error);
        if (s.sigma21_error > sigma21_abs) continue;
        // Fewer steps wins; at the same cost (within rounding) the more accurate one.
        const double cost = steps_per_strain(s);
        const double best_cost = best ? steps_per_strain(*best) : 0.0;
        if (best == nullptr || cost < best_cost * (1 - 1e-9) ||
            (cost <= best_cost * (1 + 1e-9) && s.sigma21_error < best->sigma21_error))
            best = &s;
    }
    if (best == nullptr)
        throw RunError(std::string(spec::codes::below_minimum),
                       "/accuracy/sigma21_abs: " + number(sigma21_abs) +
                           " is tighter than any calibrated setting for " + std::string(cal.scene) +
                           " (allowed >= " + number(tightest) + ")",
                       ErrorKind::user);
    return {*best, sigma21_abs, &cal};
}

nlohmann::json AccuracyChoice::to_json() const {
    return {
        {"requested_sigma21_abs", requested_sigma21_abs},
        {"inertial_number", setting.inertial_number},
        {"time_step_fraction", setting.time_step_fraction},
        {"local_damping", setting.local_damping},
        {"expected_sigma21_error", setting.sigma21_error},
        {"calibration",
         {{"scene", std::string(calibration->scene)},
          {"particles", calibration->particles},
          {"source", std::string(calibration->source)}}},
    };
}

}  // namespace demlab::run
