#pragma once
// The strain profiles γ(x2) of a payload (/profiles/gamma_measured against /profiles/gamma), as
// the shear-band analysis reads them.

#include <filesystem>
#include <string>
#include <vector>

#include "analysis/shear_bands.hpp"

namespace demlab::reproduce {

/// Rows of stage 0 whose mean strain increases (a final row repeating the last strain is dropped);
/// l2 from the slice centres of the last row. Throws store::Error when unreadable.
analysis::StrainProfiles read_strain_profiles(const std::filesystem::path& path);

/// The same rows of another profile dataset (e.g. "/profiles/gamma_pp_measured"), in the order of
/// read_strain_profiles' rows.
std::vector<std::vector<double>> read_profile_rows(const std::filesystem::path& path,
                                                   const std::string& dataset);

}  // namespace demlab::reproduce
