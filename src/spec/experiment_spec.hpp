#pragma once
// Typed, read-only view of a canonical experiment spec. Field names are those of
// proto/schemas/experiment.schema.json; units: length in D50, stress in p0, time in
// D50*sqrt(rho/p0), angles in radians.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "spec/problem.hpp"
#include "spec/series.hpp"

namespace demlab::spec {

/// /assembly/generate: a generated, isotropically compacted assembly.
struct GenerateParams {
    std::int64_t particles = 10020;        ///< number of disks, 16..200000
    double d_min = 0.45;                   ///< smallest diameter / D50, [0.1, 1)
    double d_max = 1.40;                   ///< largest diameter / D50, (1, 10]
    double aspect = 2.5;                   ///< cell l2 / l1, 0.2..10
    double target_void_ratio = 0.172;      ///< 0.1..0.5
    double compaction_friction = 0.0;      ///< friction while compacting, 0..1
    double max_unbalanced = 1e-4;          ///< compaction stop criterion, 1e-7..0.1
    bool fire_relaxation = true;           ///< relaxation "fire" (default); false: "local_damping"
    bool paper_cell_height_sizes = false;  ///< sizes "paper_cell_height"; false: "power_law"
};

enum class AssemblyKind { generate, stored, imported };
enum class ImportFormat { xyr, lammps_data };

/// /assembly: exactly one source; only the members of `kind` are meaningful.
struct Assembly {
    AssemblyKind kind = AssemblyKind::generate;
    GenerateParams generate;                         ///< kind == generate
    std::string stored_id;                           ///< kind == stored: 64 hex chars
    ImportFormat import_format = ImportFormat::xyr;  ///< kind == imported
    std::string import_content;                      ///< kind == imported: the file text
};

/// /material: exactly one of kn_over_p0 and indentation is set.
struct Material {
    double friction = 0.5;              ///< 0..10
    double kt_over_kn = 1.0;            ///< (0, 10]
    std::optional<double> kn_over_p0;   ///< 10..1e7
    std::optional<double> indentation;  ///< mean overlap at p0 / D50, 1e-5..0.05
};

/// /loading/increment (Series IV).
struct Increment {
    std::optional<int> sign;               ///< +1 or -1; conditions 1 and 3 only
    double size = 1e-3;                    ///< driving increment magnitude, 1e-6..0.05
    std::optional<double> gradient_ratio;  ///< |dgamma'| D50 / dgamma; conditions 4 and 5 only
    bool hold = false;                     ///< control run: the condition's time, no increment
    /// Conditions 4 and 5's control: the increment's dA alone (dB = 0) over the condition's time.
    bool uniform_control = false;
};

/// /loading. Series-dependent members are empty where the series does not use them.
struct Loading {
    double sigma22 = -1.0;                  ///< target vertical stress / p0, -100..-1e-4
    std::optional<double> inertial_number;  ///< set when the rate is an inertial number
    std::optional<double> strain_rate;      ///< set when the rate is a strain rate
    std::optional<double> gamma_max;        ///< Series I-III: (0, 2]
    std::optional<int> n;                   ///< Series III/IV: 1..64
    std::optional<double> phi;              ///< Series III/IV: radians
    std::optional<double> gamma_o;          ///< Series IV: 0..0.5
    std::optional<int> condition;           ///< Series IV: 1..5 (Table 1)
    std::optional<Increment> increment;     ///< Series IV
};

/// /outputs.
struct Outputs {
    double profile_interval = 0.001;
    double timeseries_interval = 1e-4;
    int slices = 96;
    std::vector<double> snapshots;  ///< strains, sorted ascending
    bool contact_forces = false;
    bool body_forces = true;
    bool void_cells = false;
    double void_cell_increment = 1e-4;  ///< of the driving measure, after each snapshot
};

/// /numerics/body_force/law (protocol/body_force_controller.hpp).
enum class BodyForceLaw { projection, pid };

/// /numerics/body_force.
struct BodyForce {
    BodyForceLaw law = BodyForceLaw::projection;
    double node_spacing = 1.0;      ///< D50
    double tracking_strain = 1e-4;  ///< projection: strain over which node errors relax
    double tracking_time = 3.0;     ///< projection: longest relaxation, D50 sqrt(rho / p0)
    double omega_c = 0.5;           ///< 1 / t_c, t_c = sqrt(m_D50 / kn)
    double zeta = 0.8;
    double integral = 0.5;
    int update_interval = 1;
};

/// numerics.servo_gain is the sigma22 servo's per-step gain at this time-step fraction; at
/// another fraction f the runner applies servo_gain * f / this (run::servo_gain_per_step), so the
/// servo's time constant does not depend on the step, and validation refuses a product above 1.
inline constexpr double kServoGainReferenceFraction = 0.1;

/// /numerics.
struct Numerics {
    std::optional<double> time_step_fraction;  ///< empty only with accuracy (runner chooses)
    std::optional<double> local_damping;       ///< empty only with accuracy (runner chooses)
    double viscous_damping = 0.0;
    double servo_gain = 0.05;
    double skin = 0.1;
    int threads = 1;
    std::int64_t checkpoint_interval = 20000;  ///< steps; 0 = never
    BodyForce body_force;
};

/// /accuracy.
struct Accuracy {
    double sigma21_abs = 0.0;  ///< tolerance on sigma21 / p0
};

struct ExperimentSpec {
    int schema_version = 1;
    Series series = Series::I;
    std::uint64_t seed = 0;
    std::optional<std::string> label;
    Assembly assembly;
    Material material;
    Loading loading;
    Outputs outputs;
    Numerics numerics;
    std::optional<Accuracy> accuracy;
};

/// Typed view of a canonical spec (canonicalize_experiment's output). Throws SpecError
/// (demlab.validation.119) when a member it needs is missing or of the wrong type, i.e. when
/// the input is not canonical.
ExperimentSpec parse_experiment(const nlohmann::json& canonical);

/// Result of load_experiment: on success spec is set and problems is empty; on failure spec is
/// empty, problems says why, canonical is null and hash empty.
struct ParseResult {
    std::optional<ExperimentSpec> spec;
    nlohmann::json canonical;
    std::string hash;  ///< spec_hash(canonical)
    std::vector<Problem> problems;
};

/// validate -> canonicalize -> hash -> typed parse, without throwing.
ParseResult load_experiment(const nlohmann::json& request);

}  // namespace demlab::spec
