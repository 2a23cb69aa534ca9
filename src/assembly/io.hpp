#pragma once
// Plain-text assembly formats: demlab's "xyr" (a box header, then x y r per disk) and LAMMPS data
// files (atom_style sphere, 2D, triclinic box with the xy tilt as the image offset).

#include <string>
#include <string_view>
#include <vector>

#include "dem/simulation.hpp"

namespace demlab::assembly {

struct ImportedAssembly {
    std::vector<dem::Disk> disks;  ///< in the order of the file
    dem::Cell cell;
};

/// "# demlab xyr 1" / "box L1 L2 SHEAR" / "particles N" / N lines "x y r" (ids in order).
std::string to_xyr(const dem::Simulation& sim);
/// Throws std::invalid_argument naming the line and what is wrong.
ImportedAssembly from_xyr(std::string_view text);

/// LAMMPS data file, atom_style sphere: id type diameter density x y z. LAMMPS turns the density
/// into a sphere mass 4/3 pi r^3 rho3, so rho3 = 3 rho / (4 r) is written to give the disk mass
/// pi r^2 rho.
std::string to_lammps_data(const dem::Simulation& sim, double density = 1.0);
ImportedAssembly from_lammps_data(std::string_view text);

/// Throws std::invalid_argument naming the first pair of disks (file order, from 1) whose centres
/// are closer than half the sum of their radii across the periodic cell: coincident or nearly
/// coincident centres give a zero-length (or meaningless) contact normal and an overlap no
/// equilibration can resolve (the import's equilibration then wrote NaN positions and the
/// neighbour search faulted). A grid of bins at least as wide as the largest radius keeps it O(N).
void refuse_coincident_centres(const ImportedAssembly& a);

}  // namespace demlab::assembly
