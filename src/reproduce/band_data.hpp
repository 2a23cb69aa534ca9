#pragma once
// The strain profiles γ(x2) of a payload (/profiles/gamma_measured against /profiles/gamma), as
// the shear-band analysis reads them.

#include <filesystem>

#include "analysis/shear_bands.hpp"

namespace demlab::reproduce {

/// Rows of stage 0 whose mean strain increases (a final row repeating the last strain is dropped);
/// l2 from the slice centres of the last row. Throws store::Error when unreadable.
analysis::StrainProfiles read_strain_profiles(const std::filesystem::path& path);

}  // namespace demlab::reproduce
