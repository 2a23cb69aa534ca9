#include "spec/job_estimate.hpp"

#include <cmath>
#include <sstream>
#include <string>

namespace demlab::spec {
namespace {

// Disks listed in an import's text: lammps-data says "N atoms" in its header; an xyr file has
// one "x y r" line per disk after its "box" line (comments '#', and "particles N", aside).
std::int64_t imported_particles(const nlohmann::json& import) {
    const std::string format = import.at("format").get<std::string>();
    std::istringstream in(import.at("content").get<std::string>());
    std::int64_t lines = 0;
    for (std::string line; std::getline(in, line);) {
        const auto first = line.find_first_not_of(" \t\r");
        if (first == std::string::npos || line[first] == '#') continue;
        if (format == "lammps-data") {
            if (line.find(" atoms") != std::string::npos) return std::atoll(line.c_str() + first);
            continue;
        }
        if (line.compare(first, 3, "box") == 0 || line.compare(first, 9, "particles") == 0)
            continue;
        ++lines;
    }
    return lines;
}

// Rows an output written every `interval` of a driving measure that runs to `end` gets (the
// first row at 0, the last at the end).
std::int64_t rows_over(double end, double interval) {
    return static_cast<std::int64_t>(std::floor(end / interval + 1e-9)) + 2;
}

}  // namespace

JobEstimate estimate_job(const nlohmann::json& c) {
    JobEstimate e;
    const auto& assembly = c.at("assembly");
    if (assembly.contains("generate"))
        e.particles = assembly.at("generate").at("particles").get<std::int64_t>();
    else if (assembly.contains("import"))
        e.particles = imported_particles(assembly.at("import"));
    const auto& l = c.at("loading");
    const auto& o = c.at("outputs");
    const double profile = o.at("profile_interval").get<double>();
    const double series = o.at("timeseries_interval").get<double>();
    if (c.at("series").get<std::string>() == "IV") {
        // The uniform stage in γ, then the increment in its fraction 0..1.
        const double stage = l.at("gamma_o").get<double>();
        e.profile_rows = rows_over(stage, profile) + rows_over(1.0, profile);
        e.timeseries_rows = rows_over(stage, series) + rows_over(1.0, series);
    } else {
        const double end = l.at("gamma_max").get<double>();
        e.profile_rows = rows_over(end, profile);
        e.timeseries_rows = rows_over(end, series);
    }
    e.snapshots = static_cast<std::int64_t>(o.value("snapshots", nlohmann::json::array()).size());
    const std::int64_t slices = o.at("slices").get<std::int64_t>(), n = e.particles;
    std::int64_t values =
        3 * n + e.profile_rows * (20 * slices + 6) + e.timeseries_rows * 23 + e.snapshots * 9 * n;
    if (o.value("void_cells", false)) values += e.snapshots * 15 * n;
    if (o.value("contact_forces", false)) values += e.snapshots * 2 * n * 7;
    e.payload_bytes = 8 * values;
    return e;
}

}  // namespace demlab::spec
