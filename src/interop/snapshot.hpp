#pragma once
// Particle snapshots of a payload (/snapshots/NNNN, docs/payload-format.md) in the form the
// exporters need: the periodic cell and one column per per-particle dataset, rows by particle id.
#include <optional>
#include <string>
#include <vector>

#include "store/payload_reader.hpp"

namespace demlab::interop {

/// The sheared periodic cell: lattice basis (l1, 0) and (offset, l2), origin (0, 0). Wrapped
/// positions satisfy x = l1 s1 + offset s2, y = l2 s2 with s in [0, 1)^2.
struct CellBox {
    double l1 = 0.0;
    double l2 = 0.0;
    double offset = 0.0;  ///< image offset actually used, in [-l1/2, l1/2]
    double shear = 0.0;   ///< total shear A of the cell
};

/// One per-particle dataset of a snapshot.
struct Column {
    std::string name;            ///< dataset name inside the snapshot group ("x", "u1", ...)
    std::string units;           ///< its `units` attribute
    std::string dtype;           ///< its stored type ("float64", "int32", ...)
    bool integer = false;        ///< stored as an integer type (written without a decimal point)
    std::vector<double> values;  ///< one per particle
};

/// What the exports carry as a snapshot's time: the run's driving measure. Series III holds the
/// cell's shear (γ stays 0) and advances the peak strain Γ = λ; every other series is driven by
/// γ (Series IV takes its snapshots in the uniform stage, where λ = γ too).
enum class TimeMeasure { gamma, lambda };

/// "gamma" or "lambda".
const char* time_measure_name(TimeMeasure measure);

/// The payload's time measure: from its root attribute `series` ("III": lambda), else the
/// `series` of its root attribute `spec`; gamma when neither names Series III.
TimeMeasure time_measure(const store::PayloadReader& reader);

struct Snapshot {
    int index = 0;
    std::string group;  ///< "/snapshots/0003"
    std::int64_t step = 0;
    double gamma = 0.0;
    double lambda = 0.0;
    TimeMeasure measure = TimeMeasure::gamma;  ///< the payload's (time_measure)
    CellBox cell;
    /// id, x, y, r first, then the other per-particle datasets (u1, u2, rotation, ...).
    std::vector<Column> columns;

    std::size_t size() const { return columns.empty() ? 0 : columns.front().values.size(); }
    /// The snapshot's time: its gamma or lambda, as `measure` says.
    double time() const { return measure == TimeMeasure::lambda ? lambda : gamma; }
    /// The column called `name`; throws ExportError if there is none.
    const Column& column(const std::string& name) const;
};

/// Indices of the payload's snapshot groups, ascending (empty when it has none).
std::vector<int> snapshot_indices(const store::PayloadReader& reader);

/// The snapshots an export covers: all of them, or only `requested`. Throws ExportError when
/// the payload has none, or `requested` is not one of them (the message lists what there is).
std::vector<int> select_snapshots(const store::PayloadReader& reader, std::optional<int> requested);

/// Reads snapshot `index`. Throws ExportError when it lacks id/x/y/r, or the cell attributes
/// (l1, l2, offset, shear) while `require_cell` (formats without a cell leave them 0).
Snapshot read_snapshot(const store::PayloadReader& reader, int index, bool require_cell = true);

/// "/snapshots/0003" for 3.
std::string snapshot_group(int index);

}  // namespace demlab::interop
