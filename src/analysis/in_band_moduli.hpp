#pragma once
// §6.2.1's moduli inside a shear band, read from free shear (Series I) as the paper read band C:
// over one strain interval, each slice's increments dγ and dγ″ lie, in a phase plot, on lines
// whose intercept and slope give the moduli, because the stress increment dσ21 is the same in
// every slice (no body forces) and, ignoring dγ′ as the paper did, dσ21 = G dγ + B2 dγ″.

#include <cmath>
#include <span>

namespace demlab::analysis {

/// The moduli of the band's two regions: its core (behaviour 1 of the paper: large dγ, dγ″ < 0,
/// giving G^ep,+ and B2^ep,−) and its flanks (behaviour 2: smaller dγ, dγ″ > 0, giving B2^ep,+).
/// NaN where a region has fewer than three slices or its line has no intercept to divide by.
struct InBandModuli {
    double G_core = NAN, B2_core = NAN;      ///< p0, D50² p0
    double G_flanks = NAN, B2_flanks = NAN;  ///< p0, D50² p0
    int core_slices = 0, flank_slices = 0;
};

/// The band is the slices whose dγ exceeds band_factor times the mean increment (the cell's
/// dγ̄, the mean of dgamma); a region's line dγ″ = a + b dγ is fitted by least squares (dγ″, the
/// noisier measure, as the dependent variable), and then B2 = dσ21 / a, G = −b B2. dgamma and
/// dgamma_pp are per slice (same length); dsigma21 in p0, dgamma_pp in 1/D50².
InBandModuli in_band_moduli(std::span<const double> dgamma, std::span<const double> dgamma_pp,
                            double dsigma21, double band_factor = 2.0);

}  // namespace demlab::analysis
