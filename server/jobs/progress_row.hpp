#pragma once
// A runner's progress report as the catalog stores it: one conversion for both executors.

#include "catalog/types.hpp"
#include "run/runner.hpp"

namespace demlab::server::jobs {

inline catalog::ProgressRow progress_row(const run::Progress& p) {
    catalog::ProgressRow row;
    row.fraction = p.fraction;
    row.strain = p.strain;
    row.eta_s = p.eta_s;
    row.particle_steps_per_s = p.particle_steps_per_s;
    row.step = p.step;
    row.planned_steps = p.planned_steps;
    row.stage = p.stage;
    row.gamma = p.gamma;
    row.sigma21 = p.sigma21;
    return row;
}

}  // namespace demlab::server::jobs
