#include "run/runner.hpp"

#include <algorithm>
#include <chrono>

#include "run/experiment_run.hpp"
#include "spec/codes.hpp"
#include "spec/experiment_spec.hpp"

namespace demlab::run {

std::filesystem::path checkpoint_path(const Options& options) {
    return options.checkpoint.empty() ? std::filesystem::path(options.payload.string() + ".ckpt")
                                      : options.checkpoint;
}

double servo_gain_per_step(double servo_gain, double time_step_fraction) {
    return std::min(1.0, servo_gain * time_step_fraction / spec::kServoGainReferenceFraction);
}

double estimate_eta_s(double elapsed_s, double fraction, double fraction_at_start) {
    const double done = fraction - fraction_at_start;
    if (!(done > 1e-6) || !(elapsed_s > 0.0)) return 0.0;
    return elapsed_s * std::max(0.0, 1.0 - fraction) / done;
}

Result execute(const nlohmann::json& canonical_spec, const Options& options, Control& control) {
    const auto t0 = ExperimentRun::Clock::now();
    spec::ExperimentSpec spec;
    try {
        spec = spec::parse_experiment(canonical_spec);
    } catch (const std::exception& e) {
        throw RunError(std::string(spec::codes::schema_violation), e.what(), ErrorKind::user);
    }
    if (options.max_particles > 0 && spec.assembly.kind == spec::AssemblyKind::generate &&
        spec.assembly.generate.particles > options.max_particles)
        throw RunError(
            std::string(spec::codes::too_many_particles),
            "/assembly/generate/particles: " + std::to_string(spec.assembly.generate.particles) +
                " exceeds this server's limit of " + std::to_string(options.max_particles),
            ErrorKind::user);
    ExperimentRun run(canonical_spec, std::move(spec), options, control, t0);
    run.step_loop();
    return run.finish();
}

}  // namespace demlab::run
