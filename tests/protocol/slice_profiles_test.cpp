// The slice profiles' dilation is a strain field: a homogeneous vertical stretch of the cell gives
// the same du2/dx2 in every slice, the two beside the periodic seam included. Differencing the
// total u2 there jumps by the whole cell's stretch (l2 - l2_ref): on 12 slices the seam slices
// read -5.5 times the true strain.
#include <gtest/gtest.h>

#include <vector>

#include "dem/simulation.hpp"
#include "measure/profiles.hpp"

using namespace demlab;

namespace {
// Disks of radius 0.3 on a unit lattice: no contacts, so nothing moves but the cell.
dem::Simulation contact_free_gas(int columns, int rows) {
    std::vector<dem::Disk> disks;
    for (int j = 0; j < rows; ++j)
        for (int i = 0; i < columns; ++i) disks.push_back({i + 0.5 + 0.1 * (j % 3), j + 0.5, 0.3});
    const dem::ContactLaw law{1000.0, 1000.0, 0.5, 0.0, false};
    dem::Numerics num;
    num.dt = 1e-3;
    return dem::Simulation(disks, dem::Cell(columns, rows), law, num);
}
}  // namespace

TEST(SliceProfiles, AHomogeneousDilationGivesTheSameStrainInEverySlice) {
    dem::Simulation sim = contact_free_gas(6, 24);
    sim.set_reference();
    dem::CellControl& c = sim.control();
    c.isotropic = false;
    c.mode11 = dem::AxisMode::fixed;
    c.mode22 = dem::AxisMode::rate;
    c.rate22 = 0.02;
    c.shear_mode = dem::AxisMode::rate;
    c.shear_rate = 0.01;  // the shear carries no vertical strain
    sim.run(500);
    const double strain = 1.0 - sim.reference_cell().l2() / sim.cell().l2();
    ASSERT_GT(strain, 5e-3);
    const measure::SliceProfiles p = measure::measure_slices(sim, 12);
    ASSERT_EQ(p.dilation.size(), 12u);
    for (int k = 0; k < 12; ++k) EXPECT_NEAR(p.dilation[k], strain, 1e-12 * 24) << "slice " << k;
}
