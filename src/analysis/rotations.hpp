#pragma once
// Particle rotations against the mean-field rotation (paper §5.5): the mean rotation of the
// particles of a slice follows the continuum's rotation −γ/2 (counter-clockwise positive: a
// positive shear γ = ∂u1/∂x2 turns the material clockwise), while single spins scatter about 12
// times the mean-field spin |γ̇|/2.

#include <span>

namespace demlab::analysis {

/// The ratio c of the slices' mean particle rotations to −γ/2 by least squares through the
/// origin, Σ θ̄ (−γ/2) / Σ (γ/2)² (the strongly strained slices weigh most). Throws FitError
/// (moduli_fit.hpp) when the sizes differ, a value is not finite, or no slice is strained.
double rotation_ratio(std::span<const double> gamma, std::span<const double> rotation_mean);

/// The spread of the particles' spins over the mean-field spin, from their rotation increments
/// over one interval, both over |Δγ|/2 (Δγ the continuum's shear increment there): the sample
/// standard deviation, and the robust 1.4826 × median absolute deviation (the standard deviation
/// of a normal core; a few freely spinning rattlers, heavy tails, do not move it).
struct SpinSpread {
    double sd_ratio = 0.0, robust_ratio = 0.0;
};
/// Throws FitError with fewer than 2 increments, a non-finite one, or Δγ = 0 (an unstrained
/// region has no scale for its spins).
SpinSpread spin_spread(std::span<const double> rotation_increments, double shear_increment);

}  // namespace demlab::analysis
