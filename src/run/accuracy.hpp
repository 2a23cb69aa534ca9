#pragma once
// Accuracy-targeted runs: a request that gives a tolerance on sigma21 instead of numerics gets
// the fastest setting (rate, time step and local damping) whose measured error meets it. The
// settings and their errors come from bench/speed_vs_error (docs/accuracy.md): max |sigma21/p0 -
// reference| over the hardening branch, against the slowest, finest run of the same scene.

#include <nlohmann/json.hpp>
#include <span>
#include <string_view>

#include "spec/experiment_spec.hpp"

namespace demlab::run {

struct CalibratedSetting {
    double inertial_number;
    double time_step_fraction;
    double local_damping;
    double sigma21_error;  ///< expected max |sigma21/p0 - reference| (hardening branch)
};

/// The measured settings of one scene (uniform or sinusoidal constrained shear).
struct Calibration {
    std::string_view scene;
    std::string_view source;  ///< the command and date that measured it
    int particles;            ///< assembly size of the calibration runs
    std::span<const CalibratedSetting> settings;
};

/// The calibration of the scene the series' plan names (protocol::SeriesPlan::accuracy_scene):
/// uniform constrained shear for I, II and IV (IV's uniform stage); none for Series III.
const Calibration* calibration_for(spec::Series series);

struct AccuracyChoice {
    CalibratedSetting setting;
    double requested_sigma21_abs;
    const Calibration* calibration;
    nlohmann::json to_json() const;
};

/// The cheapest setting (fewest steps: largest inertial number times time-step fraction) whose
/// measured error is within the tolerance. Throws RunError (user) naming /accuracy/sigma21_abs
/// and the tightest calibrated tolerance when none is, or /accuracy for an uncalibrated series.
AccuracyChoice choose_for_accuracy(double sigma21_abs, spec::Series series);

}  // namespace demlab::run
