#pragma once
// outputs.void_cells: at each snapshot the contact graph is kept, and after the next
// outputs.void_cell_increment of the driving measure the void cells of that graph are written with
// the particles' displacements over the increment (payload /snapshots/NNNN/void_cells, see
// docs/payload-format.md). The graph is that of the start: a cell's gradient is the deformation of
// the void the contacts enclosed, as Kuhn (1999) measures it.

#include <cstdint>
#include <span>
#include <vector>

#include "dem/simulation.hpp"
#include "store/payload_writer.hpp"

namespace demlab::run {

/// Where the driving measure stood when an increment began or ended.
struct VoidCellMark {
    std::int64_t step = 0;
    double gamma = 0.0;
    double lambda = 0.0;
    int stage = 0;
};

class VoidCellRecorder {
  public:
    explicit VoidCellRecorder(double increment) : increment_(increment) {}

    /// Keeps the graph and positions of this instant for snapshot `index`.
    void start(const dem::Simulation& sim, const VoidCellMark& at, int index);
    bool pending() const { return index_ >= 0; }
    /// The increment is complete (or the stage changed, which restarts the driving measure).
    bool due(const VoidCellMark& now) const;
    /// Builds the cells of the kept graph with the displacements since start() and writes them.
    void finish(const dem::Simulation& sim, const VoidCellMark& now, store::PayloadWriter& w);

    /// Checkpoint: empty when nothing is pending.
    std::vector<double> save() const;
    void restore(std::span<const double> state);

  private:
    double increment_;
    int index_ = -1;
    VoidCellMark start_;
    double l1_ = 0, l2_ = 0, shear_ = 0, offset_ = 0;  // the cell at the start
    std::vector<double> x_, y_;                        // unwrapped positions by particle id
    std::vector<std::int32_t> contacts_;               // (id i, id j, shift1, shift2) per contact
};

}  // namespace demlab::run
