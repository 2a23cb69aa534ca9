#pragma once
// Reading the void cells a run recorded (/snapshots/NNNN/void_cells, outputs.void_cells) and
// measuring their microbands.

#include <filesystem>
#include <string>
#include <vector>

#include "analysis/microbands.hpp"

namespace demlab::reproduce {

struct VoidSnapshot {
    std::string group;  ///< "/snapshots/0000/void_cells"
    double gamma_start = 0.0, increment = 0.0, mean_shear_increment = 0.0;
    double l1 = 0.0, l2 = 0.0, offset = 0.0;
    std::int64_t vertices = 0, edges = 0, faces = 0, pruned_vertices = 0, non_disc_faces = 0;
    std::vector<analysis::ShearCell> cells;
    std::vector<int> valence;
    std::vector<std::int64_t> vertex_offsets;
    std::vector<std::int32_t> vertex_ids;
    double mean_valence() const { return faces > 0 ? 2.0 * double(edges) / double(faces) : 0.0; }
};

/// Every void-cell group of the payload, by snapshot index; empty when none was recorded.
/// Throws store::Error when the file is unreadable.
std::vector<VoidSnapshot> read_void_cells(const std::filesystem::path& path);

/// The snapshot's particle positions by id (x, y; wrapped), for drawing the polygons.
void read_snapshot_positions(const std::filesystem::path& path, const std::string& void_group,
                             std::vector<double>& x, std::vector<double>& y);

}  // namespace demlab::reproduce
